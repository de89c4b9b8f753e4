# The installable tree (README "Install"). `cmake --install build --prefix P` gives:
#   P/bin/                rmc and the services: rmc-bridge, rmc-controller, rmc-estimator, rmc-trajectory, rmc-ros2
#   P/lib/                the driver plugins librmc_driver_*.so (the bridge loads them from ../lib beside its bin/)
#                         and the static libraries of the exported targets
#   P/lib/cmake/rmc/      the find_package(rmc) package: rmcConfig.cmake, rmcConfigVersion.cmake, rmcTargets*.cmake
#                         (targets rmc::dynamics, rmc::control, rmc::safety, rmc::sim, rmc::rt, rmc::transport,
#                         and rmc::driver, the driver plugin interface)
#   P/include/rmc/        the public headers of those targets
#   P/share/rmc/config/   rmc.yaml, robots/ (URDFs), scenarios/ (their `robot: ../robots/X.urdf` resolves here)
#   P/share/rmc/scripts/  plot_run.py (rmc launch --plot)
#   P/share/rmc/deploy/   manifests/ (their ../../config/... paths resolve here), systemd/ (unit templates),
#                         security/ (keystore tooling), README.md
# The layout is fixed (not GNUInstallDirs): rmc finds its files relative to its executable, in bin/../share/rmc and
# bin/../lib, and no path of the build machine is compiled into a binary (tests/install checks it). A build tree
# has the same relative layout: build/bin, build/lib, and build/share/rmc/{config,scripts,deploy}, symbolic links
# to the source's folders made here at configure time (edits in the source are seen at once, as before).
include(CMakePackageConfigHelpers)

set(RMC_INSTALL_CMAKEDIR lib/cmake/rmc)
set(RMC_INSTALL_DATADIR share/rmc)

# ---- the build tree's share/rmc
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/rmc)
foreach(dir config scripts deploy)
  set(_link ${CMAKE_BINARY_DIR}/share/rmc/${dir})
  if(IS_SYMLINK ${_link} OR EXISTS ${_link})
    file(REMOVE ${_link})
  endif()
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${dir} ${_link} SYMBOLIC RESULT _result)
  if(NOT _result EQUAL 0)
    message(FATAL_ERROR "${_link}: cannot create a symbolic link to ${PROJECT_SOURCE_DIR}/${dir} (${_result}); "
                        "build/bin/rmc finds its files in build/share/rmc/: use a build folder on a file system "
                        "with symbolic links")
  endif()
endforeach()

# ---- executables and driver plugins
install(TARGETS rmc rmc-bridge rmc-controller rmc-estimator rmc-trajectory rmc-ros2 RUNTIME DESTINATION bin)
install(TARGETS rmc_driver_sim LIBRARY DESTINATION lib)

# ---- the libraries, their headers and the find_package(rmc) package
set(RMC_EXPORTED_LIBRARIES rmc_dynamics rmc_control rmc_safety rmc_trajectory rmc_robot rmc_sim rmc_rt rmc_transport)
foreach(target ${RMC_EXPORTED_LIBRARIES})
  string(REGEX REPLACE "^rmc_" "" _name ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${_name})
endforeach()
install(TARGETS ${RMC_EXPORTED_LIBRARIES} EXPORT rmcTargets
  ARCHIVE DESTINATION lib
  LIBRARY DESTINATION lib
  INCLUDES DESTINATION include)
install(FILES ${PROJECT_SOURCE_DIR}/common/include/rmc/dynamics.hpp DESTINATION include/rmc)
foreach(dir control dynamics math rt safety sim transport)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/common/include/rmc/${dir} DESTINATION include/rmc)
endforeach()
# rmc::driver: the driver plugin interface (rmc/bridge/driver.hpp, services/README.md "Writing a driver plugin"),
# for plugins built outside this tree: add_library(rmc_driver_NAME MODULE ...) linking rmc::driver.
add_library(rmc_driver_interface INTERFACE)
target_include_directories(rmc_driver_interface INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/services/bridge/include>)
target_link_libraries(rmc_driver_interface INTERFACE rmc_dynamics)
set_target_properties(rmc_driver_interface PROPERTIES EXPORT_NAME driver)
install(TARGETS rmc_driver_interface EXPORT rmcTargets INCLUDES DESTINATION include)
install(FILES ${PROJECT_SOURCE_DIR}/services/bridge/include/rmc/bridge/driver.hpp DESTINATION include/rmc/bridge)
install(EXPORT rmcTargets NAMESPACE rmc:: DESTINATION ${RMC_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/rmcConfig.cmake.in ${CMAKE_BINARY_DIR}/cmake/rmcConfig.cmake
  INSTALL_DESTINATION ${RMC_INSTALL_CMAKEDIR}
  PATH_VARS RMC_INSTALL_DATADIR)
# 0.x: a minor version may break the interface.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cmake/rmcConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cmake/rmcConfig.cmake ${CMAKE_BINARY_DIR}/cmake/rmcConfigVersion.cmake
  DESTINATION ${RMC_INSTALL_CMAKEDIR})

# ---- share/rmc: config, scripts, deployment files
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${RMC_INSTALL_DATADIR}/config)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/plot_run.py DESTINATION ${RMC_INSTALL_DATADIR}/scripts)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/deploy/manifests ${PROJECT_SOURCE_DIR}/deploy/systemd
  DESTINATION ${RMC_INSTALL_DATADIR}/deploy)
install(FILES ${PROJECT_SOURCE_DIR}/deploy/README.md DESTINATION ${RMC_INSTALL_DATADIR}/deploy)
# The keystore tooling, never keys or keystores made in the source tree.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/deploy/security DESTINATION ${RMC_INSTALL_DATADIR}/deploy
  USE_SOURCE_PERMISSIONS
  PATTERN "*.pem" EXCLUDE
  PATTERN "*.p7s" EXCLUDE
  REGEX "/keystore[^/]*$" EXCLUDE)
