#!/usr/bin/env bash
# The services run a robot file, not a scenario (issue 12 part 1): rmc-bridge, rmc-trajectory and rmc-controller,
# separate processes over DDS in real time, each given only --robot config/robots/panda.yaml. The plant exists only
# in the bridge's sim driver (the robot file's driver.options name the scenario it simulates); the trajectory
# generator has no configured trajectory, holds the measured position, and follows a goal to SUCCEEDED.
#   robot_file_services_test.sh RMC SOURCE_DIR VENDOR DOMAIN WORKDIR
set -u
rmc=$1 src=$2 vendor=$3 domain=$4 work=$5
bin=$(dirname "$rmc")
rm -rf "$work"
mkdir -p "$work"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap cleanup EXIT
fail() { echo "FAILED: $*" >&2; for f in "$work"/*.err "$work"/*.out; do echo "--- $f" >&2; tail -8 "$f" >&2; done; exit 1; }
ops=(--loopback --dds "$vendor" --domain "$domain")
robot=$src/config/robots/panda.yaml
away=0.3,-0.6,0,-2.2,0,1.7,0.785398

for service in bridge trajectory controller; do
  "$bin/rmc-$service" --robot "$robot" "${ops[@]}" --duration 60 >"$work/$service.out" 2>"$work/$service.err" &
  pids+=($!)
done
"$rmc" param get controller.scheme "${ops[@]}" --wait 30 >"$work/up.out" 2>"$work/up.err" || fail "the services did not come up"
tail -1 "$work/up.out" | grep -qx "computed_torque" || fail "controller.scheme is not the robot file's computed_torque"
grep -q "no configured trajectory: holding the measured position" "$work/trajectory.err" ||
  fail "the trajectory generator did not hold the measured position"

# Every service says at start that the domain is not secured (README "Security").
for service in bridge trajectory controller; do
  grep -q "DDS Security is off" "$work/$service.err" || fail "rmc-$service did not warn that DDS Security is off"
done

"$rmc" goal --quintic "$away" --duration 1 --wait --tolerance 0.01 --answer-timeout 20 "${ops[@]}" \
  >"$work/goal.out" 2>"$work/goal.err"
code=$?
[ $code = 0 ] || fail "a reachable goal: exit $code, expected 0"
tail -1 "$work/goal.out" | grep -q "SUCCEEDED" || fail "no SUCCEEDED on the last line"
echo "ok: $(tail -1 "$work/goal.out")"

# A robot file whose driver options do not name a plant: the bridge refuses to start, naming the option.
cat >"$work/no_plant.yaml" <<YAML
robot: $src/config/robots/panda.urdf
controller: {scheme: pd_gravity}
driver: {name: sim, options: {}}
YAML
"$bin/rmc-bridge" --robot "$work/no_plant.yaml" --loopback --dds "$vendor" --domain $((domain + 1)) --duration 1 \
  >"$work/no_plant.out" 2>"$work/no_plant.err"
code=$?
[ $code != 0 ] || fail "a sim driver without a scenario started"
grep -q "options.scenario" "$work/no_plant.err" || fail "the refusal does not name options.scenario"
echo "ok: the bridge refused the sim driver without a plant (exit $code)"

# Lockstep needs a run length: a robot file has none.
"$bin/rmc-controller" --robot "$robot" --lockstep "${ops[@]}" >"$work/lockstep.out" 2>"$work/lockstep.err"
code=$?
[ $code = 1 ] || fail "lockstep from a robot file without --duration: exit $code, expected 1 (a configuration error)"
grep -q "duration_s: a lockstep run needs a length" "$work/lockstep.err" || fail "no message naming duration_s"
echo "ok: lockstep without a length refused"
echo PASSED
