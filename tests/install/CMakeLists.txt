# The installable tree (README "Install", cmake/install.cmake): `cmake --install` of this build into a temporary
# prefix, the installed rmc run from another folder (DDS domains 84-85), and a project outside rmc built against
# the installed find_package(rmc) package.
add_test(NAME install.tree
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tree_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${CMAKE_COMMAND}
          $<TARGET_FILE:rmc_test_dynamics>)
set_tests_properties(install.tree PROPERTIES LABELS "install;dds;multiprocess" TIMEOUT 300 RUN_SERIAL TRUE
                     FIXTURES_REQUIRED dds_shm)
add_test(NAME install.consumer
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${CMAKE_COMMAND}
          ${CMAKE_CXX_COMPILER})
set_tests_properties(install.consumer PROPERTIES LABELS install TIMEOUT 300)
