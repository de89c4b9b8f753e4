# Two hosts: the bridge (driver, safety supervisor) on the robot's computer, everything else and the recorder on
# the workstation. Unicast discovery: every participant announces itself to both addresses (no multicast on
# the link). Start the robot side first or second, the order does not matter:
#   robot$        rmc launch --manifest robot_workstation.yaml --host robot
#   workstation$  rmc launch --manifest robot_workstation.yaml --host workstation --out run.csv
# The robot's launch ends when its bridge exits; the workstation's when the bridge reports EXITED.
scenario: ../../config/scenarios/panda_pick_and_place.yaml
config: ../../config/rmc.yaml
mode: realtime
domain: 17
dds: cyclonedds
discovery:
  mode: unicast                # --peer 192.168.10.2 --peer 192.168.10.1 for every service
hosts:
  robot: {address: 192.168.10.2, interface: 192.168.10.2}
  workstation: {address: 192.168.10.1, interface: 192.168.10.1}
services:
  bridge:
    host: robot
    restart: on-failure        # a restarted bridge starts a new session in HOLD; the controller re-activates it
    max_restarts: 2
    restart_delay_ms: 1000
    args: [--driver, sim]
  trajectory: {host: workstation, restart: on-failure, max_restarts: 5, restart_delay_ms: 500}
  estimator: {host: workstation, restart: on-failure, max_restarts: 5, restart_delay_ms: 500}
  controller: {host: workstation, restart: on-failure, max_restarts: 5, restart_delay_ms: 500}
  recorder: {host: workstation}
