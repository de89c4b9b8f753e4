# panda, adaptive_slotine_li: a pick-and-place cycle through joint-space waypoints (home -> pick -> lift ->
# place -> home) with dwells to grasp and release; the plant carries a 2 kg payload at the TCP that the
# controller does not know (as in panda_payload_multisine.yaml). The waypoint spline is C2 (continuous q, qd,
# qdd), at rest at the ends and the dwells, and within the URDF velocity limits and the default acceleration
# limits (3 x velocity limit): no segment needs stretching. Gains: the scheme's defaults.
# Run: build/bin/rmc sim config/scenarios/panda_pick_and_place.yaml --out /tmp/pick_and_place.csv
robot: ../robots/panda.urdf
duration_s: 7.5
rate_hz: 1000
plant:
  initial_q: [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]
  initial_qd: 0
  payload:
    link: panda_hand_tcp
    mass: 2
    com: [0, 0, 0]
    inertia: [0.002, 0.002, 0.002]
trajectory:
  waypoints:
    points:
      - [0.6, 0.35, 0, -2.0, 0, 2.35, 1.385]               # pick: reach down in front, to the left
      - [0.6, 0.0, 0, -2.0, 0, 2.0, 1.385]                 # lift
      - [-0.6, 0.35, 0, -2.0, 0, 2.35, 0.185]              # place: swing to the right and down
      - [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]   # return home
    durations: [1.5, 0.8, 2.0, 1.5]   # motion time of each segment [s]
    dwell_s: [0.5, 0, 0.5, 0]         # grasp at pick, release at place [s]
  respect_limits: true
controller:
  scheme: adaptive_slotine_li
estimator:
  initial: nominal
