# DDS Security tests (label security): the keystore tool, and secured participants of each vendor in separate
# processes. Keystores are made in the build tree by the fixture security.keystore_setup. DDS domain ids (host
# network, loopback): 228 Fast DDS probes, 229 Cyclone DDS probes, 230 rmc launch (lockstep and real time).
set(RMC_SECURITY_DIR ${CMAKE_CURRENT_BINARY_DIR})
set(RMC_SECURITY_KEYSTORE ${RMC_SECURITY_DIR}/keystore)
set(RMC_KEYSTORE_TOOL ${PROJECT_SOURCE_DIR}/deploy/security/rmc-keystore)

add_test(NAME security.keystore_setup
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/make_keystores.sh ${RMC_KEYSTORE_TOOL} ${RMC_SECURITY_DIR})
set_tests_properties(security.keystore_setup PROPERTIES FIXTURES_SETUP security_keystore LABELS security TIMEOUT 120)

# Keystore: layout, verify, permissions, add-enclave, rotate, errors.
add_executable(rmc_test_security_keystore keystore_test.cpp)
target_link_libraries(rmc_test_security_keystore PRIVATE tinyxml2::tinyxml2 rmc_warnings GTest::gtest GTest::gtest_main)
target_include_directories(rmc_test_security_keystore PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(rmc_test_security_keystore PRIVATE ${RMC_TEST_DEFINITIONS})
gtest_discover_tests(rmc_test_security_keystore TEST_PREFIX security. DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 300 LABELS security FIXTURES_REQUIRED security_keystore
             ENVIRONMENT RMC_TEST_KEYSTORE=${RMC_SECURITY_KEYSTORE})

# Secured participants: one probe process per identity (or none), a secured rmc-bridge in real time. One ctest
# per case and vendor (add_test, not gtest_discover_tests: its PROPERTIES keep only the first item of a list,
# so LABELS "a;b" and FIXTURES_REQUIRED "x;y" would silently lose all but the first).
add_executable(rmc_security_probe security_probe.cpp)
target_link_libraries(rmc_security_probe PRIVATE rmc::transport_all rmc_warnings)
set_target_properties(rmc_security_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_executable(rmc_test_security_dds security_dds_test.cpp)
target_link_libraries(rmc_test_security_dds PRIVATE rmc_warnings GTest::gtest GTest::gtest_main)
target_include_directories(rmc_test_security_dds PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(rmc_test_security_dds PRIVATE ${RMC_TEST_DEFINITIONS})
add_dependencies(rmc_test_security_dds rmc_security_probe rmc-bridge)
foreach(vendor fastdds cyclonedds)
  foreach(case UnauthenticatedParticipantSeesNoDataAndItsCommandsAreNeverApplied
               IdentityWithoutTorqueCommandPermissionCannotWriteIt IdentityOfAnotherCaIsRefused
               SelfGrantedPermissionsAreRefused)
    add_test(NAME security.${vendor}.${case}
             COMMAND rmc_test_security_dds --gtest_filter=Vendors/SecureDds.${case}/${vendor})
    set_tests_properties(security.${vendor}.${case} PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
                         LABELS "security;dds;multiprocess" FIXTURES_REQUIRED "security_keystore;dds_shm"
                         ENVIRONMENT RMC_TEST_KEYSTORE=${RMC_SECURITY_KEYSTORE})
  endforeach()
endforeach()

# The secured loop: rmc launch --lockstep --security reproduces rmc sim byte for byte, per vendor (domain 230),
# while an unauthenticated probe on the domain sees nothing and the observer identity sees the run.
foreach(vendor fastdds cyclonedds)
  add_test(NAME security.lockstep.${vendor}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/secure_lockstep.sh $<TARGET_FILE:rmc_security_probe> $<TARGET_FILE:rmc>
            ${vendor} 230 ${RMC_SECURITY_KEYSTORE} ${PROJECT_SOURCE_DIR}/config/scenarios/panda_adaptive_slotine_li.yaml
            ${RMC_SECURITY_DIR}/lockstep/${vendor} duration_s=1)
  set_tests_properties(security.lockstep.${vendor} PROPERTIES LABELS "security;dds;multiprocess" TIMEOUT 300 SKIP_RETURN_CODE 77
                       FIXTURES_REQUIRED "security_keystore;dds_shm" RESOURCE_LOCK rmc_dds_domain_230)
endforeach()

# Real time at 1 kHz, secured and unsecured side by side: deadlines met, latency cost reported.
# Both at SCHED_FIFO 30 (--rt-priority), as on a robot computer. Fast DDS 2.9 with metadata protection too needs
# more than this 2-core machine has at 1 kHz (7-15 % of the steps without a command, measured): its loop uses
# the payload-only governance, Cyclone the full one (docs/deployment.md, "DDS Security").
foreach(vendor fastdds cyclonedds)
  # Fast DDS secured misses 2-9 % of the steps here (measured; the bridge covers each by the last command) and
  # about one run in four has one controlled stop (22 steps without a command): allowed 15 % and one stop. Cyclone
  # misses under 1 %: allowed 5 % and no stop.
  if(vendor STREQUAL "fastdds")
    set(realtime_keystore ${RMC_SECURITY_DIR}/keystore_payload_only)
    set(max_missed_permille 150)
    set(max_stops 1)
  else()
    set(realtime_keystore ${RMC_SECURITY_KEYSTORE})
    set(max_missed_permille 50)
    set(max_stops 0)
  endif()
  add_test(NAME security.realtime.${vendor}
    COMMAND ${CMAKE_COMMAND} -DRMC=$<TARGET_FILE:rmc> -DVENDOR=${vendor} -DDOMAIN=230
            -DKEYSTORE=${realtime_keystore} -DRT_PRIORITY=30 -DMAX_MISSED_PERMILLE=${max_missed_permille}
            -DMAX_STOPS=${max_stops}
            -DSCENARIO=${PROJECT_SOURCE_DIR}/config/scenarios/panda_pick_and_place.yaml
            -DOUT=${RMC_SECURITY_DIR}/realtime/${vendor} -P ${CMAKE_CURRENT_SOURCE_DIR}/secure_realtime.cmake)
  set_tests_properties(security.realtime.${vendor} PROPERTIES LABELS "security;dds;multiprocess" TIMEOUT 300
                       RUN_SERIAL TRUE FIXTURES_REQUIRED "security_keystore;dds_shm" RESOURCE_LOCK rmc_dds_domain_230
                       SKIP_REGULAR_EXPRESSION "SKIPPED: the machine is too loaded")
endforeach()
