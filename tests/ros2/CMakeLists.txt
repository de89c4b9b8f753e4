# ROS 2 layouts (issue 15): codec against both vendors' generated code (unit), round trips with the mirror in
# separate processes (label dds;multiprocess;ros2; domains 40-49).
add_executable(rmc_test_ros2_codec ros2_codec_test.cpp)
target_link_libraries(rmc_test_ros2_codec PRIVATE rmc::ros2 rmc_ros2_msgs_fastdds rmc_ros2_msgs_cyclone
  GTest::gtest_main rmc_warnings)
add_test(NAME ros2.codec COMMAND rmc_test_ros2_codec)
set_tests_properties(ros2.codec PROPERTIES LABELS "ros2")

add_executable(rmc_test_ros2_mirror mirror_test.cpp)
target_link_libraries(rmc_test_ros2_mirror PRIVATE rmc_ros2_mirror rmc::ros2 rmc::dynamics GTest::gtest_main rmc_warnings)
add_test(NAME ros2.mirror_core COMMAND rmc_test_ros2_mirror)
set_tests_properties(ros2.mirror_core PROPERTIES LABELS "ros2" ENVIRONMENT "RMC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# The ROS 2 node stand-in (typed code of both vendors from idl/ros2/ros2_msgs.idl).
add_executable(ros2_probe ros2_probe.cpp)
target_link_libraries(ros2_probe PRIVATE rmc::ros2 rmc_ros2_msgs_fastdds rmc_ros2_msgs_cyclone CLI11::CLI11 rmc_warnings)

# rmc launch --ros2 with the probe in separate processes; services on one vendor, the probe on each (domains 40-47).
set(_ros2_domain 40)
foreach(mode realtime lockstep)
  foreach(pair "cyclonedds;cyclonedds" "cyclonedds;fastdds" "fastdds;fastdds" "fastdds;cyclonedds")
    list(GET pair 0 _a)
    list(GET pair 1 _b)
    set(_name ros2.mirror.${mode}.${_a}_${_b})
    # Lockstep: a scenario whose lockstep run is known equal to rmc sim (dds.lockstep.*).
    set(_scenario panda_pd_gravity.yaml)
    if(mode STREQUAL "lockstep")
      set(_scenario panda_adaptive_slotine_li.yaml)
    endif()
    add_test(NAME ${_name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mirror_test.sh $<TARGET_FILE:rmc> $<TARGET_FILE:ros2_probe>
      ${PROJECT_SOURCE_DIR}/config/scenarios/${_scenario} ${_a} ${_b} ${_ros2_domain} ${mode}
      ${CMAKE_CURRENT_BINARY_DIR}/${_name})
    # A real-time loop: alone on the machine (RUN_SERIAL), the services SCHED_FIFO (rmc launch's default as root)
    set_tests_properties(${_name} PROPERTIES LABELS "dds;multiprocess;ros2;realtime" TIMEOUT 120 RUN_SERIAL TRUE
                         FIXTURES_REQUIRED dds_shm ENVIRONMENT "RMC_RT_PRIORITY=40")
    math(EXPR _ros2_domain "${_ros2_domain} + 1")
  endforeach()
endforeach()
