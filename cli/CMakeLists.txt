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
  param_command.cpp
  operator_transport.cpp
  resources.cpp
)
target_link_libraries(rmc PRIVATE rmc::dynamics rmc::control rmc::sim rmc_warnings CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog
  rmc_service_common rmc_recorder rmc::transport_all yaml-cpp)
# No path of this machine is compiled in (README "Install"): the services are started from the directory of `rmc`
# (build/bin/rmc-<service>, <prefix>/bin/rmc-<service>), its files are in ../share/rmc/ (cli/resources.hpp).
add_dependencies(rmc rmc-bridge rmc-controller rmc-estimator rmc-trajectory)

# ---- ros2 / mcap / view (issue 15) begin
# rmc record / replay (MCAP) and rmc view (live page; cpp-httplib from Debian's libcpp-httplib-dev).
# Debian builds cpp-httplib as a shared library with OpenSSL, zlib and brotli support: its pkg-config file
# carries the matching compile definitions.
find_package(PkgConfig REQUIRED)
pkg_check_modules(RMC_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/view/page/index.html)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/view/page/index.html RMC_VIEW_PAGE)
configure_file(view/page_resource.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/view_page_resource.cpp @ONLY)
add_library(rmc_view_core view/view_state.cpp)
target_include_directories(rmc_view_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rmc_view_core PUBLIC rmc_ros2_mirror rmc::transport PRIVATE nlohmann_json::nlohmann_json rmc_warnings)
target_sources(rmc PRIVATE record_command.cpp replay_command.cpp view_command.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/view_page_resource.cpp)
target_link_libraries(rmc PRIVATE rmc::ros2 rmc::raw_dds rmc_view_core PkgConfig::RMC_HTTPLIB)
add_dependencies(rmc rmc-ros2)
# ---- ros2 / mcap / view (issue 15) end
