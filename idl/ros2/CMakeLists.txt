# The ROS 2 message layouts (ros2_msgs.idl), generated at build time by both vendors' generators into their own
# include prefixes under build/idl/ros2/: ros2_fastdds/ and ros2_cyclone/ (both emit ros2_msgs.h). Linked
# PRIVATE by the raw DDS layer (common/src/raw_dds/) and by the ROS 2 layout tests only.
set(RMC_ROS2_IDL ${CMAKE_CURRENT_SOURCE_DIR}/ros2_msgs.idl)
set(RMC_ROS2_IDL_INCLUDE_ROOT ${CMAKE_CURRENT_BINARY_DIR})

if(RMC_WITH_FASTDDS)
  set(_dir ${RMC_ROS2_IDL_INCLUDE_ROOT}/ros2_fastdds)
  set(_out ${_dir}/ros2_msgs.h ${_dir}/ros2_msgs.cxx ${_dir}/ros2_msgsPubSubTypes.h ${_dir}/ros2_msgsPubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${_out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_dir}
    # Never -typeobject: it silently breaks matching with Cyclone DDS. -cs: case-sensitive names.
    COMMAND ${RMC_FASTDDSGEN} -replace -cs -d ${_dir} ${RMC_ROS2_IDL}
    DEPENDS ${RMC_ROS2_IDL}
    COMMENT "fastddsgen ros2_msgs.idl"
    VERBATIM)
  add_library(rmc_ros2_msgs_fastdds STATIC ${_out})
  target_include_directories(rmc_ros2_msgs_fastdds SYSTEM PUBLIC ${RMC_ROS2_IDL_INCLUDE_ROOT})
  target_link_libraries(rmc_ros2_msgs_fastdds PUBLIC fastrtps fastcdr)
endif()

if(RMC_WITH_CYCLONEDDS)
  add_subdirectory(ros2_cyclone)
endif()
