#!/usr/bin/env bash
# One command for everything: set-up, build, and the demo or the tests.
#   bash scripts/run.sh demo    set-up, build, run the main job (the demo): the four services as separate
#                               processes on the simulated panda, pick and place with an unknown payload under
#                               adaptive_slotine_li, real time at 1 kHz; writes build/demo/pick_and_place.{csv,png}
#   bash scripts/run.sh test    set-up, build, run the whole test suite with ctest
#   bash scripts/run.sh build   set-up and build only
#   bash scripts/run.sh bench   set-up, build, run the dynamics benchmarks
set -euo pipefail
cd "$(dirname "$0")/.."

mode=${1:-demo}
build_dir=${RMC_BUILD_DIR:-build}
jobs=${RMC_JOBS:-2}

bash scripts/setup.sh
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DRMC_BUILD_TESTS=ON -DRMC_BUILD_BENCHMARKS=ON >/dev/null
case "$mode" in
  demo)
    cmake --build "$build_dir" -j "$jobs" --target rmc
    mkdir -p "$build_dir/demo"
    "$build_dir/bin/rmc" launch config/scenarios/panda_pick_and_place.yaml --realtime --loopback \
      --out "$build_dir/demo/pick_and_place.csv" --plot "$build_dir/demo/pick_and_place.png" "${@:2}"
    ;;
  test)
    cmake --build "$build_dir" -j "$jobs"
    cd "$build_dir"
    ctest --output-on-failure -j "$jobs" --timeout 600
    ;;
  build)
    cmake --build "$build_dir" -j "$jobs"
    ;;
  bench)
    cmake --build "$build_dir" -j "$jobs" --target rmc_bench_dynamics
    "$build_dir/bin/rmc_bench_dynamics" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true "${@:2}"
    ;;
  *)
    echo "usage: bash scripts/run.sh demo|test|build|bench" >&2
    exit 2
    ;;
esac
