# One host, every service on it, loopback only (a laptop, a simulated robot, CI): the demo of
# scripts/run.sh as a manifest. Real time at 1 kHz, pick and place on the simulated panda.
#   rmc launch --manifest deploy/manifests/one_host.yaml --out /tmp/pick_and_place.csv
#   rmc launch --manifest deploy/manifests/one_host.yaml --print      # the command lines, nothing started
scenario: ../../config/scenarios/panda_pick_and_place.yaml
config: ../../config/rmc.yaml
mode: realtime
domain: 0
dds: cyclonedds
loopback: true                 # 127.0.0.1 with multicast: nothing leaves the host
hosts:
  local: {address: 127.0.0.1}
services:
  bridge:
    restart: never             # a bridge crash ends the run: the driver has braked, look at the log first
  trajectory: {restart: on-failure, max_restarts: 3, restart_delay_ms: 500}
  estimator: {restart: on-failure, max_restarts: 3, restart_delay_ms: 500}
  controller: {restart: on-failure, max_restarts: 3, restart_delay_ms: 500}
  recorder: {}
