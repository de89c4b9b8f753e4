#!/usr/bin/env bash
# ctest: deploy/install.sh (cmake --install, then the site files and units) into a temporary DESTDIR: every file
# where deploy/README.md says, the units made from the installed templates with the final paths, --dry-run changes
# nothing, the installed tree runs (lockstep, DDS domain 232, equals rmc sim); then `systemd-analyze verify` on
# units installed with a temporary prefix (exit 77 = skipped, with the reason, when systemd-analyze cannot verify
# in this container).
# Usage: install_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src=$1
build=$2
tmp=$(mktemp -d /tmp/rmc-install-test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# --dry-run: prints the steps, writes nothing.
out=$("$src/deploy/install.sh" --build-dir "$build" --destdir "$tmp/dry" --dry-run)
[ ! -e "$tmp/dry" ] || fail "--dry-run created $tmp/dry"
grep -q "DESTDIR=$tmp/dry cmake --install $build --prefix /opt/rmc" <<<"$out" || fail "--dry-run output: $out"
grep -q "s|@PREFIX@|/opt/rmc|g .* $tmp/dry/opt/rmc/share/rmc/deploy/systemd/rmc-bridge@.service > $tmp/dry/etc/systemd/system/rmc-bridge@.service" \
  <<<"$out" || fail "--dry-run: the units are not made from the installed templates: $out"
grep -q "dry run: nothing was changed" <<<"$out" || fail "--dry-run did not say so"

# DESTDIR install with the default prefix and unit directory.
DESTDIR="$tmp/root" "$src/deploy/install.sh" --build-dir "$build" >/dev/null
r=$tmp/root
for b in rmc rmc-bridge rmc-controller rmc-estimator rmc-trajectory rmc-ros2; do
  [ -x "$r/opt/rmc/bin/$b" ] || fail "missing executable /opt/rmc/bin/$b"
  cmp -s "$build/bin/$b" "$r/opt/rmc/bin/$b" || fail "/opt/rmc/bin/$b differs from the build's"
done
[ -f "$r/opt/rmc/lib/librmc_driver_sim.so" ] || fail "missing driver plugin /opt/rmc/lib/librmc_driver_sim.so"
for f in config/rmc.yaml config/robots/panda.urdf config/scenarios/panda_pick_and_place.yaml deploy/README.md \
         scripts/plot_run.py ../../lib/cmake/rmc/rmcConfig.cmake ../../include/rmc/dynamics.hpp \
         deploy/manifests/one_host.yaml deploy/manifests/robot_workstation.yaml deploy/manifests/hot_standby.yaml \
         deploy/manifests/discovery_server.yaml deploy/systemd/rmc-bridge@.service; do
  [ -f "$r/opt/rmc/share/rmc/$f" ] || fail "missing /opt/rmc/share/rmc/$f"
done
[ -f "$r/etc/rmc/rmc.yaml" ] || fail "missing /etc/rmc/rmc.yaml"
[ -f "$r/etc/rmc/rmc.env.example" ] || fail "missing /etc/rmc/rmc.env.example"
for u in rmc-bridge@.service rmc-controller@.service rmc-estimator@.service rmc-trajectory@.service rmc@.target; do
  f=$r/etc/systemd/system/$u
  [ -f "$f" ] || fail "missing unit /etc/systemd/system/$u"
  ! grep -q "@PREFIX@\|@SYSCONFDIR@" "$f" || fail "$u: placeholders left"
done
grep -q "^ExecStart=/opt/rmc/bin/rmc-bridge " "$r/etc/systemd/system/rmc-bridge@.service" || fail "bridge ExecStart"
grep -q "^EnvironmentFile=/etc/rmc/%i.env" "$r/etc/systemd/system/rmc-bridge@.service" || fail "bridge EnvironmentFile"
grep -q "^Restart=on-failure" "$r/etc/systemd/system/rmc-controller@.service" || fail "controller Restart="
grep -q "^CPUSchedulingPolicy=fifo" "$r/etc/systemd/system/rmc-bridge@.service" || fail "bridge scheduling"
# The installed tree works: the installed rmc reads an installed manifest (relative paths intact).
"$r/opt/rmc/bin/rmc" launch --manifest "$r/opt/rmc/share/rmc/deploy/manifests/one_host.yaml" --print > "$tmp/print.txt" \
  || fail "installed rmc cannot read the installed one_host.yaml: $(cat "$tmp/print.txt")"
grep -q "^bridge \[.*\]: $r/opt/rmc/bin/rmc-bridge $r/opt/rmc/share/rmc/config/scenarios/panda_pick_and_place.yaml" \
  "$tmp/print.txt" || fail "installed plan: $(cat "$tmp/print.txt")"
# ... and runs it: a lockstep run of the installed services (driver plugin from /opt/rmc/lib) equals rmc sim.
"$build/bin/rmc" sim "$src/config/scenarios/planar2_adaptive_slotine_li.yaml" --out "$tmp/sim.csv" >/dev/null 2>&1 \
  || fail "rmc sim"
timeout 180 "$r/opt/rmc/bin/rmc" launch --manifest "$r/opt/rmc/share/rmc/deploy/manifests/one_host_lockstep.yaml" \
  --domain 232 --out "$tmp/installed.csv" > "$tmp/run.txt" 2>&1 || fail "installed lockstep run: $(cat "$tmp/run.txt")"
cmp -s "$tmp/sim.csv" "$tmp/installed.csv" || fail "the installed lockstep run differs from rmc sim"
# A second install keeps an edited site config.
echo "# edited" >> "$r/etc/rmc/rmc.yaml"
DESTDIR="$tmp/root" "$src/deploy/install.sh" --build-dir "$build" >/dev/null
grep -q "# edited" "$r/etc/rmc/rmc.yaml" || fail "a reinstall overwrote /etc/rmc/rmc.yaml"
# Bad input: a clear error, exit 2.
set +e
msg=$("$src/deploy/install.sh" --build-dir "$tmp/nothing" --destdir "$tmp/x" 2>&1); code=$?
set -e
[ $code = 2 ] && grep -q "build-dir" <<<"$msg" || fail "missing build dir: exit $code: $msg"
echo "install: OK ($(find "$r" -type f | wc -l) files)"

# systemd-analyze verify: units installed with a real (temporary) prefix, so ExecStart= points at the binaries.
if ! command -v systemd-analyze >/dev/null; then
  echo "SKIP: systemd-analyze is not installed (package systemd)"; exit 77
fi
v=$tmp/verify
"$src/deploy/install.sh" --build-dir "$build" --prefix "$v/opt/rmc" --sysconfdir "$v/etc/rmc" --unitdir "$v/units" \
  --no-user >/dev/null
cp "$v/etc/rmc/rmc.env.example" "$v/etc/rmc/cell1.env"
units=()
for s in bridge controller estimator trajectory; do
  cp "$v/units/rmc-$s@.service" "$v/units/rmc-$s@cell1.service"
  units+=("$v/units/rmc-$s@cell1.service")
done
cp "$v/units/rmc@.target" "$v/units/rmc@cell1.target"
units+=("$v/units/rmc@cell1.target")
# Negative control: verify must reject a broken unit here, or it verifies nothing in this container.
printf '[Service]\nExecStart=relative/path\nRestart=sometimes\n' > "$v/units/broken.service"
if systemd-analyze verify "$v/units/broken.service" >/dev/null 2>&1; then
  echo "SKIP: systemd-analyze verify accepts a broken unit in this container: it cannot verify here"; exit 77
fi
if ! log=$(systemd-analyze verify "${units[@]}" 2>&1); then
  echo "$log" >&2; fail "systemd-analyze verify rejected the units"
fi
[ -z "$log" ] || { echo "$log" >&2; fail "systemd-analyze verify warned"; }
echo "systemd-analyze verify: OK (${#units[@]} units)"
