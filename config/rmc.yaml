# Deployment config of the rmc services (--config config/rmc.yaml). Every key is optional; the values below
# are the built-in defaults. Precedence: command-line flag > environment (RMC_DDS, RMC_DDS_DOMAIN,
# RMC_DDS_LOOPBACK) > this file > default. Unknown keys are errors (named with their path).
# Generated from services/common/deployment_config.cpp (the one declaration of every key; ctest
# DeploymentConfig.* checks this file and the defaults against it).
transport:
  dds: cyclonedds                  # cyclonedds | fastdds | inprocess (--dds; per service in rmc launch: --dds-bridge
                                   #   ...)
  domain: 0                        # DDS domain id 0..232 (--domain)
  loopback_only: false             # 127.0.0.1 only (--loopback); all services on one host
  fastdds_shared_memory: false     # Fast DDS shared-memory transport + data sharing (off: kill -9 of a peer stalls
                                   #   2.9 SHM ports)
  estimate_deadline_periods: 10    # integer >= 1: the estimate is stale after N control periods -> controller
                                   #   DEGRADED (nominal model)
  lockstep_step_timeout_s: 10      # [s] > 0, lockstep: a step that does not complete in this time ends the run with
                                   #   an error
  peers: []                        # unicast discovery: IPv4 address of every host (this one too); multicast off
                                   #   (--peer)
  interface: ""                    # IPv4 address of the interface DDS uses, e.g. the robot network's (--interface)
  fastdds_discovery_server: ""     # Fast DDS only: IP:PORT of `fastdds discovery -i 0 -l IP -p PORT`
                                   #   (--discovery-server)
  security:
    enabled: false                 # DDS Security (--security, env RMC_SECURITY_ENABLE=1); single-vendor only
    keystore: ""                   # keystore from deploy/security/rmc-keystore create (relative: to this file)
                                   #   (--keystore)
    enclave: ""                    # identity in the keystore; empty = /rmc/<role> (--enclave)
  qos: {}                          # per-topic overrides of the QoS table (docs/transport-design.md (c)), e.g.
                                   #   {torque_command: {deadline_ms: 2}}: reliability, durability, history, depth,
                                   #   max_samples, deadline_ms, liveliness_ms, watchdog_ms, ownership,
                                   #   max_blocking_ms
bridge:
  driver: sim                      # driver plugin: a name (lib/librmc_driver_NAME.so) or a path (--driver; else the
                                   #   robot file's driver.name)
  driver_options: {}               # the driver's options, passed as YAML (else the robot file's driver.options)
  controllers: [controller]        # controller ids whose commands are applied (--controllers; "*" = any)
  safety_requesters: [operator, rmc-safety-*] # issuers whose safety requests are accepted (--safety-requesters; a
                                   #   trailing * is a prefix; "*" = any)
  black_box_dir: ""                # write the last 2 s before every protective stop and fault as CSV here
                                   #   (--black-box-dir; empty: none)
  supervisor:
    command_timeout_ms: 20         # [ms] > 0: no valid command this long in ACTIVE -> STOPPING (default 20 periods:
                                   #   20 ms at 1 kHz)
    max_torque_rate: 5000          # [N m/s] >= 0 per joint, real time (lockstep: off); 0 = off
    effort_limits: []              # [N m] > 0, scalar or one per joint; empty: the URDF's
    stop_deceleration: 10          # [rad/s^2] > 0 per joint (scalar or list) during STOPPING
    stop_gain: 50                  # [1/s] > 0, STOPPING: a = -clamp(stop_gain qd, stop_deceleration)
    stop_velocity_tolerance: 0.001 # [rad/s] > 0: STOPPING -> HOLD below this (or after the stop time budget)
    hold_kp: 400                   # [1/s^2] >= 0, HOLD stiffness through the whole M(q_hold) (not its diagonal): tau
                                   #   = g(q) + M(q_hold) (hold_kp (q_hold - q) - hold_kd qd) - d (d: the momentum
                                   #   observer's estimate), every mode omega^2 = hold_kp
    hold_kd: 40                    # [1/s] >= 0, HOLD damping through M(q_hold): 2 zeta omega = hold_kd (critical)
    fallback_effort: 1000          # [N m] > 0: limit of joints whose URDF has no effort limit (effort="0")
    check_position_limits: true    # q outside the URDF limits -> STOPPING
    position_limit_margin: 0       # [rad] >= 0 tolerance beyond the limits
    check_velocity_limits: true    # |qd| above velocity_limit_factor x the URDF limit -> STOPPING
    velocity_limit_factor: 1.0     # >= 0
    auto_enable: true              # HOLD -> ACTIVE on the first valid command (false: needs an enable request)
    reactivate_delay_ms: 100       # [ms] >= 0: after a controlled stop, time in HOLD before commands re-activate
controller:
  strength: 100                    # integer 0..100000: ownership strength of torque_command (--strength); hot
                                   #   standby: lower
