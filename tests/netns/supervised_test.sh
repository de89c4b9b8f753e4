#!/bin/bash
# Robot-side restart under supervision, across two hosts: `rmc launch --manifest M --host robot|workstation`
# (real time, unicast, the bridge `restart: on-failure`); kill -9 of the bridge: the robot's launch restarts it,
# the controller on the workstation reports the lost stream, stops commanding, follows the new session; both
# launches end with exit 0. A monitor in the robot namespace records; analyze.py (mode bridgekill) checks.
# usage: supervised_test.sh ID [DDS]
set -u
here=$(cd "$(dirname "$0")" && pwd)
source "$here/netns_lib.sh"
id=$1 dds=${2:-cyclonedds}
netns_init "$id"
scenario=$RMC_SOURCE_DIR/config/scenarios/panda_adaptive_slotine_li.yaml
manifest=$NETNS_OUT/two_hosts.yaml
cat >"$manifest" <<YAML
scenario: $scenario
mode: realtime
duration_s: 14
domain: 230
dds: $dds
discovery: {mode: unicast}
hosts:
  robot: {address: $ADDR_R, interface: $ADDR_R}
  workstation: {address: $ADDR_W, interface: $ADDR_W}
services:
  bridge: {host: robot, restart: on-failure, max_restarts: 1, restart_delay_ms: 500}
  trajectory: {host: workstation, restart: on-failure}
  estimator: {host: workstation, restart: on-failure}
  controller: {host: workstation, restart: on-failure}
YAML
# SCHED_FIFO for the launches and the services they start (inherited), as in realtime_test.sh.
netns_realtime_priority
mon=$NETNS_OUT/monitor
netns_bg monitor robot "${nonrt[@]}" "$RMC_PROBE" monitor "$scenario" --realtime --domain 230 --dds "$dds" --dir "$mon" \
  --peer "$ADDR_R" --peer "$ADDR_W" --interface "$ADDR_R"
netns_bg workstation ws "${rt[@]}" "$RMC" launch --manifest "$manifest" --host workstation --timeout 60
netns_bg robot robot "${rt[@]}" "$RMC" launch --manifest "$manifest" --host robot --timeout 60 --latency-out "$NETNS_OUT/latency.csv"
wait_active() {
  local name=$1 not_before=${2:-0} deadline=$((SECONDS + 30))
  while [ $SECONDS -lt $deadline ]; do
    awk -F, -v t="$not_before" 'NR > 1 && $6 == "ACTIVE" && $1 >= t { found = 1 } END { exit !found }' \
      "$mon/events.csv" 2>/dev/null && { netns_mark "$name"; return 0; }
    sleep 0.05
  done
  netns_fail "the bridge did not go ACTIVE within 30 s (logs in $NETNS_OUT)"
}
bridge_pid() {   # the rmc-bridge the robot's launch runs (in our namespace)
  local p
  for p in $(ip netns pids "$NS_R"); do
    [ "$(cat /proc/$p/comm 2>/dev/null)" = rmc-bridge ] && { echo "$p"; return; }
  done
}
wait_active active
sleep 3
old=$(bridge_pid)
[ -n "$old" ] || netns_fail "no rmc-bridge process in the robot namespace"
netns_mark bridge_kill
kill -9 "$old"
new=
for _ in $(seq 1 100); do
  new=$(bridge_pid)
  [ -n "$new" ] && [ "$new" != "$old" ] && break
  sleep 0.02
done
[ -n "$new" ] && [ "$new" != "$old" ] || netns_fail "the robot's launch did not restart the bridge"
netns_mark bridge_restart
wait_active active2 "$(grep '^bridge_kill,' "$NETNS_OUT/marks.csv" | cut -d, -f2)"
sleep 4
netns_mark end
netns_wait robot 30 || netns_fail "rmc launch --host robot: exit $? ($(tail -3 "$NETNS_OUT/robot.log"))"
netns_wait workstation 30 || netns_fail "rmc launch --host workstation: exit $? ($(tail -3 "$NETNS_OUT/workstation.log"))"
grep -h "restart" "$NETNS_OUT/robot.log" | head -3
kill -TERM "${NETNS_PIDS[monitor]}"
netns_wait monitor 10 || netns_fail "monitor"
/usr/bin/python3 "$here/analyze.py" bridgekill "$NETNS_OUT" "supervised $dds"
