cmake_minimum_required(VERSION 3.25)
project(rmc VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the dynamics and control loops are only meaningful when optimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(RMC_BUILD_TESTS "Build the test suite" ON)
option(RMC_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(RMC_NATIVE "Optimise for the build machine's CPU (-march=native)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Warnings apply to our targets only (not to third-party headers, which come in as SYSTEM).
add_library(rmc_warnings INTERFACE)
target_compile_options(rmc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
if(RMC_NATIVE)
  target_compile_options(rmc_warnings INTERFACE -march=native)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# DDS vendors (both can be linked into one binary; the choice is made at run time with --dds).
option(RMC_WITH_FASTDDS "Build the Fast DDS transport" ON)
option(RMC_WITH_CYCLONEDDS "Build the Cyclone DDS transport" ON)
if(RMC_WITH_FASTDDS)
  find_package(fastcdr 1 REQUIRED)
  find_package(fastrtps 2.9 REQUIRED)  # target: fastrtps (needs tinyxml2 found first)
  find_program(RMC_FASTDDSGEN fastddsgen REQUIRED)
endif()
if(RMC_WITH_CYCLONEDDS)
  find_package(CycloneDDS 0.10 REQUIRED)  # target: CycloneDDS::ddsc, function idlc_generate
endif()

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)
add_subdirectory(cli)
include(cmake/install.cmake)   # cmake --install: the installable tree (README "Install")

if(RMC_BUILD_TESTS OR RMC_BUILD_BENCHMARKS)
  add_subdirectory(tests/support)
endif()
if(RMC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RMC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
