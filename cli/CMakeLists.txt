# The `rmc` command-line tool: composes the libraries and the services.
add_executable(rmc
  main.cpp
  dynamics_command.cpp
  sim_command.cpp
  topic_command.cpp
  launch_command.cpp
  manifest.cpp
  goal_command.cpp
  safety_command.cpp
  operator_transport.cpp
)
target_link_libraries(rmc PRIVATE rmc::dynamics rmc::control rmc::sim rmc_warnings CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog
  rmc_service_common rmc::transport_all yaml-cpp)
target_compile_definitions(rmc PRIVATE RMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The services are started from the directory of `rmc` (build/bin/rmc-<service>).
add_dependencies(rmc rmc-bridge rmc-controller rmc-estimator rmc-trajectory)
