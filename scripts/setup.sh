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
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then missing+=("$p"); fi
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} Debian packages are installed"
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
