#!/usr/bin/env bash
# Multi-process round trip of the ROS 2 layouts with rmc (issue 15): `rmc launch SCENARIO --ros2` (the four
# services and rmc-ros2 on vendor A) and ros2_probe (a subscriber and a publisher built from the ROS 2 message
# layouts, vendor B) in separate processes.
#   mirror_test.sh RMC PROBE SCENARIO VENDOR_A VENDOR_B DOMAIN MODE(realtime|lockstep) WORKDIR
# realtime: rt/panda/joint_states at the loop's rate with the URDF names, setpoint, tracking error, diagnostics;
#   a JointTrajectory is followed (the setpoint reaches it) and one with an unknown joint is refused on
#   rt/diagnostics with the reason.
# lockstep: the run starts once the probe matched (--ros2-subscribers 1); every joint_state arrives, equal bit for
#   bit to the run record's q.
set -u
rmc=$1 probe=$2 scenario=$3 a=$4 b=$5 domain=$6 mode=$7 work=$8
mkdir -p "$work"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap cleanup EXIT
# The observer beside the real-time loop: the lowest real-time priority where allowed (as rmc launch runs the
# mirror), so non-real-time load on the machine does not make it drop samples.
lowrt=(); [ "$(id -u)" = 0 ] && lowrt=(chrt -f 1)
fail() { echo "FAILED: $*" >&2; for f in "$work"/*.log; do echo "--- $f" >&2; tail -20 "$f" >&2; done; exit 1; }

if [ "$mode" = realtime ]; then
  "$rmc" launch "$scenario" --realtime --loopback --ros2 --domain "$domain" --dds "$a" --duration 14 \
    >"$work/launch.out" 2>"$work/launch.log" &
  pids+=($!)
  sleep 3
  "${lowrt[@]}" "$probe" listen --dds "$b" --domain "$domain" --seconds 3 --min-rate 700 --joints 7 >"$work/listen.json" 2>"$work/listen.log" \
    || fail "listen"
  cat "$work/listen.log" "$work/listen.json"
  "$probe" trajectory --dds "$b" --domain "$domain" --positions 0.3,-0.5,0.2,-2.0,0.1,1.8,0.6 --time 1.0 --expect-reach \
    --timeout 8 2>"$work/trajectory.log" || fail "trajectory to be reached"
  cat "$work/trajectory.log"
  "$probe" trajectory --dds "$b" --domain "$domain" --positions 0,0,0,-2,0,2,0.7 \
    --names panda_joint1,panda_joint2,panda_joint3,elbow,panda_joint5,panda_joint6,panda_joint7 \
    --expect-refusal "is not a joint of panda" --timeout 6 2>"$work/refusal.log" || fail "refusal"
  cat "$work/refusal.log"
  wait "${pids[0]}" || fail "rmc launch --ros2 exited non-zero"
  pids=()
else
  # The probe listens for the whole run, then compares with the run record written by rmc launch.
  rm -f "$work/run.csv" "$work/run.csv.done"
  "${lowrt[@]}" "$probe" listen --dds "$b" --domain "$domain" --seconds 90 --idle 4 --joints 7 --csv "$work/run.csv" \
    >"$work/listen.json" 2>"$work/listen.log" &
  listener=$!
  pids+=($listener)
  sleep 2
  "$rmc" launch "$scenario" --lockstep --loopback --ros2 --ros2-subscribers 1 --domain "$domain" --dds "$a" --duration 2 \
    --out "$work/run.csv" >"$work/launch.out" 2>"$work/launch.log" || fail "rmc launch --lockstep --ros2"
  touch "$work/run.csv.done"
  wait "$listener" || fail "listen (lockstep)"
  cat "$work/listen.log" "$work/listen.json"
fi
echo "mirror_test: passed ($mode, services $a, probe $b)"
