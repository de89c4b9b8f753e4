# ctest deploy.unicast_lockstep: unicast discovery (--peer, multicast off) on 127.0.0.1 with mixed vendors; the
# lockstep record must still equal rmc sim's.
scenario: ../../config/scenarios/planar2_adaptive_slotine_li.yaml
mode: lockstep
domain: 232
dds: cyclonedds
discovery: {mode: unicast}
hosts:
  local: {address: 127.0.0.1, interface: 127.0.0.1}
services:
  bridge: {dds: fastdds}
  trajectory: {}
  estimator: {dds: fastdds}
  controller: {}
  recorder: {}
