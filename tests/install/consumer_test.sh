#!/usr/bin/env bash
# ctest install.consumer: a CMake project outside rmc (tests/install/consumer) uses an installed rmc: `cmake
# --install` of the build tree into a temporary prefix, then find_package(rmc REQUIRED) with CMAKE_PREFIX_PATH set
# to it, rmc::dynamics linked, the installed Panda URDF loaded and RNEA checked against M qdd + C qd + g.
# Usage: consumer_test.sh SOURCE_DIR BUILD_DIR CMAKE_COMMAND CXX_COMPILER
set -euo pipefail
src=$1
build=$2
cmake=$3
cxx=$4
tmp=$(mktemp -d /tmp/rmc-install-consumer.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

P=$tmp/prefix
"$cmake" --install "$build" --prefix "$P" > "$tmp/install.log" 2>&1 || fail "cmake --install: $(cat "$tmp/install.log")"
# The consumer is copied out of the source tree: it builds from the installed package alone.
cp -r "$src/tests/install/consumer" "$tmp/consumer"
"$cmake" -S "$tmp/consumer" -B "$tmp/consumer/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$P" > "$tmp/configure.log" 2>&1 \
  || fail "consumer: find_package(rmc) with CMAKE_PREFIX_PATH=$P: $(cat "$tmp/configure.log")"
grep -q "rmc_DIR:PATH=$P/lib/cmake/rmc" "$tmp/consumer/build/CMakeCache.txt" \
  || fail "consumer: rmc was not found in $P: $(grep rmc_DIR "$tmp/consumer/build/CMakeCache.txt")"
"$cmake" --build "$tmp/consumer/build" > "$tmp/build.log" 2>&1 || fail "consumer: build: $(cat "$tmp/build.log")"
# It compiled against the installed headers, not the source tree's.
! grep -rqF "$src/common/include" "$tmp/consumer/build/build.ninja" || fail "consumer: compiled with $src/common/include"
out=$(cd "$tmp" && "$tmp/consumer/build/rmc_consumer") || fail "consumer: run: $out"
grep -q "^joints 7, tau" <<<"$out" || fail "consumer: output: $out"
echo "$out"
# A version this package does not satisfy is refused.
sed -i 's/find_package(rmc 0.1 REQUIRED)/find_package(rmc 99 REQUIRED)/' "$tmp/consumer/CMakeLists.txt"
if "$cmake" -S "$tmp/consumer" -B "$tmp/consumer/build99" -G Ninja -DCMAKE_CXX_COMPILER="$cxx" \
     -DCMAKE_PREFIX_PATH="$P" > "$tmp/configure99.log" 2>&1; then
  fail "consumer: find_package(rmc 99) succeeded against rmc $(grep -o 'PACKAGE_VERSION "[^"]*"' "$P/lib/cmake/rmc/rmcConfigVersion.cmake")"
fi
grep -q "requested version \"99\"" "$tmp/configure99.log" || fail "consumer: find_package(rmc 99): $(cat "$tmp/configure99.log")"
echo "install.consumer: OK"
