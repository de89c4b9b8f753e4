# One host, lockstep: deterministic, faster than real time; the run record equals `rmc sim`'s byte for byte.
# Restart policies do not apply in lockstep: a failed service ends the run (it cannot rejoin the barrier).
#   rmc launch --manifest deploy/manifests/one_host_lockstep.yaml --out /tmp/lockstep.csv
#   rmc sim config/scenarios/planar2_adaptive_slotine_li.yaml --out /tmp/sim.csv && cmp /tmp/sim.csv /tmp/lockstep.csv
scenario: ../../config/scenarios/planar2_adaptive_slotine_li.yaml
mode: lockstep
domain: 0
dds: cyclonedds
loopback: true
hosts:
  local: {address: 127.0.0.1}
services:
  bridge: {}
  trajectory: {dds: fastdds}   # mixed vendors are fine without security
  estimator: {}
  controller: {}
  recorder: {}
