# Bridge core: the driver interface, the plugin loader and the safety supervisor (transport-free).
file(GLOB RMC_BRIDGE_CORE_SOURCES CONFIGURE_DEPENDS bridge/src/*.cpp)
add_library(rmc_bridge_core ${RMC_BRIDGE_CORE_SOURCES})
target_include_directories(rmc_bridge_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/bridge/include)
target_link_libraries(rmc_bridge_core PUBLIC rmc::dynamics PRIVATE rmc_warnings ${CMAKE_DL_LIBS})
target_compile_definitions(rmc_bridge_core PRIVATE RMC_DRIVER_DIR="${CMAKE_LIBRARY_OUTPUT_DIRECTORY}")

# The safety supervisor is rmc::safety (common/): rmc sim runs the same class.
target_link_libraries(rmc_bridge_core PUBLIC rmc::safety)

# Driver plugins: build/lib/librmc_driver_<name>.so
add_library(rmc_driver_sim MODULE drivers/sim/sim_driver.cpp)
set_target_properties(rmc_driver_sim PROPERTIES PREFIX "lib" OUTPUT_NAME rmc_driver_sim)
target_include_directories(rmc_driver_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bridge/include)
target_link_libraries(rmc_driver_sim PRIVATE rmc::sim rmc::dynamics rmc_warnings)

# What every service shares (options, status, logging), and the recorder used by `rmc launch`.
add_library(rmc_service_common common/service.cpp recorder/recorder.cpp)
target_include_directories(rmc_service_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rmc_service_common
  PUBLIC rmc::transport_all rmc::sim rmc::control rmc::dynamics yaml-cpp CLI11::CLI11 spdlog::spdlog
  PRIVATE rmc_warnings)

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
