# idlc_generate writes into this directory's binary dir, build/idl/ros2/ros2_cyclone/: the "ros2_cyclone/" prefix.
idlc_generate(TARGET rmc_ros2_msgs_cyclone_idl FILES ${RMC_ROS2_IDL} WARNINGS no-implicit-extensibility)
add_library(rmc_ros2_msgs_cyclone STATIC)
target_link_libraries(rmc_ros2_msgs_cyclone PRIVATE rmc_ros2_msgs_cyclone_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(rmc_ros2_msgs_cyclone SYSTEM PUBLIC ${RMC_ROS2_IDL_INCLUDE_ROOT})
