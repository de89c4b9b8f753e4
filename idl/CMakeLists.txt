# Message types generated at build time from one IDL by both vendors' generators, each into its own include
# prefix (both emit rmc_msgs.h): build/idl/rmc_fastdds/ and build/idl/rmc_cyclone/. Only the transport backends
# link these targets (PRIVATE), so no service can include generated code.
set(RMC_IDL ${CMAKE_CURRENT_SOURCE_DIR}/rmc_msgs.idl)
set(RMC_IDL_INCLUDE_ROOT ${CMAKE_CURRENT_BINARY_DIR})

if(RMC_WITH_FASTDDS)
  set(_dir ${RMC_IDL_INCLUDE_ROOT}/rmc_fastdds)
  set(_out ${_dir}/rmc_msgs.h ${_dir}/rmc_msgs.cxx ${_dir}/rmc_msgsPubSubTypes.h ${_dir}/rmc_msgsPubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${_out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_dir}
    # Never -typeobject: it silently breaks matching with Cyclone DDS. -cs: case-sensitive names.
    COMMAND ${RMC_FASTDDSGEN} -replace -cs -d ${_dir} ${RMC_IDL}
    DEPENDS ${RMC_IDL}
    COMMENT "fastddsgen rmc_msgs.idl"
    VERBATIM)
  add_library(rmc_msgs_fastdds STATIC ${_out})
  # SYSTEM: our warnings must not fire on generated code.
  target_include_directories(rmc_msgs_fastdds SYSTEM PUBLIC ${RMC_IDL_INCLUDE_ROOT})
  target_link_libraries(rmc_msgs_fastdds PUBLIC fastrtps fastcdr)
endif()

if(RMC_WITH_CYCLONEDDS)
  add_subdirectory(rmc_cyclone)
endif()
add_subdirectory(ros2)  # the ROS 2 message layouts of rmc-ros2 and rmc record (idl/ros2/)
