#!/usr/bin/env bash
# The supervisor on the real-time path (issue 13), four services in separate processes over DDS:
#   realtime_safety_test.sh RMC SOURCE_DIR VENDOR DOMAIN CASE WORKDIR
# collision: panda computed-torque motion, a 30 N m push on panda_joint2 from t = 1 s (the sim driver's plant),
#   threshold 10 N m: the record shows COLLISION within 50 ms of the push (rmc sim: 5 ms), tau_ext.1 above the
#   threshold, the robot at rest in HOLD at the end; the bridge's black box (bridge.black_box_dir) wrote the
#   last 2 s before the stop as CSV, named ..._COLLISION.csv.
# tracking: the same push with collision detection off and safety.max_tracking_error 0.05 rad: TRACKING_ERROR
#   within 200 ms (rmc sim: 52 ms), HOLD at rest.
# limit: a soft PD drives panda_joint4 towards its lower limit (-3.0718 rad; the target at -3.07, inside, the
#   law overshoots it at up to 1.7 rad/s; rmc sim without the braking-distance check: -3.128 rad): POSITION_LIMIT,
#   and q.3 never below the URDF limit.
# Bounds hold on a busy 2-core machine: the detection and the stop are counted in the bridge's steps, which the
# sim driver integrates whatever the wall clock does (a late command is a cycle without one: a stop, never a
# pass through the limit).
set -u
rmc=$1 src=$2 vendor=$3 domain=$4 case=$5 work=$6
rm -rf "$work"
mkdir -p "$work/blackbox"
fail() { echo "FAILED: $*" >&2; for f in "$work"/*.log; do echo "--- $f" >&2; tail -25 "$f" >&2; done; exit 1; }

cat >"$work/deploy.yaml" <<EOF
bridge:
  black_box_dir: blackbox
EOF

if [ "$case" = collision ]; then
  scenario=$src/config/scenarios/panda_computed_torque.yaml
  sets=(--set "plant.disturbance_torque=[0, 30, 0, 0, 0, 0, 0]" --set plant.disturbance_start_s=1
        --set safety.collision.threshold=10 --set duration_s=3)
elif [ "$case" = tracking ]; then
  scenario=$src/config/scenarios/panda_computed_torque.yaml
  sets=(--set "plant.disturbance_torque=[0, 30, 0, 0, 0, 0, 0]" --set plant.disturbance_start_s=1
        --set safety.collision.enabled=false --set safety.max_tracking_error=0.05 --set duration_s=3)
else
  scenario=$work/limit.yaml
  cat >"$scenario" <<EOF
robot: $src/config/robots/panda.urdf
duration_s: 3
rate_hz: 1000
plant:
  initial_q: [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]
trajectory:
  hold:
    target: [0, -0.785398, 0, -3.07, 0, 1.5708, 0.785398]
controller:
  scheme: pd_gravity
  kp: [100, 100, 100, 20, 20, 20, 20]
  kv: [20, 20, 20, 4, 2, 2, 2]
EOF
  sets=()
fi

"$rmc" launch "$scenario" "${sets[@]}" --realtime --loopback --dds "$vendor" --domain "$domain" \
  --config "$work/deploy.yaml" --out "$work/run.csv" >"$work/launch.out" 2>"$work/launch.log" \
  || fail "rmc launch exited non-zero"

python3 - "$work" "$case" <<'EOF' || fail "the run record"
import csv, glob, math, sys
work, case = sys.argv[1], sys.argv[2]
rows = list(csv.DictReader(open(f"{work}/run.csv")))
assert len(rows) > 2500, f"{len(rows)} rows"
for column in ("safety_state", "safety_reason", "tau_ext.0", "tau_ext.6"):
    assert column in rows[0], f"column {column} missing"
ok = lambda text: print("ok:", text)
if case == "collision":
    first = next((r for r in rows if r["safety_reason"] == "COLLISION"), None)
    assert first, "no COLLISION in safety_reason"
    t = float(first["t"])
    assert 1.0 <= t <= 1.05, f"COLLISION at t = {t} s, expected within 50 ms of the push at 1 s"
    ok(f"COLLISION at t = {t:.3f} s (push at 1 s)")
    peak = max(abs(float(r["tau_ext.1"])) for r in rows if float(r["t"]) <= t + 1e-9)
    assert peak > 10, f"tau_ext.1 peaked at {peak} N m before the stop, expected > 10"
    ok(f"tau_ext.1 reached {peak:.1f} N m (threshold 10)")
    before = [r for r in rows if 0.2 <= float(r["t"]) < 1.0]
    assert all(r["safety_state"] == "ACTIVE" for r in before), "not ACTIVE before the push"
    ok("ACTIVE before the push, no false trip")
    files = glob.glob(f"{work}/blackbox/blackbox_panda_*_COLLISION.csv")
    assert files, "no black box file *_COLLISION.csv in " + f"{work}/blackbox"
    box = list(csv.DictReader(open(files[0])))
    # The ring holds the last 2 s: here everything since the start (the push came at 1 s) to the end of the stop.
    stop_rows = sum(1 for r in rows if r["safety_state"] == "STOPPING")
    assert len(box) >= 1000 + stop_rows - 20 and float(box[0]["t"]) < 0.05, \
        f"black box: {len(box)} rows from t = {box[0]['t']}, expected the run from its start to the end of the stop"
    assert any(r["safety_state"] == "STOPPING" for r in box), "black box: no STOPPING row"
    assert "tau_ext.1" in box[0] and "command.0" in box[0], "black box columns"
    ok(f"black box {files[0].split('/')[-1]}: {len(box)} rows")
elif case == "tracking":
    first = next((r for r in rows if r["safety_reason"] == "TRACKING_ERROR"), None)
    assert first, "no TRACKING_ERROR in safety_reason"
    t = float(first["t"])
    assert 1.0 <= t <= 1.2, f"TRACKING_ERROR at t = {t} s, expected within 200 ms of the push at 1 s (rmc sim: 52 ms)"
    assert not any(r["safety_reason"] == "COLLISION" for r in rows), "COLLISION with collision detection off"
    ok(f"TRACKING_ERROR at t = {t:.3f} s (push at 1 s, limit 0.05 rad)")
else:
    low = min(float(r["q.3"]) for r in rows)
    assert low >= -3.0718, f"q.3 reached {low} rad, beyond the URDF limit -3.0718"
    ok(f"lowest q.3 {low:.4f} rad (limit -3.0718)")
    assert any(r["safety_reason"] == "POSITION_LIMIT" for r in rows), "no POSITION_LIMIT"
    ok("POSITION_LIMIT")
last = rows[-1]
qd = max(abs(float(last[f"qd.{i}"])) for i in range(7))
assert last["safety_state"] == "HOLD", f"ends {last['safety_state']}, expected HOLD"
assert qd < 0.02, f"|qd| {qd} rad/s at the end, expected at rest"
ok(f"HOLD at the end, |qd| {qd:.2e} rad/s")
EOF
echo "realtime_safety_test: passed ($case, $vendor)"
