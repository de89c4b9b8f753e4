# Service cores: the services' logic without transport (injected clock), unit-tested without DDS.
file(GLOB RMC_SERVICE_CORE_SOURCES CONFIGURE_DEPENDS core/src/*.cpp)
add_library(rmc_service_core ${RMC_SERVICE_CORE_SOURCES})
target_include_directories(rmc_service_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_link_libraries(rmc_service_core PUBLIC rmc::control rmc::dynamics rmc::transport rmc::trajectory spdlog::spdlog PRIVATE yaml-cpp rmc_warnings)

# Bridge core: the driver interface, the plugin loader and the safety supervisor (transport-free).
file(GLOB RMC_BRIDGE_CORE_SOURCES CONFIGURE_DEPENDS bridge/src/*.cpp)
add_library(rmc_bridge_core ${RMC_BRIDGE_CORE_SOURCES})
target_include_directories(rmc_bridge_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/bridge/include)
target_link_libraries(rmc_bridge_core PUBLIC rmc::dynamics rmc_service_core PRIVATE rmc_warnings yaml-cpp ${CMAKE_DL_LIBS})
# Plugins are found in <directory of the executable>/../lib: build/lib beside build/bin, <prefix>/lib when installed
# (no build path is compiled in: README "Install").

# The safety supervisor is rmc::safety (common/): rmc sim runs the same class.
target_link_libraries(rmc_bridge_core PUBLIC rmc::safety)

# Driver plugins: build/lib/librmc_driver_<name>.so
add_library(rmc_driver_sim MODULE drivers/sim/sim_driver.cpp)
set_target_properties(rmc_driver_sim PROPERTIES PREFIX "lib" OUTPUT_NAME rmc_driver_sim)
target_include_directories(rmc_driver_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bridge/include)
target_link_libraries(rmc_driver_sim PRIVATE rmc::sim rmc::dynamics yaml-cpp rmc_warnings)

# What every service shares (options, status, logging), and the recorder used by `rmc launch`.
# The services read a robot configuration (rmc::robot), never the simulation: rmc-controller, rmc-estimator and
# rmc-trajectory hold no code of rmc::sim (ctest services.no_plant checks with nm).
add_library(rmc_service_common common/service.cpp common/deployment_config.cpp kit/kit.cpp kit/live_parameters.cpp)
target_include_directories(rmc_service_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rmc_service_common
  PUBLIC rmc::transport_all rmc_service_core rmc::rt rmc::robot rmc::control rmc::dynamics yaml-cpp CLI11::CLI11
         spdlog::spdlog
  PRIVATE rmc_warnings)

# The recorder of `rmc launch`: the run record with V against the scenario's plant (the truth lives here).
add_library(rmc_recorder recorder/recorder.cpp)
target_link_libraries(rmc_recorder PUBLIC rmc_service_common rmc::sim PRIVATE rmc_warnings)

# One executable per service: build/bin/rmc-<service>.
add_executable(rmc-trajectory trajectory/trajectory_main.cpp)
add_executable(rmc-estimator estimator/estimator_main.cpp)
add_executable(rmc-controller controller/controller_main.cpp)
add_executable(rmc-bridge bridge/bridge_main.cpp)
foreach(service rmc-trajectory rmc-estimator rmc-controller rmc-bridge)
  target_link_libraries(${service} PRIVATE rmc_service_common rmc_warnings)
endforeach()
target_link_libraries(rmc-bridge PRIVATE rmc_bridge_core)
add_dependencies(rmc-bridge rmc_driver_sim)

# rmc-ros2: the ROS 2 mirror (issue 15, docs/ros2.md); its testable core is rmc_ros2_mirror.
add_library(rmc_ros2_mirror ros2/mirror.cpp)
target_include_directories(rmc_ros2_mirror PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rmc_ros2_mirror PUBLIC rmc::ros2 rmc::trajectory rmc::dynamics rmc::transport PRIVATE rmc_warnings)
add_executable(rmc-ros2 ros2/ros2_main.cpp)
target_link_libraries(rmc-ros2 PRIVATE rmc_ros2_mirror rmc_service_common rmc::raw_dds rmc_warnings)
