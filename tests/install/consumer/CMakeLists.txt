# A project outside rmc that uses an installed rmc (tests/install/consumer_test.sh): find_package(rmc) with
# CMAKE_PREFIX_PATH=<prefix>, links rmc::dynamics (and rmc::driver, the driver plugin interface).
cmake_minimum_required(VERSION 3.25)
project(rmc_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(rmc 0.1 REQUIRED)

add_executable(rmc_consumer main.cpp)
target_link_libraries(rmc_consumer PRIVATE rmc::dynamics rmc::driver)
# The installed robots (rmc_DATA_DIR: <prefix>/share/rmc).
target_compile_definitions(rmc_consumer PRIVATE RMC_CONSUMER_URDF="${rmc_DATA_DIR}/config/robots/panda.urdf")
