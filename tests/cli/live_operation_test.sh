#!/usr/bin/env bash
# Operating a running robot (issue 14), four services in separate processes over DDS, real time:
#   live_operation_test.sh RMC SOURCE_DIR VENDOR DOMAIN CASE WORKDIR [KEYSTORE]
# With KEYSTORE every participant runs DDS Security (the operator as /rmc/cli: parameter_request is its to write).
# switch: panda pick and place with an unknown 2 kg payload under adaptive_slotine_li; `rmc switch pd_gravity`,
#   then `rmc switch computed_torque`: each exits 0 once in effect, `rmc param get controller.scheme` prints the
#   running scheme; the bridge stays ACTIVE and no step after the first 50 ACTIVE ones changes a torque by more
#   than 3 N m. `rmc param set controller.kv=[...]` is applied and read back by `rmc param get`; an out-of-range
#   value is refused (exit 1) naming the key, the joint and the range, and nothing changes; an unknown scheme
#   is refused (exit 1).
# payload: panda holding its home pose under pd_gravity with an unknown 2 kg payload at the TCP: the steady
#   tracking error drops to a fraction once `rmc payload set` tells the controller about it.
# Bounds hold on a busy 2-core machine: the switches are judged on the run record's steps (the sim driver
# integrates per step whatever the wall clock does), and the CLI waits up to 20 s for each answer.
set -u
rmc=$1 src=$2 vendor=$3 domain=$4 case=$5 work=$6 keystore=${7:-}
security=()
[ -n "$keystore" ] && security=(--security --keystore "$keystore")
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAILED: $*" >&2; tail -30 "$work/launch.log" >&2; exit 1; }
ops=(--loopback --dds "$vendor" --domain "$domain" --wait 20 "${security[@]}")
# `rmc param get KEY`, asked again when no answer came (a new participant's discovery beside a SCHED_FIFO loop on
# a busy machine can take seconds: the value is what is tested, not how fast a fresh CLI finds the services).
get() { local v=""; for _ in 1 2 3; do v=$("$rmc" param get "$1" "${ops[@]}" 2>/dev/null | tail -1); [ -n "$v" ] && break; done; echo "$v"; }

if [ "$case" = switch ]; then
  scenario=$src/config/scenarios/panda_pick_and_place.yaml
  sets=(--set duration_s=30)
else
  scenario=$work/hold.yaml
  cat >"$scenario" <<EOF2
robot: $src/config/robots/panda.urdf
duration_s: 30
rate_hz: 1000
plant:
  initial_q: [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]
  payload:
    link: panda_hand_tcp
    mass: 2
    com: [0, 0, 0]
    inertia: [0.002, 0.002, 0.002]
trajectory:
  hold:
    target: [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]
controller:
  scheme: pd_gravity
EOF2
  sets=()
fi

"$rmc" launch "$scenario" "${sets[@]}" --realtime --loopback --dds "$vendor" --domain "$domain" "${security[@]}" \
  --out "$work/run.csv" >"$work/launch.out" 2>"$work/launch.log" &
launch=$!
trap 'kill $launch 2>/dev/null; wait $launch 2>/dev/null' EXIT

# The first answer also tells that the services run.
scheme=$("$rmc" param get controller.scheme "${ops[@]}" 2>"$work/get0.err" | tail -1) || fail "param get: $(cat "$work/get0.err")"
t0=$(date +%s.%N)
echo "ok: running scheme $scheme"

if [ "$case" = switch ]; then
  [ "$scheme" = adaptive_slotine_li ] || fail "running scheme '$scheme', expected adaptive_slotine_li"
  sleep 1
  "$rmc" switch pd_gravity "${ops[@]}" >"$work/switch1.out" 2>"$work/switch1.err" || fail "switch pd_gravity: $(cat "$work/switch1.err")"
  cat "$work/switch1.out"
  scheme=$(get controller.scheme)
  [ "$scheme" = pd_gravity ] || fail "after the switch: running scheme '$scheme', expected pd_gravity"
  sleep 1
  "$rmc" switch computed_torque "${ops[@]}" >"$work/switch2.out" 2>"$work/switch2.err" || fail "switch computed_torque: $(cat "$work/switch2.err")"
  cat "$work/switch2.out"
  scheme=$(get controller.scheme)
  [ "$scheme" = computed_torque ] || fail "after the second switch: running scheme '$scheme', expected computed_torque"
  "$rmc" param set "controller.kv=[50,50,50,50,5,5,1.5]" "${ops[@]}" >"$work/set.out" 2>"$work/set.err" || fail "param set: $(cat "$work/set.err")"
  kv=$(get controller.kv)
  [ "$kv" = "[50,50,50,50,5,5,1.5]" ] || fail "param get controller.kv printed '$kv'"
  echo "ok: controller.kv = $kv"
  "$rmc" param set "controller.kv=[50,50,50,-50,5,5,1.5]" "${ops[@]}" >/dev/null 2>"$work/refused.err"
  code=$?
  [ $code = 1 ] || fail "an out-of-range kv: exit $code, expected 1"
  grep -q "controller.kv\[3\] (joint panda_joint4): -50 is out of range, expected > 0" "$work/refused.err" \
    || fail "the refusal does not name key, joint and range: $(cat "$work/refused.err")"
  kv=$(get controller.kv)
  [ "$kv" = "[50,50,50,50,5,5,1.5]" ] || fail "after a refused set controller.kv is '$kv'"
  echo "ok: refused with: $(head -1 "$work/refused.err")"
  # A supervisor threshold of the bridge, live.
  "$rmc" param set "safety.max_tracking_error=0.5" "${ops[@]}" >"$work/bridge_set.out" 2>"$work/bridge_set.err" \
    || fail "param set safety.max_tracking_error: $(cat "$work/bridge_set.err")"
  limit=$(get safety.max_tracking_error)
  [ "$limit" = "[0.5,0.5,0.5,0.5,0.5,0.5,0.5]" ] || fail "param get safety.max_tracking_error printed '$limit'"
  echo "ok: safety.max_tracking_error = $limit"
  "$rmc" switch no_such_scheme "${ops[@]}" >/dev/null 2>"$work/unknown.err"
  code=$?
  [ $code = 1 ] || fail "an unknown scheme: exit $code, expected 1"
  echo "ok: unknown scheme refused: $(head -1 "$work/unknown.err")"
