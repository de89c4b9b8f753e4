#!/usr/bin/env bash
# Installs every build and test dependency of rmc from Debian 12 packages (nothing is downloaded at build time).
# Idempotent: installs only what is missing. Needs root (or sudo).
set -euo pipefail

packages=(
  # toolchain
  g++ cmake ninja-build ccache pkg-config make
  # libraries of rmc
  libeigen3-dev liburdfdom-dev liburdfdom-headers-dev liburdfdom-tools libtinyxml2-dev libspdlog-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  # the second plant engine (MuJoCo 2.2.2; `plant.engine: mujoco`)
  libmujoco-dev
  # tests and benchmarks (KDL is an independent reference, used only there)
  googletest libgtest-dev libgmock-dev libbenchmark-dev liborocos-kdl-dev libkdl-parser-dev libtinyxml-dev
  # DDS: Fast DDS 2.9 (+ fastddsgen, which needs a Java runtime) and Cyclone DDS 0.10 (+ idlc, ddsperf)
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools default-jre-headless cyclonedds-dev cyclonedds-tools
  # multi-process tests: fuser (stale shared-memory cleanup)
  psmisc
  # deployment: two-host tests in network namespaces (ip, nft), DDS Security keystores (openssl),
  # systemd unit checks (systemd-analyze)
  iproute2 nftables openssl systemd
  # scripts: benchmark tables and the scheme comparison figure
  python3 python3-matplotlib
  # rmc view (cpp-httplib) and its test in headless Chromium; curl for the tests' readiness checks
  libcpp-httplib-dev chromium curl
)

# Test-only npm tools at pinned versions (tests/node_tools/package-lock.json: @mcap/core, Foxglove's ros2msg
# parser and CDR reader, playwright-core for Debian's Chromium), never needed by the build. Skipped, and the
# tests that need them skip with the reason, when npm is not installed.
install_node_tools() {
  local dir
  dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/tests/node_tools"
  if ! command -v npm >/dev/null; then
    echo "setup: npm not found: the MCAP and view tests that use node will be skipped"
    return 0
  fi
  if [[ -f "$dir/node_modules/.package-lock.json" ]] && cmp -s "$dir/package-lock.json" "$dir/node_modules/.package-lock.json" 2>/dev/null; then
    return 0
  fi
  echo "setup: npm ci in tests/node_tools (test-only tools)"
  (cd "$dir" && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error) || echo "setup: npm ci failed: those tests will be skipped"
}

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then missing+=("$p"); fi
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} Debian packages are installed"
  install_node_tools
  exit 0
fi

run_as_root=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  run_as_root=(sudo)
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${run_as_root[@]}" apt-get update -qq
"${run_as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
install_node_tools
