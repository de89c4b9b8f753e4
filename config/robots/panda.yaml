# rmc robot file (docs/robot.md): a Franka Emika Panda as a deployment on the arm needs it. No plant: the services
# read only this (rmc-bridge --robot config/robots/panda.yaml ...); a scenario adds the plant (robot: this file).
robot: panda.urdf            # or {urdf: panda.urdf, base: panda_link0, tip: panda_hand_tcp}
gravity: [0, 0, -9.81]       # in the URDF's root frame [m/s^2]
rate_hz: 1000                # the control rate [Hz]
controller:
  scheme: computed_torque    # rmc sim --list-schemes --robot config/robots/panda.urdf lists the schemes and gains
estimator:
  initial: nominal
safety:
  collision:
    enabled: true
trajectory:                  # limits for goals (URDF velocity limits; max_acceleration per joint [rad/s^2])
  max_acceleration: [6, 6, 6, 6, 7, 7, 7]
driver:
  name: sim                  # on the arm: the vendor's driver plugin (librmc_driver_<name>.so)
  options:
    scenario: ../scenarios/panda_computed_torque.yaml  # sim driver: the scenario whose plant is simulated