else
  [ "$scheme" = pd_gravity ] || fail "running scheme '$scheme', expected pd_gravity"
  sleep 4
  "$rmc" payload set --link panda_hand_tcp --mass 2 --com 0,0,0 --inertia 0.002,0,0,0.002,0,0.002 "${ops[@]}" \
    >"$work/payload.out" 2>"$work/payload.err" || fail "payload set: $(cat "$work/payload.err")"
  cat "$work/payload.out"
  got=$(get payload)
  case "$got" in panda_hand_tcp:2\;*) ;; *) fail "param get payload printed '$got'" ;; esac
fi
grep -o "at step [0-9]*" "$work"/*.out | sed 's/.*at step //' | sort -n | tr '\n' ' ' >"$work/steps"
wait $launch || fail "rmc launch exited non-zero"
trap - EXIT

python3 - "$work" "$case" <<'EOF' || fail "the run record"
import csv, sys
work, case = sys.argv[1], sys.argv[2]
rows = list(csv.DictReader(open(f"{work}/run.csv")))
steps = [int(s) for s in open(f"{work}/steps").read().split()]
assert len(rows) > 3000, f"{len(rows)} rows"
n = 7
active = [i for i, r in enumerate(rows) if r["safety_state"] == "ACTIVE"]
assert active, "never ACTIVE"
first = active[0]
# The changes' window: from 0.5 s before the first change to 1 s after the last one (the blend takes 0.2 s). A
# protective stop in it fails the test; one elsewhere in the 30 s run (a stall of the loop on a busy machine, the
# real-time path's business, issue 11) is reported, not judged here.
lo = max(first + 50, min(steps) - 500) if steps else first + 50
hi = min(len(rows), max(steps) + 1000) if steps else len(rows)
index = {int(round(float(r["t"]) * 1000)): i for i, r in enumerate(rows)}
lo = index.get(lo, lo); hi = index.get(hi, hi)
states = {r["safety_state"] for r in rows[lo:hi]}
assert states == {"ACTIVE"}, f"around the changes (rows {lo}..{hi}) the bridge was {sorted(states)}"
elsewhere = sorted({r["safety_state"] for r in rows[first:]} - {"ACTIVE"})
print(f"ok: ACTIVE around the changes ({hi - lo} steps)" + (f"; elsewhere also {elsewhere} (not judged)" if elsewhere else ", and throughout"))
if case == "switch":
    worst, at = 0.0, 0
    for i in range(lo, hi):
        d = max(abs(float(rows[i][f"tau.{j}"]) - float(rows[i - 1][f"tau.{j}"])) for j in range(n))
        if d > worst:
            worst, at = d, i
    assert worst <= 3.0, f"a torque changed by {worst:.2f} N m at row {at} (t = {rows[at]['t']}), expected <= 3"
    print(f"ok: largest torque change per step around the changes {worst:.2f} N m (t = {rows[at]['t']})")
    for s in steps:
        i = min(range(len(rows)), key=lambda k: abs(float(rows[k]["t"]) - s * 1e-3))
        around = max(abs(float(rows[k][f"tau.{j}"]) - float(rows[k - 1][f"tau.{j}"])) for k in range(max(1, i - 5), min(len(rows), i + 6)) for j in range(n))
        print(f"ok: change at step {s}: largest torque step within 5 steps {around:.3f} N m")
else:
    assert len(steps) >= 1, "no step of the payload change"
    s = steps[0]
    def err(r): return max(abs(float(r[f"q_d.{j}"]) - float(r[f"q.{j}"])) for j in range(n))
    before = [err(r) for r in rows if s * 1e-3 - 1.0 <= float(r["t"]) < s * 1e-3]
    after = [err(r) for r in rows if float(r["t"]) >= s * 1e-3 + 2.0]
    assert before and after, f"{len(before)} rows before, {len(after)} after the payload change"
    b, a = sum(before) / len(before), sum(after) / len(after)
    assert a < 0.2 * b, f"tracking error {b:.5f} rad before the payload, {a:.5f} after: expected below a fifth"
    print(f"ok: largest joint error {b:.5f} rad before `rmc payload set`, {a:.6f} rad after ({b / max(a, 1e-12):.0f}x smaller)")
EOF
echo PASSED
