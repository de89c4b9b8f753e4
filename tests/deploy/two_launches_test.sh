#!/usr/bin/env bash
# ctest: one manifest, two hosts, two `rmc launch --host` processes (both "hosts" on 127.0.0.1 here; the
# namespace tests in tests/netns run them on two network stacks). Checks the end of a run when the bridge is on
# another host:
#   lockstep (bridge on fastdds, the rest on cyclonedds): the robot's launch ends when its bridge exits, the
#     workstation's when its recorder has the whole run; the record equals `rmc sim` byte for byte.
#   real time: the workstation's launch ends when the remote bridge reports EXITED (within a few seconds of it).
# Usage: two_launches_test.sh SOURCE_DIR RMC DOMAIN
set -uo pipefail
src=$1
rmc=$2
domain=$3
tmp=$(mktemp -d /tmp/rmc-two-launches.XXXXXX)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; for f in "$tmp"/*.log; do echo "--- $f" >&2; cat "$f" >&2; done; exit 1; }

manifest() {  # mode bridge_dds extra
  cat <<YAML
scenario: $src/config/scenarios/$4
mode: $1
domain: $domain
dds: cyclonedds
loopback: true
$3
hosts:
  robot: {address: 127.0.0.1}
  workstation: {address: 127.0.0.1}
services:
  bridge: {host: robot, dds: $2}
  trajectory: {host: workstation}
  estimator: {host: workstation}
  controller: {host: workstation}
  recorder: {host: workstation}
YAML
}
# run NAME: starts both launches, waits (bounded); sets robot_rc, ws_rc, robot_end, ws_end (epoch ms)
run() {
  local m=$tmp/$1.yaml
  ( "$rmc" launch --manifest "$m" --host robot > "$tmp/$1.robot.log" 2>&1; echo $? > "$tmp/$1.robot.rc"; date +%s%3N > "$tmp/$1.robot.end" ) &
  pids+=($!)
  ( "$rmc" launch --manifest "$m" --host workstation --out "$tmp/$1.csv" > "$tmp/$1.ws.log" 2>&1; echo $? > "$tmp/$1.ws.rc"; date +%s%3N > "$tmp/$1.ws.end" ) &
  pids+=($!)
  for _ in $(seq 1 900); do
    [ -f "$tmp/$1.robot.end" ] && [ -f "$tmp/$1.ws.end" ] && break
    sleep 0.2
  done
  [ -f "$tmp/$1.robot.end" ] && [ -f "$tmp/$1.ws.end" ] || fail "$1: the launches did not end within 180 s"
  robot_rc=$(cat "$tmp/$1.robot.rc"); ws_rc=$(cat "$tmp/$1.ws.rc")
  robot_end=$(cat "$tmp/$1.robot.end"); ws_end=$(cat "$tmp/$1.ws.end")
}

manifest lockstep fastdds "" planar2_adaptive_slotine_li.yaml > "$tmp/lockstep.yaml"
"$rmc" sim "$src/config/scenarios/planar2_adaptive_slotine_li.yaml" --out "$tmp/sim.csv" > /dev/null 2>&1 || fail "rmc sim"
run lockstep
[ "$robot_rc" = 0 ] || fail "lockstep: robot launch exit $robot_rc"
[ "$ws_rc" = 0 ] || fail "lockstep: workstation launch exit $ws_rc"
grep -q "the run ends when the recorder has the whole run or the bridge on host robot reports EXITED" "$tmp/lockstep.ws.log" \
  || fail "lockstep: workstation end condition not logged"
cmp -s "$tmp/sim.csv" "$tmp/lockstep.csv" || fail "lockstep: the workstation's record differs from rmc sim's"
echo "lockstep across two launches equals rmc sim ($(stat -c %s "$tmp/lockstep.csv") bytes)"

manifest realtime cyclonedds "duration_s: 3" panda_pick_and_place.yaml > "$tmp/realtime.yaml"
run realtime
[ "$robot_rc" = 0 ] || fail "realtime: robot launch exit $robot_rc"
[ "$ws_rc" = 0 ] || fail "realtime: workstation launch exit $ws_rc"
grep -q "the bridge on another host (.*) reports EXITED" "$tmp/realtime.ws.log" || fail "realtime: remote EXITED not seen"
lag=$((ws_end - robot_end))
[ "$lag" -lt 15000 ] || fail "realtime: the workstation ended ${lag} ms after the robot"
rows=$(($(wc -l < "$tmp/realtime.csv") - 1))
[ "$rows" -gt 2000 ] || fail "realtime: only $rows rows recorded of a 3 s run at 1 kHz"
echo "[ measured ] realtime: workstation launch ended ${lag} ms after the robot's; $rows rows recorded"
