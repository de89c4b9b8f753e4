# ROS 2 layouts (issue 15): codec against both vendors' generated code (unit), round trips with the mirror in
# separate processes (label dds;multiprocess;ros2; domains 40-49).
add_executable(rmc_test_ros2_codec ros2_codec_test.cpp)
target_link_libraries(rmc_test_ros2_codec PRIVATE rmc::ros2 rmc_ros2_msgs_fastdds rmc_ros2_msgs_cyclone
  GTest::gtest_main rmc_warnings)
add_test(NAME ros2.codec COMMAND rmc_test_ros2_codec)
set_tests_properties(ros2.codec PROPERTIES LABELS "ros2")
