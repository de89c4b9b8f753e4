# robot_workstation.yaml with DDS Security: every participant authenticates with its enclave's identity from the
# keystore (SROS2 layout, deploy/security/) and may only publish and subscribe what its permissions allow.
# One vendor for every participant: the vendors' secure handshakes do not interoperate (deploy/README.md).
# Copy each host's enclaves (and nothing else) to that host: the robot needs enclaves/rmc/bridge only.
scenario: ../../config/scenarios/panda_pick_and_place.yaml
config: ../../config/rmc.yaml
mode: realtime
domain: 17
dds: cyclonedds
discovery:
  mode: unicast
security:
  enabled: true
  keystore: /etc/rmc/keystore  # enclaves/rmc/<service>/{cert.pem,key.pem,...}
hosts:
  robot: {address: 192.168.10.2, interface: 192.168.10.2}
  workstation: {address: 192.168.10.1, interface: 192.168.10.1}
services:
  bridge: {host: robot, restart: on-failure, max_restarts: 2, restart_delay_ms: 1000}
  trajectory: {host: workstation, restart: on-failure, max_restarts: 5, restart_delay_ms: 500}
  estimator: {host: workstation, restart: on-failure, max_restarts: 5, restart_delay_ms: 500}
  controller: {host: workstation, restart: on-failure, max_restarts: 5, restart_delay_ms: 500}
  recorder: {host: workstation}   # enclave /rmc/recorder
