#!/bin/bash
# The deployment manifest across two hosts: `rmc launch --manifest M --host robot` in the robot namespace and
# `--host workstation --out run.csv` in the workstation namespace, lockstep, unicast discovery (multicast off
# on the veth), mixed vendors (Fast DDS bridge, Cyclone DDS workstation); the record equals rmc sim.
# usage: manifest_test.sh ID
set -u
here=$(cd "$(dirname "$0")" && pwd)
source "$here/netns_lib.sh"
id=$1
netns_init "$id"
netns_multicast_off
scenario=$RMC_SOURCE_DIR/config/scenarios/planar2_adaptive_slotine_li.yaml
manifest=$NETNS_OUT/two_hosts.yaml
cat >"$manifest" <<YAML
scenario: $scenario
overrides: [duration_s=1]
mode: lockstep
domain: 230
dds: cyclonedds
discovery: {mode: unicast}
hosts:
  robot: {address: $ADDR_R, interface: $ADDR_R}
  workstation: {address: $ADDR_W, interface: $ADDR_W}
services:
  bridge: {host: robot, dds: fastdds}
  trajectory: {host: workstation}
  estimator: {host: workstation}
  controller: {host: workstation}
  recorder: {host: workstation}
YAML
"$RMC" sim "$scenario" --set duration_s=1 --out "$NETNS_OUT/sim.csv" >"$NETNS_OUT/sim.log" 2>&1 || netns_fail "rmc sim failed"
netns_bg robot robot "$RMC" launch --manifest "$manifest" --host robot --timeout 60
netns_bg workstation ws "$RMC" launch --manifest "$manifest" --host workstation --out "$NETNS_OUT/dds.csv" --timeout 60
netns_wait robot 70 || netns_fail "rmc launch --host robot failed: $(tail -5 "$NETNS_OUT/robot.log")"
netns_wait workstation 30 || netns_fail "rmc launch --host workstation failed: $(tail -5 "$NETNS_OUT/workstation.log")"
cmp -s "$NETNS_OUT/sim.csv" "$NETNS_OUT/dds.csv" ||
  netns_fail "the manifest run differs from rmc sim: $(cmp "$NETNS_OUT/sim.csv" "$NETNS_OUT/dds.csv" 2>&1 | head -1)"
echo "manifest, two hosts (unicast, multicast off, Fast DDS bridge + Cyclone workstation): $(($(wc -l <"$NETNS_OUT/dds.csv") - 1)) rows equal rmc sim"
