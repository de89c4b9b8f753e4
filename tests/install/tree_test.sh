#!/usr/bin/env bash
# ctest install.tree: `cmake --install` of the build tree into a temporary prefix P gives a tree that runs on its
# own: no file in P/bin or P/lib contains the source or the build folder's path; from another folder
# P/bin/rmc sim on an installed scenario writes the build tree's run record (header and rows); a relative scenario
# path is relative to the current folder; P/bin/rmc launch runs the installed services (lockstep on DDS domain 84:
# equals rmc sim, with --plot a PNG from the installed plotting script; real time on domain 85: the same columns).
# Usage: tree_test.sh SOURCE_DIR BUILD_DIR CMAKE_COMMAND CONTROL_BINARY
#   CONTROL_BINARY: a test binary of the build with the source path compiled in (the path check must find it).
set -euo pipefail
src=$1
build=$2
cmake=$3
control=$4
tmp=$(mktemp -d /tmp/rmc-install-tree.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
scenario=planar2_adaptive_slotine_li.yaml

P=$tmp/prefix
"$cmake" --install "$build" --prefix "$P" > "$tmp/install.log" 2>&1 || fail "cmake --install: $(cat "$tmp/install.log")"
for f in bin/rmc bin/rmc-bridge bin/rmc-controller bin/rmc-estimator bin/rmc-trajectory bin/rmc-ros2; do
  [ -x "$P/$f" ] || fail "missing executable P/$f"
done
for f in lib/librmc_driver_sim.so lib/cmake/rmc/rmcConfig.cmake lib/cmake/rmc/rmcConfigVersion.cmake \
         lib/cmake/rmc/rmcTargets.cmake include/rmc/dynamics.hpp include/rmc/dynamics/rnea.hpp \
         share/rmc/config/rmc.yaml share/rmc/config/robots/panda.urdf share/rmc/config/scenarios/$scenario \
         share/rmc/scripts/plot_run.py share/rmc/deploy/manifests/one_host.yaml \
         share/rmc/deploy/systemd/rmc-bridge@.service share/rmc/deploy/security/rmc-keystore; do
  [ -f "$P/$f" ] || fail "missing P/$f"
done

# No path of this machine's source or build folder in an installed binary (or CMake file). The control binary
# has the source path compiled in: grep must find it there, or this check would prove nothing.
grep -qaF "$src" "$control" || fail "control: the source path $src is not found in $control: the check cannot work"
hits=$(grep -rlaF -e "$src" -e "$build" "$P/bin" "$P/lib" || true)
[ -z "$hits" ] || fail "installed files contain the source ($src) or build ($build) path: $hits"
n=$(find "$P/bin" "$P/lib" -type f | wc -l)

# rmc sim from another folder, output relative to it: the run record of the build tree's rmc.
"$build/bin/rmc" sim "$src/config/scenarios/$scenario" --set duration_s=1 --out "$tmp/build.csv" >/dev/null 2>&1 \
  || fail "build tree rmc sim"
mkdir "$tmp/cwd"
(cd "$tmp/cwd" && "$P/bin/rmc" sim "$P/share/rmc/config/scenarios/$scenario" --set duration_s=1 --out run.csv \
  > "$tmp/sim.log" 2>&1) || fail "installed rmc sim: $(cat "$tmp/sim.log")"
[ "$(head -1 "$tmp/cwd/run.csv")" = "$(head -1 "$tmp/build.csv")" ] \
  || fail "installed rmc sim: header $(head -1 "$tmp/cwd/run.csv"), the build tree's: $(head -1 "$tmp/build.csv")"
cmp -s "$tmp/cwd/run.csv" "$tmp/build.csv" || fail "installed rmc sim: rows differ from the build tree's"
# A relative scenario path is relative to the current folder (its URDF relative to the scenario file).
(cd "$P/share" && "$P/bin/rmc" sim "rmc/config/scenarios/$scenario" --set duration_s=1 --out "$tmp/relative.csv" \
  > "$tmp/rel.log" 2>&1) || fail "installed rmc sim, relative scenario path: $(cat "$tmp/rel.log")"
cmp -s "$tmp/relative.csv" "$tmp/build.csv" || fail "installed rmc sim, relative scenario path: run record differs"

# rmc launch starts the installed services.
(cd "$tmp/cwd" && "$P/bin/rmc" launch "$P/share/rmc/config/scenarios/$scenario" --lockstep --print > "$tmp/print.txt") \
  || fail "installed rmc launch --print: $(cat "$tmp/print.txt")"
grep -q "^bridge: $P/bin/rmc-bridge " "$tmp/print.txt" || fail "installed rmc launch --print: $(cat "$tmp/print.txt")"

# --plot runs python3 from PATH: the first python3 with matplotlib goes first (scripts/setup.sh installs
# python3-matplotlib; a pyenv shim may come first in a developer's PATH).
py_dir=
for py in "$(command -v python3 || true)" /usr/bin/python3; do
  if [ -n "$py" ] && "$py" -c 'import matplotlib' >/dev/null 2>&1; then py_dir=$(dirname "$py"); break; fi
done
[ -n "$py_dir" ] || fail "no python3 with matplotlib (rmc launch --plot needs python3-matplotlib: scripts/setup.sh)"

# Lockstep, from another folder: equals rmc sim; --plot writes a PNG.
(cd "$tmp/cwd" && PATH="$py_dir:$PATH" timeout 120 "$P/bin/rmc" launch "$P/share/rmc/config/scenarios/$scenario" \
  --lockstep --loopback --domain 84 --set duration_s=1 --out lockstep.csv --plot lockstep.png > "$tmp/lockstep.log" 2>&1) \
  || fail "installed rmc launch --lockstep: $(cat "$tmp/lockstep.log")"
cmp -s "$tmp/cwd/lockstep.csv" "$tmp/build.csv" || fail "installed lockstep run differs from rmc sim"
[ -s "$tmp/cwd/lockstep.png" ] || fail "--plot lockstep.png: no file ($(cat "$tmp/lockstep.log"))"
[ "$(head -c 4 "$tmp/cwd/lockstep.png" | od -An -tx1 | tr -d ' \n')" = 89504e47 ] || fail "--plot: lockstep.png is not a PNG"

# Real time: completes, the same columns.
(cd "$tmp/cwd" && timeout 120 "$P/bin/rmc" launch "$P/share/rmc/config/scenarios/$scenario" \
  --realtime --loopback --domain 85 --set duration_s=1 --out realtime.csv > "$tmp/realtime.log" 2>&1) \
  || fail "installed rmc launch --realtime: $(cat "$tmp/realtime.log")"
[ "$(head -1 "$tmp/cwd/realtime.csv")" = "$(head -1 "$tmp/build.csv")" ] || fail "installed real-time run: header differs"
[ "$(wc -l < "$tmp/cwd/realtime.csv")" -gt 100 ] || fail "installed real-time run: $(wc -l < "$tmp/cwd/realtime.csv") lines"
echo "install.tree: OK ($n files in bin/ and lib/ without the source or build path; sim, lockstep + plot, real time)"
