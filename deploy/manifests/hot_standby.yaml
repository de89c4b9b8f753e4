# Hot standby: two controllers on torque_command with exclusive ownership, strengths 100 and 50. The bridge
# applies the strongest controller that answered each step; when controller-a dies the bridge follows
# controller-b without a controlled stop, and the supervisor restarts controller-a, which takes over again.
#   rmc launch --manifest deploy/manifests/hot_standby.yaml --out /tmp/standby.csv
scenario: ../../config/scenarios/panda_pick_and_place.yaml
config: ../../config/rmc.yaml
mode: realtime
domain: 0
dds: cyclonedds
loopback: true
hosts:
  local: {address: 127.0.0.1}
services:
  bridge: {restart: never}
  trajectory: {restart: on-failure, max_restarts: 3, restart_delay_ms: 500}
  estimator: {restart: on-failure, max_restarts: 3, restart_delay_ms: 500}
  controller:
    - {name: controller-a, strength: 100, restart: on-failure, max_restarts: 10, restart_delay_ms: 200}
    - {name: controller-b, strength: 50, restart: on-failure, max_restarts: 10, restart_delay_ms: 200}
  recorder: {}
