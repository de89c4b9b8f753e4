#!/usr/bin/env bash
# Goals with feedback (issue 14 part 4), four services in separate processes over DDS, real time:
#   goal_wait_test.sh RMC SOURCE_DIR VENDOR DOMAIN WORKDIR
# `rmc goal --quintic ... --wait --tolerance 0.01` prints progress and SUCCEEDED (exit 0); a goal preempted by a
# newer one ends ABORTED: preempted by goal N (exit 1); a goal during which the operator stops the robot ends
# ABORTED: protective stop (exit 1).
set -u
rmc=$1 src=$2 vendor=$3 domain=$4 work=$5
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAILED: $*" >&2; for f in "$work"/*.out "$work"/*.err; do echo "--- $f" >&2; tail -8 "$f" >&2; done; tail -20 "$work/launch.log" >&2; exit 1; }
ops=(--loopback --dds "$vendor" --domain "$domain")
home=0,-0.785398,0,-2.35619,0,1.5708,0.785398
away=0.3,-0.6,0,-2.2,0,1.7,0.785398

cat >"$work/hold.yaml" <<EOF
robot: $src/config/robots/panda.urdf
duration_s: 40
rate_hz: 1000
plant:
  initial_q: [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]
trajectory:
  hold:
    target: [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]
controller:
  scheme: computed_torque
EOF
"$rmc" launch "$work/hold.yaml" --realtime "${ops[@]}" --out "$work/run.csv" >"$work/launch.out" 2>"$work/launch.log" &
launch=$!
trap 'kill $launch 2>/dev/null; wait $launch 2>/dev/null' EXIT
# The services are up once a controller answers.
"$rmc" param get controller.scheme "${ops[@]}" --wait 20 >/dev/null 2>"$work/up.err" || fail "the services did not come up"

# 1. SUCCEEDED
"$rmc" goal --quintic "$away" --duration 1 --wait --tolerance 0.01 --answer-timeout 20 "${ops[@]}" >"$work/succeed.out" 2>"$work/succeed.err"
code=$?
[ $code = 0 ] || fail "a reachable goal: exit $code, expected 0"
tail -1 "$work/succeed.out" | grep -q "SUCCEEDED" || fail "no SUCCEEDED on the last line"
grep -q "progress" "$work/succeed.out" || fail "no progress printed"
echo "ok: $(tail -1 "$work/succeed.out")"

# 2. preempted
"$rmc" goal --quintic "$home" --duration 6 --wait --answer-timeout 20 "${ops[@]}" >"$work/preempted.out" 2>"$work/preempted.err" &
first=$!
for _ in $(seq 200); do grep -q progress "$work/preempted.out" 2>/dev/null && break; sleep 0.05; done
grep -q progress "$work/preempted.out" || fail "the first goal was not followed"
"$rmc" goal --hold "$away" --answer-timeout 20 "${ops[@]}" >"$work/newer.out" 2>"$work/newer.err" || fail "the newer goal was not accepted"
wait $first
code=$?
[ $code = 1 ] || fail "a preempted goal: exit $code, expected 1"
tail -1 "$work/preempted.out" | grep -q "ABORTED: preempted by goal" || fail "not reported as preempted"
echo "ok: $(tail -1 "$work/preempted.out")"

# 3. protective stop
"$rmc" goal --quintic "$home" --duration 6 --wait --answer-timeout 20 "${ops[@]}" >"$work/stopped.out" 2>"$work/stopped.err" &
first=$!
for _ in $(seq 200); do grep -q progress "$work/stopped.out" 2>/dev/null && break; sleep 0.05; done
grep -q progress "$work/stopped.out" || fail "the third goal was not followed"
"$rmc" safety stop --wait 0.5 "${ops[@]}" >"$work/stop.out" 2>"$work/stop.err" || fail "rmc safety stop failed"
wait $first
code=$?
[ $code = 1 ] || fail "a goal ended by a protective stop: exit $code, expected 1"
tail -1 "$work/stopped.out" | grep -q "ABORTED: protective stop" || fail "not reported as a protective stop"
echo "ok: $(tail -1 "$work/stopped.out")"
kill $launch 2>/dev/null
wait $launch 2>/dev/null
trap - EXIT
echo PASSED
