# ctest deploy.discovery_server_lockstep: every participant a client of the `fastdds discovery` server that
# rmc launch starts (127.0.0.1:11931); the lockstep record must still equal rmc sim's.
scenario: ../../config/scenarios/planar2_adaptive_slotine_li.yaml
mode: lockstep
domain: 231
dds: fastdds
discovery:
  mode: server
  server: {port: 11931}
hosts:
  local: {address: 127.0.0.1}
services:
  bridge: {}
  trajectory: {}
  estimator: {}
  controller: {}
  recorder: {}
