find_package(benchmark REQUIRED)

# Dynamics algorithms beside KDL's, in one binary so ratios come from one run.
add_executable(rmc_bench_dynamics bench_dynamics.cpp)
target_link_libraries(rmc_bench_dynamics PRIVATE rmc::dynamics rmc_test_support rmc_warnings benchmark::benchmark)
target_compile_definitions(rmc_bench_dynamics PRIVATE RMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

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
