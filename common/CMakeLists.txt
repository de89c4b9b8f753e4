# Libraries without transport (see README "Repository layout"): dynamics, control laws, simulation.
# The exported ones (cmake/install.cmake: dynamics, control, safety, sim, rt, transport) name their source include
# folder and rmc_warnings as $<BUILD_INTERFACE:...>: an installed package refers to neither.
add_library(rmc_dynamics
  src/dynamics/model.cpp
  src/dynamics/model_edit.cpp
  src/dynamics/urdf_model_builder.cpp
  src/dynamics/inertial_parameters.cpp
  src/dynamics/rnea.cpp
  src/dynamics/gravity.cpp
  src/dynamics/crba.cpp
  src/dynamics/cholesky.cpp
  src/dynamics/coriolis.cpp
  src/dynamics/aba.cpp
  src/dynamics/energy.cpp
  src/dynamics/regressor.cpp
  src/dynamics/kinematics.cpp
  src/dynamics/momentum.cpp
)
add_library(rmc::dynamics ALIAS rmc_dynamics)
target_include_directories(rmc_dynamics PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(rmc_dynamics
  PUBLIC Eigen3::Eigen
  PRIVATE $<BUILD_INTERFACE:rmc_warnings> urdfdom::urdfdom_model tinyxml2::tinyxml2)

# Control laws and estimation laws: one scheme per file in src/control/schemes/.
file(GLOB RMC_CONTROL_SOURCES CONFIGURE_DEPENDS src/control/*.cpp src/control/schemes/*.cpp)
add_library(rmc_control ${RMC_CONTROL_SOURCES})
add_library(rmc::control ALIAS rmc_control)
target_include_directories(rmc_control PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                       PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/control)
target_link_libraries(rmc_control PUBLIC rmc::dynamics PRIVATE $<BUILD_INTERFACE:rmc_warnings>)

# Safety (transport-free): the supervisor that the bridge and `rmc sim` both run, the momentum observer, the
# `safety:` settings and the black box.
find_package(Threads REQUIRED)
file(GLOB RMC_SAFETY_SOURCES CONFIGURE_DEPENDS src/safety/*.cpp)
add_library(rmc_safety ${RMC_SAFETY_SOURCES})
add_library(rmc::safety ALIAS rmc_safety)
target_include_directories(rmc_safety PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(rmc_safety PUBLIC rmc::control rmc::dynamics Threads::Threads
                                 PRIVATE $<BUILD_INTERFACE:rmc_warnings> tinyxml2::tinyxml2)

# Trajectories (transport-free, no simulation): what the trajectory generator and rmc sim both evaluate.
file(GLOB RMC_TRAJECTORY_SOURCES CONFIGURE_DEPENDS src/trajectory/*.cpp)
add_library(rmc_trajectory ${RMC_TRAJECTORY_SOURCES})
add_library(rmc::trajectory ALIAS rmc_trajectory)
target_include_directories(rmc_trajectory PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(rmc_trajectory PUBLIC rmc::dynamics PRIVATE $<BUILD_INTERFACE:rmc_warnings>)

# Robot configuration (robot files; a scenario's robot sections) and the YAML checking shared with scenarios:
# what the services load. No plant.
file(GLOB RMC_ROBOT_SOURCES CONFIGURE_DEPENDS src/robot/*.cpp src/config/*.cpp)
add_library(rmc_robot ${RMC_ROBOT_SOURCES})
add_library(rmc::robot ALIAS rmc_robot)
target_include_directories(rmc_robot PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(rmc_robot PUBLIC rmc::trajectory rmc::safety rmc::control rmc::dynamics
                                PRIVATE $<BUILD_INTERFACE:rmc_warnings> yaml-cpp)

# Single-process simulation: plant, scenarios (a robot plus the plant), closed loop, run record.
file(GLOB RMC_SIM_SOURCES CONFIGURE_DEPENDS src/sim/*.cpp)
add_library(rmc_sim ${RMC_SIM_SOURCES})
add_library(rmc::sim ALIAS rmc_sim)
target_include_directories(rmc_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(rmc_sim PUBLIC rmc::robot rmc::trajectory rmc::safety rmc::control rmc::dynamics PRIVATE $<BUILD_INTERFACE:rmc_warnings> yaml-cpp)

# Real-time process set-up (priority, mlockall, affinity) in one place.
add_library(rmc_rt src/rt/realtime.cpp)
add_library(rmc::rt ALIAS rmc_rt)
target_include_directories(rmc_rt PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
find_package(Threads REQUIRED)
target_link_libraries(rmc_rt PRIVATE $<BUILD_INTERFACE:rmc_warnings> Threads::Threads)
# Plant engine "mujoco" (docs/sim.md "Plant engines"): Debian's libmujoco-dev 2.2. Found by path: the package's
# CMake config names an include folder that does not exist (/usr/include/libqhull_r), which CMake rejects.
# RMC_MUJOCO_ENABLED (internal) tells tests/ whether the engine is built.
option(RMC_WITH_MUJOCO "Build the MuJoCo plant engine when libmujoco-dev is installed" ON)
set(RMC_MUJOCO_ENABLED OFF CACHE INTERNAL "")
if(RMC_WITH_MUJOCO)
  find_path(RMC_MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
  find_library(RMC_MUJOCO_LIBRARY mujoco)
  if(RMC_MUJOCO_INCLUDE_DIR AND RMC_MUJOCO_LIBRARY)
    message(STATUS "MuJoCo plant engine: ${RMC_MUJOCO_LIBRARY}")
    set(RMC_MUJOCO_ENABLED ON CACHE INTERNAL "")
  else()
    message(WARNING "libmujoco-dev not found: building without the MuJoCo plant engine (scripts/setup.sh installs it)")
  endif()
endif()
if(RMC_MUJOCO_ENABLED)
  target_sources(rmc_sim PRIVATE src/sim/mujoco/mujoco_plant_engine.cpp)
  target_include_directories(rmc_sim SYSTEM PRIVATE ${RMC_MUJOCO_INCLUDE_DIR})
  target_link_libraries(rmc_sim PRIVATE ${RMC_MUJOCO_LIBRARY} tinyxml2::tinyxml2)
  target_compile_definitions(rmc_sim PUBLIC RMC_WITH_MUJOCO=1)
else()
  target_compile_definitions(rmc_sim PUBLIC RMC_WITH_MUJOCO=0)
endif()

# Transport: the interface, the QoS table and the in-process backend (no vendor code).
add_library(rmc_transport
  src/transport/messages.cpp
  src/transport/topics.cpp
  src/transport/participant_options.cpp
  src/transport/qos_table.cpp
  src/transport/inprocess.cpp)
add_library(rmc::transport ALIAS rmc_transport)
target_include_directories(rmc_transport PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(rmc_transport PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:rmc_warnings> yaml-cpp)

# Vendor backends: the only code that includes generated types or vendor headers.
if(RMC_WITH_FASTDDS)
  file(GLOB RMC_FASTDDS_SOURCES CONFIGURE_DEPENDS src/transport/fastdds/*.cpp)
  add_library(rmc_transport_fastdds ${RMC_FASTDDS_SOURCES})
  target_link_libraries(rmc_transport_fastdds PUBLIC rmc_transport PRIVATE rmc_msgs_fastdds rmc_warnings)
endif()
if(RMC_WITH_CYCLONEDDS)
  file(GLOB RMC_CYCLONEDDS_SOURCES CONFIGURE_DEPENDS src/transport/cyclonedds/*.cpp)
  add_library(rmc_transport_cyclonedds ${RMC_CYCLONEDDS_SOURCES})
  target_link_libraries(rmc_transport_cyclonedds PUBLIC rmc_transport PRIVATE rmc_msgs_cyclone rmc_warnings)
endif()

# makeParticipant() by name, with whichever backends are built.
add_library(rmc_transport_all src/transport/factory.cpp)
add_library(rmc::transport_all ALIAS rmc_transport_all)
target_link_libraries(rmc_transport_all PUBLIC rmc_transport PRIVATE rmc_warnings)
if(RMC_WITH_FASTDDS)
  target_link_libraries(rmc_transport_all PRIVATE rmc_transport_fastdds)
  target_compile_definitions(rmc_transport_all PRIVATE RMC_WITH_FASTDDS=1)
endif()
if(RMC_WITH_CYCLONEDDS)
  target_link_libraries(rmc_transport_all PRIVATE rmc_transport_cyclonedds)
  target_compile_definitions(rmc_transport_all PRIVATE RMC_WITH_CYCLONEDDS=1)
endif()

# ROS 2 message codecs and schemas, rmc's plain-CDR codec, MCAP (no vendor code): rmc-ros2, rmc record, replay
# and view (issue 15; docs/ros2.md).
file(GLOB RMC_ROS2_SOURCES CONFIGURE_DEPENDS src/ros2/*.cpp src/mcap/*.cpp)
add_library(rmc_ros2 ${RMC_ROS2_SOURCES})
add_library(rmc::ros2 ALIAS rmc_ros2)
target_link_libraries(rmc_ros2 PUBLIC rmc_transport PRIVATE rmc_warnings)

# Serialized-sample DDS endpoints on both vendors (rmc/raw_dds/raw_dds.hpp): vendor code, like the backends.
add_library(rmc_raw_dds src/raw_dds/serialized_factory.cpp)
add_library(rmc::raw_dds ALIAS rmc_raw_dds)
target_link_libraries(rmc_raw_dds PUBLIC rmc_transport PRIVATE rmc_warnings)
if(RMC_WITH_FASTDDS)
  target_sources(rmc_raw_dds PRIVATE src/raw_dds/fastdds_serialized.cpp)
  target_link_libraries(rmc_raw_dds PRIVATE fastrtps fastcdr)
  target_compile_definitions(rmc_raw_dds PRIVATE RMC_WITH_FASTDDS=1)
endif()
if(RMC_WITH_CYCLONEDDS)
  target_sources(rmc_raw_dds PRIVATE src/raw_dds/cyclonedds_serialized.cpp)
  target_link_libraries(rmc_raw_dds PRIVATE rmc_msgs_cyclone rmc_ros2_msgs_cyclone CycloneDDS::ddsc)
  target_compile_definitions(rmc_raw_dds PRIVATE RMC_WITH_CYCLONEDDS=1)
endif()
