# The live view: frame decimation (unit) and the page in headless Chromium (label dds;multiprocess;view; domain 52).
add_executable(rmc_test_view view_state_test.cpp)
target_link_libraries(rmc_test_view PRIVATE rmc_view_core nlohmann_json::nlohmann_json GTest::gtest_main rmc_warnings)
add_test(NAME view.frames COMMAND rmc_test_view)
set_tests_properties(view.frames PROPERTIES LABELS "view")
add_test(NAME view.chromium COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/view_test.sh $<TARGET_FILE:rmc>
  ${PROJECT_SOURCE_DIR}/config/scenarios/panda_pick_and_place.yaml 52 18452 ${PROJECT_SOURCE_DIR}/tests/node_tools
  ${CMAKE_CURRENT_BINARY_DIR}/chromium)
set_tests_properties(view.chromium PROPERTIES LABELS "dds;multiprocess;view;realtime" RUN_SERIAL TRUE ENVIRONMENT "RMC_RT_PRIORITY=40" TIMEOUT 120 SKIP_RETURN_CODE 77
  FIXTURES_REQUIRED dds_shm)
