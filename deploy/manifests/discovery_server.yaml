# Fast DDS discovery server: instead of every participant announcing itself to every other (multicast or
# unicast peers), each is a client of one `fastdds discovery` server. For larger deployments (many hosts or
# participants) and networks without multicast. Fast DDS only: Cyclone DDS has no discovery-server client, so
# every service and the recorder must be fastdds (rmc launch refuses a cyclonedds one).
# `rmc launch --host workstation` starts the server (fast-discovery-server -i 0 -l 192.168.10.1 -p 11811) and
# supervises it; set discovery.server.start: false to run it yourself.
scenario: ../../config/scenarios/panda_pick_and_place.yaml
config: ../../config/rmc.yaml
mode: realtime
domain: 17
dds: fastdds
discovery:
  mode: server
  server: {host: workstation, port: 11811, start: true}
hosts:
  robot: {address: 192.168.10.2, interface: 192.168.10.2}
  workstation: {address: 192.168.10.1, interface: 192.168.10.1}
services:
  bridge: {host: robot, restart: on-failure, max_restarts: 2, restart_delay_ms: 1000}
  trajectory: {host: workstation, restart: on-failure, max_restarts: 5, restart_delay_ms: 500}
  estimator: {host: workstation, restart: on-failure, max_restarts: 5, restart_delay_ms: 500}
  controller: {host: workstation, restart: on-failure, max_restarts: 5, restart_delay_ms: 500}
  recorder: {host: workstation}
