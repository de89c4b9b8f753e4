#!/bin/bash
# Lockstep equality with `rmc sim` across two hosts: the bridge in the robot namespace; trajectory, estimator,
# controller and the recorder in the workstation namespace; the run record must equal rmc sim's byte for byte.
# usage: lockstep_test.sh ID BRIDGE_DDS WORKSTATION_DDS DISCOVERY [SCENARIO] [SET...]
#   DISCOVERY: multicast (DDS default), peers (--peer both addresses), peers-nomulticast (the same with
#   multicast switched off on the veth: unicast discovery only)
set -u
here=$(cd "$(dirname "$0")" && pwd)
source "$here/netns_lib.sh"
id=$1 bridge_dds=$2 ws_dds=$3 discovery=$4
scenario=${5:-$RMC_SOURCE_DIR/config/scenarios/planar2_adaptive_slotine_li.yaml}
shift $(($# < 5 ? $# : 5))
sets=()
for s in "$@"; do sets+=(--set "$s"); done
netns_init "$id"
domain=230
common=(--lockstep --domain "$domain" --log-level info "${sets[@]}")
peers_r=() peers_w=()
case $discovery in
  multicast) ;;
  peers | peers-nomulticast)
    peers_r=(--peer "$ADDR_R" --peer "$ADDR_W" --interface "$ADDR_R")
    peers_w=(--peer "$ADDR_R" --peer "$ADDR_W" --interface "$ADDR_W")
    [ "$discovery" = peers-nomulticast ] && netns_multicast_off
    ;;
  *) netns_fail "discovery: expected multicast, peers or peers-nomulticast, got '$discovery'" ;;
esac
"$RMC" sim "$scenario" "${sets[@]}" --out "$NETNS_OUT/sim.csv" >"$NETNS_OUT/sim.log" 2>&1 ||
  netns_fail "rmc sim failed: $(tail -3 "$NETNS_OUT/sim.log")"
with_estimator=1
grep -q "^[[:space:]]*scheme:[[:space:]]*\(pd\|pd_gravity\|pd_plus\|pid\|saturated_pid\|computed_torque\|computed_torque_compensated\|robust_passivity\|sliding_mode\)[[:space:]]*$" "$scenario" && with_estimator=0
start=$(netns_now_ns)
netns_bg bridge robot "$RMC_BIN/rmc-bridge" "$scenario" "${common[@]}" --dds "$bridge_dds" --with-recorder "${peers_r[@]}"
netns_bg recorder ws "$RMC_PROBE" record "$scenario" "${common[@]}" --dds "$ws_dds" --out "$NETNS_OUT/dds.csv" \
  --timeout 80 "${peers_w[@]}"
netns_bg trajectory ws "$RMC_BIN/rmc-trajectory" "$scenario" "${common[@]}" --dds "$ws_dds" --with-recorder "${peers_w[@]}"
[ $with_estimator = 1 ] &&
  netns_bg estimator ws "$RMC_BIN/rmc-estimator" "$scenario" "${common[@]}" --dds "$ws_dds" --with-recorder "${peers_w[@]}"
netns_bg controller ws "$RMC_BIN/rmc-controller" "$scenario" "${common[@]}" --dds "$ws_dds" --with-recorder "${peers_w[@]}"
failed=0
netns_wait bridge 80 || { echo "bridge failed: $(tail -5 "$NETNS_OUT/bridge.log")"; failed=1; }
netns_udp_counters >"$NETNS_OUT/udp_counters.txt"
netns_wait recorder 20 || { echo "recorder failed: $(tail -5 "$NETNS_OUT/recorder.log")"; failed=1; }
for s in trajectory estimator controller; do
  [ -n "${NETNS_PIDS[$s]:-}" ] || continue
  netns_wait "$s" 15 || { echo "$s failed: $(tail -5 "$NETNS_OUT/$s.log")"; failed=1; }
done
end=$(netns_now_ns)
[ $failed = 0 ] || netns_fail "a service failed (logs in $NETNS_OUT)"
cmp -s "$NETNS_OUT/sim.csv" "$NETNS_OUT/dds.csv" ||
  netns_fail "the two-host run record differs from rmc sim: $(cmp "$NETNS_OUT/sim.csv" "$NETNS_OUT/dds.csv" 2>&1 | head -1)"
rows=$(($(wc -l <"$NETNS_OUT/dds.csv") - 1))
echo "two hosts, bridge $bridge_dds, workstation $ws_dds, discovery $discovery: $rows rows equal rmc sim byte for byte ($(( (end - start) / 1000000 )) ms)"
