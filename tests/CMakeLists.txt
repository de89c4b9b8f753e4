find_package(GTest REQUIRED)
include(GoogleTest)

# Paths the tests read: the robots in config/ and the built tools.
set(RMC_TEST_DEFINITIONS
  RMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RMC_BINARY_DIR="${CMAKE_BINARY_DIR}")

function(rmc_add_gtest name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE rmc::dynamics rmc_warnings GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(${name} PRIVATE ${RMC_TEST_DEFINITIONS})
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

rmc_add_gtest(rmc_test_dynamics
  dynamics/identities_test.cpp
  dynamics/urdf_model_builder_test.cpp
  dynamics/urdf_validation_test.cpp
  dynamics/inertial_parameters_test.cpp
  dynamics/kinematics_test.cpp
  math/sincos_test.cpp)
target_link_libraries(rmc_test_dynamics PRIVATE rmc_test_support)
target_link_libraries(rmc_test_dynamics PRIVATE tinyxml2::tinyxml2)   # urdf_validation_test edits real URDFs

# Seeded URDF loader fuzzing, bounded in cases and time (label fuzz).
add_executable(rmc_test_urdf_fuzz dynamics/urdf_fuzz_test.cpp)
target_link_libraries(rmc_test_urdf_fuzz PRIVATE rmc::dynamics rmc_warnings tinyxml2::tinyxml2
                      GTest::gtest GTest::gtest_main)
target_include_directories(rmc_test_urdf_fuzz PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                           ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(rmc_test_urdf_fuzz PRIVATE ${RMC_TEST_DEFINITIONS})
gtest_discover_tests(rmc_test_urdf_fuzz DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 300 LABELS fuzz)

rmc_add_gtest(rmc_test_kdl dynamics/kdl_agreement_test.cpp)
target_link_libraries(rmc_test_kdl PRIVATE rmc_test_support)

# Its own binary: it replaces malloc to count allocations.
rmc_add_gtest(rmc_test_allocation dynamics/no_allocation_test.cpp)
target_link_libraries(rmc_test_allocation PRIVATE rmc_test_support)

rmc_add_gtest(rmc_test_cli cli/dynamics_cli_test.cpp)
target_link_libraries(rmc_test_cli PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(rmc_test_cli rmc)

# Refused flag values and messages of rmc launch / topic / safety (no DDS participant; issue 10, items 12-16).
rmc_add_gtest(rmc_test_launch_flags cli/launch_flags_test.cpp)
add_dependencies(rmc_test_launch_flags rmc)

# The default goal id of rmc goal (cli/goal_id.hpp; issue 10 item 15).
rmc_add_gtest(rmc_test_goal_id cli/goal_id_test.cpp)
target_include_directories(rmc_test_goal_id PRIVATE ${PROJECT_SOURCE_DIR}/cli)

# Control schemes and the single-process simulation: every *_test.cpp of the folder (one file per scheme group).
file(GLOB RMC_CONTROL_TESTS CONFIGURE_DEPENDS control/*_test.cpp)
list(FILTER RMC_CONTROL_TESTS EXCLUDE REGEX "no_allocation_test")
if(RMC_CONTROL_TESTS)
  rmc_add_gtest(rmc_test_control ${RMC_CONTROL_TESTS})
  target_link_libraries(rmc_test_control PRIVATE rmc::control rmc::sim)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/control/no_allocation_test.cpp)
  rmc_add_gtest(rmc_test_control_allocation control/no_allocation_test.cpp)
  target_link_libraries(rmc_test_control_allocation PRIVATE rmc::control rmc::sim rmc_test_support)
endif()
file(GLOB RMC_SIM_TESTS CONFIGURE_DEPENDS sim/*_test.cpp)
if(RMC_SIM_TESTS)
  rmc_add_gtest(rmc_test_sim ${RMC_SIM_TESTS})
  target_link_libraries(rmc_test_sim PRIVATE rmc::control rmc::sim nlohmann_json::nlohmann_json)
  add_dependencies(rmc_test_sim rmc)
  # Seeded scenario fuzzing, bounded in cases (600) and time (60 s) (label fuzz; issue 10).
  add_executable(rmc_test_scenario_fuzz sim/scenario_fuzz.cpp)
  target_link_libraries(rmc_test_scenario_fuzz PRIVATE rmc::control rmc::sim rmc_warnings GTest::gtest GTest::gtest_main)
  target_compile_definitions(rmc_test_scenario_fuzz PRIVATE ${RMC_TEST_DEFINITIONS})
  gtest_discover_tests(rmc_test_scenario_fuzz DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 300 LABELS fuzz)
endif()

# The services' cores (fault logic with an injected clock, no DDS): controller, estimator, trajectory, bridge.
file(GLOB RMC_CORE_TESTS CONFIGURE_DEPENDS core/*_test.cpp)
rmc_add_gtest(rmc_test_core ${RMC_CORE_TESTS})
target_link_libraries(rmc_test_core PRIVATE rmc_service_core rmc_bridge_core rmc::sim)
target_include_directories(rmc_test_core PRIVATE ${PROJECT_SOURCE_DIR}/services)

# Robot files (no plant) and scenarios built on them; the trajectory generator's start at the measured position.
rmc_add_gtest(rmc_test_robot robot/robot_config_test.cpp)
target_link_libraries(rmc_test_robot PRIVATE rmc::robot rmc::sim rmc_service_core)

# The deployment config declared once (services/common/deployment_config.cpp): config/rmc.yaml generated from it.
rmc_add_gtest(rmc_test_deployment_config services/deployment_config_test.cpp)
target_link_libraries(rmc_test_deployment_config PRIVATE rmc_service_common rmc::safety)
target_include_directories(rmc_test_deployment_config PRIVATE ${PROJECT_SOURCE_DIR}/services)

# The recorder of `rmc launch` without DDS (services/recorder: RecordAssembler).
rmc_add_gtest(rmc_test_recorder recorder/record_assembler_test.cpp)
target_link_libraries(rmc_test_recorder PRIVATE rmc_recorder)

# Transport backends (one binary per vendor, plus the cross-vendor and in-process tests). Each DDS test uses a
# domain id of its own (see tests/transport/README.md) so that tests can run in parallel.
file(GLOB RMC_TRANSPORT_TESTS CONFIGURE_DEPENDS transport/transport_*_test.cpp)
if(RMC_TRANSPORT_TESTS)
  rmc_add_gtest(rmc_test_transport ${RMC_TRANSPORT_TESTS})
  target_link_libraries(rmc_test_transport PRIVATE rmc::transport_all yaml-cpp)
endif()
file(GLOB RMC_FASTDDS_TESTS CONFIGURE_DEPENDS transport/fastdds_*_test.cpp)
if(RMC_WITH_FASTDDS AND RMC_FASTDDS_TESTS)
  rmc_add_gtest(rmc_test_transport_fastdds ${RMC_FASTDDS_TESTS})
  target_link_libraries(rmc_test_transport_fastdds PRIVATE rmc::transport_all)
endif()
file(GLOB RMC_CYCLONEDDS_TESTS CONFIGURE_DEPENDS transport/cyclonedds_*_test.cpp)
if(RMC_WITH_CYCLONEDDS AND RMC_CYCLONEDDS_TESTS)
  rmc_add_gtest(rmc_test_transport_cyclonedds ${RMC_CYCLONEDDS_TESTS})
  target_link_libraries(rmc_test_transport_cyclonedds PRIVATE rmc::transport_all CycloneDDS::ddsc)
  # cyclonedds_log_sink_test.cpp tests the backend's private log sink.
  target_include_directories(rmc_test_transport_cyclonedds PRIVATE ${PROJECT_SOURCE_DIR}/common/src/transport/cyclonedds)
endif()
file(GLOB RMC_INTEROP_TESTS CONFIGURE_DEPENDS transport/interop_*_test.cpp)
if(RMC_WITH_FASTDDS AND RMC_WITH_CYCLONEDDS AND RMC_INTEROP_TESTS)
  rmc_add_gtest(rmc_test_transport_interop ${RMC_INTEROP_TESTS})
  target_link_libraries(rmc_test_transport_interop PRIVATE rmc::transport_all)
endif()
# Hot-path allocation of the transports: its own binary (it replaces malloc).
file(GLOB RMC_TRANSPORT_ALLOCATION_TESTS CONFIGURE_DEPENDS transport/allocation_*_test.cpp)
if(RMC_TRANSPORT_ALLOCATION_TESTS)
  rmc_add_gtest(rmc_test_transport_allocation ${RMC_TRANSPORT_ALLOCATION_TESTS})
  target_link_libraries(rmc_test_transport_allocation PRIVATE rmc::transport_all rmc_service_common rmc_test_support)
endif()

# Bridge: safety supervisor, driver plugins.
file(GLOB RMC_BRIDGE_TESTS CONFIGURE_DEPENDS bridge/*_test.cpp)
if(RMC_BRIDGE_TESTS)
  rmc_add_gtest(rmc_test_bridge ${RMC_BRIDGE_TESTS})
  target_link_libraries(rmc_test_bridge PRIVATE rmc_bridge_core rmc::sim rmc::control)
  add_dependencies(rmc_test_bridge rmc_driver_sim)
endif()

# Safety library: momentum observer, `safety:` settings, black box, supervisor in the closed loop (the
# supervisor's unit and allocation tests are in bridge/, where they were before the move).
file(GLOB RMC_SAFETY_TESTS CONFIGURE_DEPENDS safety/*_test.cpp)
if(RMC_SAFETY_TESTS)
  rmc_add_gtest(rmc_test_safety ${RMC_SAFETY_TESTS})
  target_link_libraries(rmc_test_safety PRIVATE rmc::safety rmc::sim rmc::control)
endif()

rmc_add_gtest(rmc_test_topic_cli cli/topic_cli_test.cpp)
target_link_libraries(rmc_test_topic_cli PRIVATE rmc::transport_all nlohmann_json::nlohmann_json)
add_dependencies(rmc_test_topic_cli rmc)

# ---- Multi-process tests over real DDS participants (label dds) -----------------------------------------------
# Each gets a DDS domain id of its own (120-139; tests/transport/README.md) and the loopback interface, so tests
# run in parallel and never meet a developer's domain 0. The cleanup fixture removes Fast DDS shared-memory
# files left by killed processes.
add_test(NAME dds.shm_cleanup COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/dds/clean_shm.sh)
set_tests_properties(dds.shm_cleanup PROPERTIES FIXTURES_CLEANUP dds_shm LABELS dds)

set(RMC_DDS_NEXT_DOMAIN 120)
function(rmc_lockstep_test name scenario)
  cmake_parse_arguments(ARG "" "" "LAUNCH;SETS" ${ARGN})
  set(domain ${RMC_DDS_NEXT_DOMAIN})
  math(EXPR next "${RMC_DDS_NEXT_DOMAIN} + 1")
  set(RMC_DDS_NEXT_DOMAIN ${next} PARENT_SCOPE)
  add_test(NAME dds.lockstep.${name}
    COMMAND ${CMAKE_COMMAND} -DRMC=$<TARGET_FILE:rmc> -DSCENARIO=${PROJECT_SOURCE_DIR}/config/scenarios/${scenario}
            "-DLAUNCH_ARGS=--domain;${domain};--loopback;${ARG_LAUNCH}" "-DSETS=${ARG_SETS}"
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/lockstep/${name} -P ${CMAKE_CURRENT_SOURCE_DIR}/dds/compare_lockstep.cmake)
  set_tests_properties(dds.lockstep.${name} PROPERTIES LABELS "dds;multiprocess" TIMEOUT 300
                       FIXTURES_REQUIRED dds_shm)
endfunction()

# Through protective stops (issue 13): panda_pd_gravity leaves ACTIVE at step 2 (VELOCITY_LIMIT), stops and holds;
# lockstep still equals rmc sim byte for byte (the trajectory generator holds as rmc sim's loop does). Domains 62-63.
foreach(vendor cyclonedds mixed)
  set(_args "--domain;62;--loopback;--dds;cyclonedds")
  if(vendor STREQUAL "mixed")
    set(_args "--domain;63;--loopback;--dds;cyclonedds;--dds-bridge;fastdds;--dds-trajectory;fastdds")
  endif()
  add_test(NAME dds.lockstep.protective_stop.panda.${vendor}
    COMMAND ${CMAKE_COMMAND} -DRMC=$<TARGET_FILE:rmc> -DSCENARIO=${PROJECT_SOURCE_DIR}/config/scenarios/panda_pd_gravity.yaml
            "-DLAUNCH_ARGS=${_args}" "-DSETS=duration_s=1.5"
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/lockstep/protective_stop.panda.${vendor} -P ${CMAKE_CURRENT_SOURCE_DIR}/dds/compare_lockstep.cmake)
  set_tests_properties(dds.lockstep.protective_stop.panda.${vendor} PROPERTIES LABELS "dds;multiprocess;safety" TIMEOUT 300
                       FIXTURES_REQUIRED dds_shm)
endforeach()

# Several schemes (no estimator; parameter adaptation; bound estimation; disturbance observer), each vendor, mixed.
rmc_lockstep_test(pd_gravity.fastdds planar2_pd_gravity.yaml LAUNCH --dds fastdds)
rmc_lockstep_test(pd_gravity.cyclonedds planar2_pd_gravity.yaml LAUNCH --dds cyclonedds)
rmc_lockstep_test(adaptive_slotine_li.panda.fastdds panda_adaptive_slotine_li.yaml LAUNCH --dds fastdds
                  SETS duration_s=1.5)
rmc_lockstep_test(adaptive_slotine_li.panda.cyclonedds panda_adaptive_slotine_li.yaml LAUNCH --dds cyclonedds
                  SETS duration_s=1.5)
rmc_lockstep_test(adaptive_slotine_li.panda.mixed panda_adaptive_slotine_li.yaml
                  LAUNCH --dds cyclonedds --dds-bridge fastdds --dds-trajectory fastdds SETS duration_s=1.5)
rmc_lockstep_test(adaptive_robust.cyclonedds planar2_adaptive_robust.yaml LAUNCH --dds cyclonedds)
rmc_lockstep_test(adaptive_robust.mixed planar2_adaptive_robust.yaml
                  LAUNCH --dds fastdds --dds-bridge cyclonedds --dds-recorder cyclonedds)
rmc_lockstep_test(dob.fastdds planar2_dob.yaml LAUNCH --dds fastdds)
rmc_lockstep_test(nonlinear_dob.mixed puma560_nonlinear_dob.yaml LAUNCH --dds fastdds --dds-controller cyclonedds
                  SETS duration_s=1)
rmc_lockstep_test(computed_torque.puma560.cyclonedds puma560_computed_torque.yaml LAUNCH --dds cyclonedds
                  SETS duration_s=1)
# Start order does not matter: every order reaches running, and the run is still identical.
rmc_lockstep_test(start_order.bridge_last planar2_adaptive_slotine_li.yaml
                  LAUNCH --dds cyclonedds --start-order trajectory,estimator,controller,bridge --start-delay 0.4
                  SETS duration_s=1)
rmc_lockstep_test(start_order.controller_last planar2_adaptive_slotine_li.yaml
                  LAUNCH --dds fastdds --start-order bridge,estimator,trajectory,controller --start-delay 0.4
                  SETS duration_s=1)
rmc_lockstep_test(start_order.estimator_first_mixed planar2_adaptive_slotine_li.yaml
                  LAUNCH --dds fastdds --dds-estimator cyclonedds --start-order estimator,controller,bridge,trajectory
                  --start-delay 0.4 SETS duration_s=1)

# rmc launch reports one row count (issue 10 item 17): the "run record" line, the recorder's EXITED status and the
# CSV's data rows, in lockstep (domain 185) and in real time (186).
add_executable(rmc_test_launch_record_rows cli/launch_record_rows_test.cpp)
target_link_libraries(rmc_test_launch_record_rows PRIVATE rmc_warnings GTest::gtest GTest::gtest_main)
target_compile_definitions(rmc_test_launch_record_rows PRIVATE ${RMC_TEST_DEFINITIONS})
target_include_directories(rmc_test_launch_record_rows PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
add_dependencies(rmc_test_launch_record_rows rmc rmc-bridge rmc-controller rmc-estimator rmc-trajectory)
add_test(NAME dds.lockstep.LaunchRecordRows.cyclonedds
         COMMAND rmc_test_launch_record_rows --gtest_filter=Modes/LaunchRecordRows.*/lockstep)
set_tests_properties(dds.lockstep.LaunchRecordRows.cyclonedds PROPERTIES LABELS "dds;multiprocess;cli" TIMEOUT 300
                     FIXTURES_REQUIRED dds_shm)
add_test(NAME dds.realtime.LaunchRecordRows.cyclonedds
         COMMAND rmc_test_launch_record_rows --gtest_filter=Modes/LaunchRecordRows.*/realtime)
set_tests_properties(dds.realtime.LaunchRecordRows.cyclonedds PROPERTIES LABELS "dds;multiprocess;realtime;cli"
                     TIMEOUT 180 RUN_SERIAL TRUE FIXTURES_REQUIRED dds_shm)

# Every one of the 24 start orders (domain 133).
add_test(NAME dds.lockstep.every_start_order
  COMMAND ${CMAKE_COMMAND} -DRMC=$<TARGET_FILE:rmc>
          -DSCENARIO=${PROJECT_SOURCE_DIR}/config/scenarios/planar2_adaptive_slotine_li.yaml
          "-DLAUNCH_ARGS=--domain;133;--loopback;--dds;cyclonedds;--dds-bridge;fastdds"
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/lockstep/every_start_order -P ${CMAKE_CURRENT_SOURCE_DIR}/dds/every_start_order.cmake)
set_tests_properties(dds.lockstep.every_start_order PROPERTIES LABELS "dds;multiprocess" TIMEOUT 900
                     FIXTURES_REQUIRED dds_shm)

# Real-time multi-process tests (kill -9, hot standby, garbage): timing-sensitive, so they run alone.
add_executable(rmc_test_realtime dds/realtime_test.cpp)
target_link_libraries(rmc_test_realtime PRIVATE rmc::transport_all rmc_warnings GTest::gtest GTest::gtest_main)
target_compile_definitions(rmc_test_realtime PRIVATE ${RMC_TEST_DEFINITIONS})
target_include_directories(rmc_test_realtime PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
add_dependencies(rmc_test_realtime rmc rmc-bridge rmc-controller rmc-estimator rmc-trajectory)
# One ctest case per test and vendor (gtest_discover_tests keeps only the first item of a LABELS list). The
# services run SCHED_FIFO (RMC_RT_PRIORITY, as `rmc launch` makes them by default where allowed); label realtime.
foreach(case KillControllerStopsWithinBoundAndRestartResumesWithoutJump HotStandbyTakesOverWithoutAStop
             HotStandbyWithAnotherSchemeTakesOver
             GarbageIsRejectedAndNeverReachesTheDriver GoalsOutsideTheJointLimitsAreRefusedAndValidGoalsAreFollowed
             RepeatedKillOfTheControllerLeavesTheBridgeRunning)
  foreach(vendor cyclonedds fastdds)
    add_test(NAME dds.realtime.${case}.${vendor}
             COMMAND rmc_test_realtime --gtest_filter=Vendors/RealTime.${case}/${vendor})
    set_tests_properties(dds.realtime.${case}.${vendor} PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE
                         LABELS "dds;multiprocess;realtime" FIXTURES_REQUIRED dds_shm ENVIRONMENT "RMC_RT_PRIORITY=40")
  endforeach()
endforeach()

# ---- netns (helper N) begin
# Two-host tests in network namespaces (robot, workstation) joined by a veth pair; network faults (label netns).
add_subdirectory(netns)
# ---- netns (helper N) end

# ---- security (helper S) begin
# DDS Security: keystore tooling (deploy/security/rmc-keystore) and secured participants (label security).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/security/CMakeLists.txt)
  add_subdirectory(security)
endif()
# ---- security (helper S) end

# ---- deploy (helper L) begin
# Deployment: manifests (rmc launch --manifest), supervision, install step and systemd units. DDS domains 231-232
# (tests/transport/README.md: spare range).
add_executable(rmc_test_launch_manifest cli/launch_manifest_test.cpp)
target_link_libraries(rmc_test_launch_manifest PRIVATE rmc_warnings GTest::gtest GTest::gtest_main)
target_compile_definitions(rmc_test_launch_manifest PRIVATE ${RMC_TEST_DEFINITIONS})
target_include_directories(rmc_test_launch_manifest PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
add_dependencies(rmc_test_launch_manifest rmc)
gtest_discover_tests(rmc_test_launch_manifest DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120 LABELS deploy)
add_test(NAME deploy.manifest_lockstep_equals_sim
  COMMAND ${CMAKE_COMMAND} -DRMC=$<TARGET_FILE:rmc> -DMANIFEST=${PROJECT_SOURCE_DIR}/deploy/manifests/one_host_lockstep.yaml
          -DSCENARIO=${PROJECT_SOURCE_DIR}/config/scenarios/planar2_adaptive_slotine_li.yaml "-DLAUNCH_ARGS=--domain;231"
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/deploy/manifest_lockstep -P ${CMAKE_CURRENT_SOURCE_DIR}/deploy/manifest_lockstep.cmake)
set_tests_properties(deploy.manifest_lockstep_equals_sim PROPERTIES LABELS "deploy;dds;multiprocess" TIMEOUT 300
                     RUN_SERIAL TRUE FIXTURES_REQUIRED dds_shm)
add_test(NAME deploy.discovery_server_lockstep
  COMMAND ${CMAKE_COMMAND} -DRMC=$<TARGET_FILE:rmc> -DMANIFEST=${CMAKE_CURRENT_SOURCE_DIR}/deploy/discovery_server_lockstep.yaml
          -DSCENARIO=${PROJECT_SOURCE_DIR}/config/scenarios/planar2_adaptive_slotine_li.yaml "-DLAUNCH_ARGS=--domain;231"
          "-DGONE=[f]ast-discovery-server -i 0 -l 127.0.0.1 -p 11931"
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/deploy/discovery_server_lockstep -P ${CMAKE_CURRENT_SOURCE_DIR}/deploy/manifest_lockstep.cmake)
set_tests_properties(deploy.discovery_server_lockstep PROPERTIES LABELS "deploy;dds;multiprocess" TIMEOUT 300
                     RUN_SERIAL TRUE FIXTURES_REQUIRED dds_shm)
add_test(NAME deploy.unicast_lockstep
  COMMAND ${CMAKE_COMMAND} -DRMC=$<TARGET_FILE:rmc> -DMANIFEST=${CMAKE_CURRENT_SOURCE_DIR}/deploy/unicast_lockstep.yaml
          -DSCENARIO=${PROJECT_SOURCE_DIR}/config/scenarios/planar2_adaptive_slotine_li.yaml "-DLAUNCH_ARGS=--domain;232"
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/deploy/unicast_lockstep -P ${CMAKE_CURRENT_SOURCE_DIR}/deploy/manifest_lockstep.cmake)
set_tests_properties(deploy.unicast_lockstep PROPERTIES LABELS "deploy;dds;multiprocess" TIMEOUT 300
                     RUN_SERIAL TRUE FIXTURES_REQUIRED dds_shm)
add_executable(rmc_test_launch_supervision deploy/launch_supervision_test.cpp)
target_link_libraries(rmc_test_launch_supervision PRIVATE rmc::transport_all rmc_warnings GTest::gtest GTest::gtest_main)
target_compile_definitions(rmc_test_launch_supervision PRIVATE ${RMC_TEST_DEFINITIONS})
add_dependencies(rmc_test_launch_supervision rmc rmc-bridge rmc-controller rmc-estimator rmc-trajectory)
gtest_discover_tests(rmc_test_launch_supervision DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE LABELS "deploy;dds;multiprocess" FIXTURES_REQUIRED dds_shm)
add_test(NAME deploy.two_launches COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy/two_launches_test.sh ${PROJECT_SOURCE_DIR}
                                         $<TARGET_FILE:rmc> 232)
set_tests_properties(deploy.two_launches PROPERTIES LABELS "deploy;dds;multiprocess" TIMEOUT 400 RUN_SERIAL TRUE
                     FIXTURES_REQUIRED dds_shm)
add_test(NAME deploy.install COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy/install_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(deploy.install PROPERTIES LABELS "deploy;dds" SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE
                     FIXTURES_REQUIRED dds_shm)
# The record covers every fault (issue 13, part 5): kill -9 of the controller in real time, the record reaches the
# end of the bridge's run and the launch fails naming it. Domain 81, the services at SCHED_FIFO 40 where allowed.
add_executable(rmc_test_launch_fault_record deploy/launch_fault_record_test.cpp)
target_link_libraries(rmc_test_launch_fault_record PRIVATE rmc::transport_all rmc_warnings GTest::gtest GTest::gtest_main)
target_compile_definitions(rmc_test_launch_fault_record PRIVATE ${RMC_TEST_DEFINITIONS})
add_dependencies(rmc_test_launch_fault_record rmc rmc-bridge rmc-controller rmc-estimator rmc-trajectory)
gtest_discover_tests(rmc_test_launch_fault_record DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE LABELS "dds;multiprocess;realtime" ENVIRONMENT "RMC_RT_PRIORITY=40"
             FIXTURES_REQUIRED dds_shm)
# ---- deploy (helper L) end

# The supervisor on the real-time path (issue 13): collision (with the bridge's black box) and a joint driven
# towards its limit, a tracking-error limit, four services over DDS at SCHED_FIFO 40 where allowed; domains 70-75.
set(_safety_domain 70)
foreach(case collision tracking limit)
  foreach(vendor cyclonedds fastdds)
    add_test(NAME safety.realtime.${case}.${vendor}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/safety/realtime_safety_test.sh $<TARGET_FILE:rmc> ${PROJECT_SOURCE_DIR}
                     ${vendor} ${_safety_domain} ${case} ${CMAKE_CURRENT_BINARY_DIR}/safety_realtime/${case}_${vendor})
    set_tests_properties(safety.realtime.${case}.${vendor} PROPERTIES LABELS "dds;multiprocess;realtime;safety"
                         TIMEOUT 120 RUN_SERIAL TRUE ENVIRONMENT "RMC_RT_PRIORITY=40" FIXTURES_REQUIRED dds_shm)
    math(EXPR _safety_domain "${_safety_domain} + 1")
  endforeach()
endforeach()

# Operating a running robot (issue 14): rmc switch / param / payload against the four services in real time
# (SCHED_FIFO 40 where allowed); domains 76-79.
set(_live_domain 76)
foreach(case switch payload)
  foreach(vendor cyclonedds fastdds)
    add_test(NAME cli.live.${case}.${vendor}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/live_operation_test.sh $<TARGET_FILE:rmc> ${PROJECT_SOURCE_DIR}
                     ${vendor} ${_live_domain} ${case} ${CMAKE_CURRENT_BINARY_DIR}/live/${case}_${vendor})
    set_tests_properties(cli.live.${case}.${vendor} PROPERTIES LABELS "cli;dds;multiprocess;realtime;live"
                         TIMEOUT 180 RUN_SERIAL TRUE ENVIRONMENT "RMC_RT_PRIORITY=40" FIXTURES_REQUIRED dds_shm)
    math(EXPR _live_domain "${_live_domain} + 1")
  endforeach()
endforeach()

# The same with DDS Security (Cyclone DDS; secured Fast DDS 2.9 start-ups stall now and then: README "Security").
add_test(NAME cli.live.switch.secured.cyclonedds
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/live_operation_test.sh $<TARGET_FILE:rmc> ${PROJECT_SOURCE_DIR}
                 cyclonedds 88 switch ${CMAKE_CURRENT_BINARY_DIR}/live/switch_secured ${CMAKE_CURRENT_BINARY_DIR}/security/keystore)
set_tests_properties(cli.live.switch.secured.cyclonedds PROPERTIES LABELS "cli;dds;multiprocess;realtime;live;security"
                     TIMEOUT 180 RUN_SERIAL TRUE ENVIRONMENT "RMC_RT_PRIORITY=40"
                     FIXTURES_REQUIRED "dds_shm;security_keystore")

# Goals with feedback (issue 14 part 4): rmc goal --wait -> SUCCEEDED / ABORTED (preempted, protective stop);
# domains 86-87.
set(_goal_domain 86)
foreach(vendor cyclonedds fastdds)
  add_test(NAME cli.goal_wait.${vendor}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/goal_wait_test.sh $<TARGET_FILE:rmc> ${PROJECT_SOURCE_DIR} ${vendor}
                   ${_goal_domain} ${CMAKE_CURRENT_BINARY_DIR}/goal_wait/${vendor})
  set_tests_properties(cli.goal_wait.${vendor} PROPERTIES LABELS "cli;dds;multiprocess;realtime;live" TIMEOUT 180
                       RUN_SERIAL TRUE ENVIRONMENT "RMC_RT_PRIORITY=40" FIXTURES_REQUIRED dds_shm)
  math(EXPR _goal_domain "${_goal_domain} + 1")
endforeach()

# rmc safety stop / enable against a running real-time system, in a network namespace of its own.
foreach(vendor cyclonedds fastdds)
  add_test(NAME cli.safety.${vendor}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/safety_cli_test.sh ${CMAKE_BINARY_DIR}/bin
                   ${PROJECT_SOURCE_DIR}/config/scenarios/planar2_pd_gravity.yaml ${vendor})
  set_tests_properties(cli.safety.${vendor} PROPERTIES LABELS "cli;dds;multiprocess" TIMEOUT 120 RUN_SERIAL TRUE
                       SKIP_RETURN_CODE 77 FIXTURES_REQUIRED dds_shm)
endforeach()

# ---- ros2 / mcap / view (issue 15) begin
# ROS 2 layouts and the rmc-ros2 mirror, MCAP recording and replay, the live view (docs/ros2.md).
add_subdirectory(ros2)
add_subdirectory(mcap)
add_subdirectory(view)
# ---- ros2 / mcap / view (issue 15) end
# The MuJoCo plant engine (docs/sim.md "Plant engines"): its model against rmc's, the closed-loop claims on both
# engines, and its step without allocation (its own binary: it replaces malloc).
if(RMC_MUJOCO_ENABLED)
  rmc_add_gtest(rmc_test_mujoco sim/mujoco/mujoco_model_test.cpp sim/mujoco/mujoco_closed_loop_test.cpp
                sim/mujoco/mujoco_sim_driver_test.cpp)
  target_link_libraries(rmc_test_mujoco PRIVATE rmc::control rmc::sim rmc_bridge_core)
  add_dependencies(rmc_test_mujoco rmc_driver_sim)
  rmc_add_gtest(rmc_test_mujoco_allocation sim/mujoco/mujoco_no_allocation_test.cpp)
  target_link_libraries(rmc_test_mujoco_allocation PRIVATE rmc::control rmc::sim rmc_test_support)
  # `rmc launch --lockstep` honours plant.engine through the sim driver: its CSV equals `rmc sim`'s (DDS domain 60).
  add_test(NAME dds.lockstep.computed_torque.panda.mujoco
    COMMAND ${CMAKE_COMMAND} -DRMC=$<TARGET_FILE:rmc>
            -DSCENARIO=${PROJECT_SOURCE_DIR}/config/scenarios/panda_computed_torque.yaml
            "-DLAUNCH_ARGS=--domain;60;--loopback;--dds;cyclonedds" "-DSETS=plant.engine=mujoco"
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/lockstep/computed_torque.panda.mujoco
            -P ${CMAKE_CURRENT_SOURCE_DIR}/dds/compare_lockstep.cmake)
  set_tests_properties(dds.lockstep.computed_torque.panda.mujoco PROPERTIES LABELS "dds;multiprocess" TIMEOUT 300
                       FIXTURES_REQUIRED dds_shm)
endif()
# The installable tree: cmake --install into a temporary prefix, run from there, find_package(rmc) (label install).
add_subdirectory(install)

# The services hold no plant (issue 12 part 1): nm finds no rmc::sim symbol and no truePlantParameters in
# rmc-controller, rmc-estimator, rmc-trajectory and rmc-bridge (rmc itself, which runs rmc sim, is the control).
add_test(NAME services.no_plant
         COMMAND sh -c "for b in \"$1\" \"$2\" \"$3\" \"$4\"; do n=$(nm -C \"$b\" | grep -cE 'rmc::sim::|truePlantParameters'); echo \"$(basename $b): $n\"; [ $n = 0 ] || exit 1; done; c=$(nm -C \"$5\" | grep -cE 'rmc::sim::'); echo \"rmc (control): $c\"; [ $c -gt 0 ]"
                 sh $<TARGET_FILE:rmc-controller> $<TARGET_FILE:rmc-estimator> $<TARGET_FILE:rmc-trajectory>
                 $<TARGET_FILE:rmc-bridge> $<TARGET_FILE:rmc>)
set_tests_properties(services.no_plant PROPERTIES LABELS "robot")

# The services from a robot file, no scenario (domains 199-200).
add_test(NAME services.robot_file.cyclonedds
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/robot/robot_file_services_test.sh $<TARGET_FILE:rmc> ${PROJECT_SOURCE_DIR}
                 cyclonedds 199 ${CMAKE_CURRENT_BINARY_DIR}/robot_file)
set_tests_properties(services.robot_file.cyclonedds PROPERTIES LABELS "robot;dds;multiprocess;realtime" TIMEOUT 180
                     RUN_SERIAL TRUE ENVIRONMENT "RMC_RT_PRIORITY=40" FIXTURES_REQUIRED dds_shm)

# The reference deployment config changes nothing (issue 12 part 4): a lockstep launch with --config config/rmc.yaml
# writes the same run record, byte for byte, as one without (domain 203).
add_test(NAME config.reference_changes_nothing
         COMMAND sh -c "set -e; s=$1/config/scenarios/planar2_pd_gravity.yaml; o=\"--lockstep --dds cyclonedds --loopback --domain 203 --duration 0.3\"; mkdir -p $2; $0 launch $s $o --out $2/plain.csv 2>$2/plain.log; $0 launch $s $o --config $1/config/rmc.yaml --out $2/config.csv 2>$2/config.log; cmp $2/plain.csv $2/config.csv; echo same: $(wc -l < $2/plain.csv) lines"
                 $<TARGET_FILE:rmc> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/config_reference)
set_tests_properties(config.reference_changes_nothing PROPERTIES LABELS "dds;multiprocess;config" TIMEOUT 120
                     FIXTURES_REQUIRED dds_shm)
