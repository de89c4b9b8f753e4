#!/bin/bash
# Real time at 1 kHz across two hosts, with network faults. The bridge and a monitor (rmc_netns_probe) run in
# the robot namespace; trajectory, estimator and controller in the workstation namespace. analyze.py turns the
# monitor's record, the bridge's latency CSV and the fault marks into the numbers and the verdict.
# usage: realtime_test.sh ID MODE BRIDGE_DDS WORKSTATION_DDS [DISCOVERY]
#   MODE: latency        8 s of tracking: latency percentiles, deadline misses
#         loss:P         3 s clean, 6 s with P % loss each way (nftables numgen random), 5 s clean
#         linkdown       3 s clean, link down 1 s, 5 s after
#         bridgekill     3 s clean, kill -9 of the bridge, 2 s without it, restart, 5 s after
#   DISCOVERY: multicast (default) or peers (--peer both addresses, multicast off on the veth)
set -u
here=$(cd "$(dirname "$0")" && pwd)
source "$here/netns_lib.sh"
id=$1 mode=$2 bridge_dds=$3 ws_dds=$4 discovery=${5:-multicast}
scenario=${RMC_NETNS_SCENARIO:-$RMC_SOURCE_DIR/config/scenarios/panda_adaptive_slotine_li.yaml}
netns_init "$id"
domain=230
common=(--realtime --domain "$domain" --duration 120)
peers_r=() peers_w=()
if [ "$discovery" = peers ]; then
  peers_r=(--peer "$ADDR_R" --peer "$ADDR_W" --interface "$ADDR_R")
  peers_w=(--peer "$ADDR_R" --peer "$ADDR_W" --interface "$ADDR_W")
  netns_multicast_off
fi
# The loop's four processes run SCHED_FIFO (as on a robot computer; the kernel's RT throttling still leaves
# 5 % to the rest): this 2-core machine is shared with parallel builds, under which a normal-priority loop
# misses tens of ms at a time. RMC_NETNS_RT=0 runs them at normal priority.
netns_realtime_priority
mon=$NETNS_OUT/monitor
netns_bg monitor robot "${nonrt[@]}" "$RMC_PROBE" monitor "$scenario" "${common[@]}" --dds "$bridge_dds" --dir "$mon" "${peers_r[@]}"
start_bridge() {   # start_bridge NAME LATENCY_CSV
  netns_bg "$1" robot "${rt[@]}" "$RMC_BIN/rmc-bridge" "$scenario" "${common[@]}" --dds "$bridge_dds" --latency-out "$2" "${peers_r[@]}"
}
ws_services=(trajectory estimator controller)
for s in "${ws_services[@]}"; do
  netns_bg "$s" ws "${rt[@]}" "$RMC_BIN/rmc-$s" "$scenario" "${common[@]}" --dds "$ws_dds" "${peers_w[@]}"
done
sleep 0.3
start_bridge bridge "$NETNS_OUT/latency.csv"

# waits until the monitor saw the bridge go ACTIVE (after NOT_BEFORE_NS) and marks it
wait_active() {
  local name=$1 not_before=${2:-0} deadline=$((SECONDS + 30))
  while [ $SECONDS -lt $deadline ]; do
    if awk -F, -v t="$not_before" 'NR > 1 && $6 == "ACTIVE" && $1 >= t { found = 1 } END { exit !found }' \
      "$mon/events.csv" 2>/dev/null; then
      netns_mark "$name"
      return 0
    fi
    sleep 0.05
  done
  netns_fail "the bridge did not go ACTIVE within 30 s (logs in $NETNS_OUT)"
}
alive_all() {   # nothing crashed: every process still runs
  local s
  for s in "$@"; do netns_alive "$s" || netns_fail "$s is not running any more: $(tail -3 "$NETNS_OUT/$s.log")"; done
}

wait_active active
case $mode in
  latency) sleep 8 ;;
  loss:*)
    p=${mode#loss:}
    sleep 3
    netns_loss "$p"
    sleep 6
    dropped=$(netns_loss_dropped)
    netns_loss 0
    echo "loss $p %: nftables dropped $dropped packets in 6 s"
    sleep 5
    ;;
  linkdown)
    sleep 3
    netns_link_down
    sleep 1
    netns_link_up
    sleep 5
    ;;
  bridgekill)
    sleep 3
    alive_all bridge
    netns_mark bridge_kill
    netns_kill bridge KILL
    sleep 2
    alive_all trajectory estimator controller monitor
    restart_ns=$(netns_now_ns)
    netns_mark bridge_restart
    start_bridge bridge2 "$NETNS_OUT/latency2.csv"
    wait_active active2 "$restart_ns"
    sleep 5
    ;;
  *) netns_fail "mode: expected latency, loss:P, linkdown or bridgekill, got '$mode'" ;;
esac
bridge=bridge
[ "$mode" = bridgekill ] && bridge=bridge2
alive_all "$bridge" trajectory estimator controller monitor
netns_mark end
# orderly stop: every process exits 0 on SIGTERM
failed=0
kill -TERM "${NETNS_PIDS[$bridge]}"
netns_wait "$bridge" 10 || { echo "$bridge: exit code $? on SIGTERM: $(tail -3 "$NETNS_OUT/$bridge.log")"; failed=1; }
for s in "${ws_services[@]}" monitor; do
  kill -TERM "${NETNS_PIDS[$s]}" 2>/dev/null
done
for s in "${ws_services[@]}" monitor; do
  netns_wait "$s" 10 || { echo "$s: exit code $? on SIGTERM: $(tail -3 "$NETNS_OUT/$s.log")"; failed=1; }
done
grep -h "status EXITED" "$NETNS_OUT/$bridge.log" | tail -1
[ $failed = 0 ] || netns_fail "a service did not stop cleanly"
/usr/bin/python3 "$here/analyze.py" "$mode" "$NETNS_OUT" "$bridge_dds/$ws_dds"
