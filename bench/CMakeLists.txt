find_package(benchmark REQUIRED)

# Dynamics algorithms beside KDL's, in one binary so ratios come from one run.
add_executable(rmc_bench_dynamics bench_dynamics.cpp)
target_link_libraries(rmc_bench_dynamics PRIVATE rmc::dynamics rmc_test_support rmc_warnings benchmark::benchmark)
target_compile_definitions(rmc_bench_dynamics PRIVATE RMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Optional, for benchmarking only: Pinocchio's algorithms in the same binary (BM_Pin<Algorithm>/<robot>), so
# rmc/Pinocchio ratios come from one run with the repetitions interleaved. Give a Pinocchio 3.x source tree
# (e.g. a checkout of the v3.7.0 tag): -DRMC_PINOCCHIO_SOURCE=/path/to/pinocchio. Pinocchio is used header-only
# (its algorithms are templates, compiled here with rmc's flags) plus its URDF parser sources; the headers its
# own build would generate with jrl-cmakemodules (version and visibility macros) are generated from
# bench/pinocchio/*.in. Needs Boost headers (libboost-dev) besides rmc's Eigen and urdfdom. Never a dependency
# of rmc: off (empty) by default, and nothing else uses it.
set(RMC_PINOCCHIO_SOURCE "" CACHE PATH "Pinocchio 3.x source tree to benchmark beside rmc (empty: off)")
if(RMC_PINOCCHIO_SOURCE)
  set(_pin "${RMC_PINOCCHIO_SOURCE}")
  if(NOT EXISTS "${_pin}/include/pinocchio/algorithm/rnea.hpp" OR NOT EXISTS "${_pin}/src/parsers/urdf/model.cpp"
     OR NOT EXISTS "${_pin}/package.xml")
    message(FATAL_ERROR "RMC_PINOCCHIO_SOURCE=${_pin}: expected a Pinocchio 3.x source tree with "
                        "include/pinocchio/algorithm/rnea.hpp, src/parsers/urdf/model.cpp and package.xml; found "
                        "none of them there. Check out Pinocchio (git tag v3.7.0) and pass its top folder.")
  endif()
  file(STRINGS "${_pin}/package.xml" _pin_version_line REGEX "<version>")
  string(REGEX MATCH "([0-9]+)\\.([0-9]+)\\.([0-9]+)" RMC_PINOCCHIO_VERSION "${_pin_version_line}")
  set(RMC_PINOCCHIO_VERSION_MAJOR "${CMAKE_MATCH_1}")
  set(RMC_PINOCCHIO_VERSION_MINOR "${CMAKE_MATCH_2}")
  set(RMC_PINOCCHIO_VERSION_PATCH "${CMAKE_MATCH_3}")
  if(NOT RMC_PINOCCHIO_VERSION_MAJOR STREQUAL "3")
    message(FATAL_ERROR "RMC_PINOCCHIO_SOURCE=${_pin}: package.xml says version '${RMC_PINOCCHIO_VERSION}', "
                        "expected 3.x (the benchmark uses Pinocchio 3's API).")
  endif()
  find_package(Boost REQUIRED)  # header-only parts (variant, fusion, mpl, foreach)
  set(_pin_generated "${CMAKE_CURRENT_BINARY_DIR}/pinocchio_generated")
  foreach(_lib PINOCCHIO PINOCCHIO_PARSERS PINOCCHIO_VISUALIZERS PINOCCHIO_EXTRA PINOCCHIO_COLLISION)
    set(LIBRARY_NAME ${_lib})
    string(TOLOWER "${_lib}" _dir)
    string(REPLACE "pinocchio_" "pinocchio/" _dir "${_dir}")
    configure_file(pinocchio/config.hpp.in "${_pin_generated}/${_dir}/config.hpp" @ONLY)
  endforeach()
  configure_file(pinocchio/deprecated.hpp.in "${_pin_generated}/pinocchio/deprecated.hpp" COPYONLY)
  configure_file(pinocchio/warning.hpp.in "${_pin_generated}/pinocchio/warning.hpp" COPYONLY)

  # The URDF parser, as Pinocchio's build compiles it (urdfdom >= 1: std::shared_ptr typedefs).
  add_library(rmc_bench_pinocchio STATIC "${_pin}/src/parsers/urdf/model.cpp" "${_pin}/src/parsers/urdf/utils.cpp")
  target_include_directories(rmc_bench_pinocchio SYSTEM PUBLIC "${_pin_generated}" "${_pin}/include")
  target_compile_definitions(rmc_bench_pinocchio
    PUBLIC PINOCCHIO_WITH_URDFDOM BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
    PRIVATE PINOCCHIO_URDFDOM_TYPEDEF_SHARED_PTR PINOCCHIO_URDFDOM_USE_STD_SHARED_PTR)
  target_link_libraries(rmc_bench_pinocchio PUBLIC Eigen3::Eigen Boost::boost urdfdom::urdfdom_model)
  if(RMC_NATIVE)
    target_compile_options(rmc_bench_pinocchio PRIVATE -march=native)
  endif()

  target_sources(rmc_bench_dynamics PRIVATE bench_pinocchio.cpp)
  target_link_libraries(rmc_bench_dynamics PRIVATE rmc_bench_pinocchio)
  target_compile_definitions(rmc_bench_dynamics PRIVATE RMC_WITH_PINOCCHIO=1
                                                        RMC_PINOCCHIO_VERSION="${RMC_PINOCCHIO_VERSION}")
  message(STATUS "rmc_bench_dynamics: with Pinocchio ${RMC_PINOCCHIO_VERSION} from ${_pin} (BM_Pin*)")
endif()

# One control step plus one estimation step of every scheme.
add_executable(rmc_bench_control bench_control.cpp)
target_link_libraries(rmc_bench_control PRIVATE rmc::control rmc_warnings benchmark::benchmark)
target_compile_definitions(rmc_bench_control PRIVATE RMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The multi-process control loop at 1 kHz per DDS vendor (and mixed) beside the raw DDS round trip, plus
# lockstep throughput. It runs build/bin/rmc launch, so the services must be built.
add_executable(rmc_bench_loop bench_loop.cpp)
target_link_libraries(rmc_bench_loop PRIVATE rmc::transport_all rmc::rt rmc_warnings)
add_dependencies(rmc_bench_loop rmc)
target_compile_definitions(rmc_bench_loop PRIVATE RMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  RMC_BINARY_DIR="${CMAKE_BINARY_DIR}")
