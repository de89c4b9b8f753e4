# MCAP writer / reader (unit), and a real recording opened by @mcap/core (label dds;multiprocess;mcap; domains 48-51).
add_executable(rmc_test_mcap mcap_test.cpp)
target_link_libraries(rmc_test_mcap PRIVATE rmc::ros2 GTest::gtest_main rmc_warnings)
add_test(NAME mcap.unit COMMAND rmc_test_mcap)
set_tests_properties(mcap.unit PROPERTIES LABELS "mcap")

set(_mcap_domain 48)
foreach(vendor cyclonedds fastdds)
  math(EXPR _replay_domain "${_mcap_domain} + 1")
  add_test(NAME mcap.record.${vendor} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/record_test.sh $<TARGET_FILE:rmc>
    ${PROJECT_SOURCE_DIR}/config/scenarios/panda_pd_gravity.yaml ${vendor} ${_mcap_domain} ${_replay_domain}
    ${PROJECT_SOURCE_DIR}/tests/node_tools ${CMAKE_CURRENT_BINARY_DIR}/record_${vendor})
  set_tests_properties(mcap.record.${vendor} PROPERTIES LABELS "dds;multiprocess;mcap;realtime" RUN_SERIAL TRUE ENVIRONMENT "RMC_RT_PRIORITY=40" TIMEOUT 150
    SKIP_RETURN_CODE 77 FIXTURES_REQUIRED dds_shm)
  math(EXPR _mcap_domain "${_mcap_domain} + 2")
endforeach()
