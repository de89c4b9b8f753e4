#!/usr/bin/env bash
# Installs a built rmc for systemd: `cmake --install` of the build tree into the prefix (binaries, driver plugins,
# config, scenarios and robots, the plotting script, deployment manifests, keystore tooling, unit templates, the
# find_package(rmc) package; README "Install"), then the site settings and the systemd units made from the
# installed unit templates (deploy/README.md, "Install").
#
#   deploy/install.sh [--build-dir DIR] [--prefix DIR] [--sysconfdir DIR] [--unitdir DIR] [--destdir DIR]
#                     [--no-user] [--dry-run]
#
#   --build-dir   the CMake build directory (default: <repo>/build; needs bin/rmc-bridge ...)
#   --prefix      where it lives (default /opt/rmc): bin/, lib/ (driver plugins, next to ../bin as the bridge
#                 looks for them), share/rmc/{config,scripts,deploy}, include/, lib/cmake/rmc/
#   --sysconfdir  site settings (default /etc/rmc): rmc.yaml (kept if present), <deployment>.env files
#   --unitdir     systemd units (default /etc/systemd/system)
#   --destdir     staging root prepended to every path (also the DESTDIR environment variable); the installed
#                 files still refer to the final paths (packaging, tests)
#   --no-user     do not create the system user `rmc` the units run as (never created with a destdir)
#   --dry-run     print what would be done, change nothing
#
# Environment: CMAKE, the cmake to run (default: cmake from PATH).
set -euo pipefail

repo=$(cd "$(dirname "$0")/.." && pwd)
build_dir="$repo/build"
prefix=/opt/rmc
sysconfdir=/etc/rmc
unitdir=/etc/systemd/system
destdir=${DESTDIR:-}
dry_run=0
create_user=1

usage() { sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; }
die() { echo "install.sh: error: $*" >&2; exit 2; }

while [ $# -gt 0 ]; do
  case "$1" in
    --build-dir) build_dir=${2:?--build-dir needs a directory}; shift 2 ;;
    --prefix) prefix=${2:?--prefix needs a directory}; shift 2 ;;
    --sysconfdir) sysconfdir=${2:?--sysconfdir needs a directory}; shift 2 ;;
    --unitdir) unitdir=${2:?--unitdir needs a directory}; shift 2 ;;
    --destdir) destdir=${2:?--destdir needs a directory}; shift 2 ;;
    --no-user) create_user=0; shift ;;
    --dry-run) dry_run=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
for d in "$prefix" "$sysconfdir" "$unitdir"; do
  case "$d" in /*) ;; *) die "'$d': --prefix, --sysconfdir and --unitdir must be absolute paths" ;; esac
done
build_dir=$(cd "$build_dir" 2>/dev/null && pwd) || die "--build-dir: '$build_dir' does not exist (build first: cmake --build build)"
services="rmc rmc-bridge rmc-controller rmc-estimator rmc-trajectory rmc-ros2"
for b in $services; do
  [ -x "$build_dir/bin/$b" ] || die "--build-dir: $build_dir/bin/$b is missing (build it: cmake --build $build_dir)"
done
ls "$build_dir"/lib/librmc_driver_*.so >/dev/null 2>&1 || die "--build-dir: no driver plugin in $build_dir/lib (librmc_driver_*.so; build it: cmake --build $build_dir)"

run() {
  if [ $dry_run = 1 ]; then printf '+'; printf ' %q' "$@"; printf '\n'; else "$@"; fi
}
# install_file MODE SRC DEST: copies, creating the directory.
install_file() { run install -D -m "$1" "$2" "$3"; }
# The unit templates with the final paths.
install_unit() {
  local src=$1 dest=$2
  if [ $dry_run = 1 ]; then
    echo "+ sed -e s|@PREFIX@|$prefix|g -e s|@SYSCONFDIR@|$sysconfdir|g $src > $dest"
  else
    install -d -m 0755 "$(dirname "$dest")"
    sed -e "s|@PREFIX@|$prefix|g" -e "s|@SYSCONFDIR@|$sysconfdir|g" "$src" > "$dest"
    chmod 0644 "$dest"
  fi
}

root=$destdir
share="$root$prefix/share/rmc"
# The tree: cmake --install (DESTDIR stages it; the installed files refer to the final prefix).
cmake=${CMAKE:-cmake}
command -v "$cmake" >/dev/null || die "'$cmake' not found: cmake --install installs the tree (apt-get install cmake, or set CMAKE)"
[ -f "$build_dir/cmake_install.cmake" ] || die "--build-dir: $build_dir/cmake_install.cmake is missing (configure it: cmake -S $repo -B $build_dir)"
if [ $dry_run = 1 ]; then
  echo "+ ${destdir:+DESTDIR=$destdir }$cmake --install $build_dir --prefix $prefix"
else
  DESTDIR="$destdir" "$cmake" --install "$build_dir" --prefix "$prefix" >/dev/null \
    || die "cmake --install $build_dir --prefix $prefix${destdir:+ (DESTDIR=$destdir)} failed (its errors are above)"
fi
# Site settings: the default config (never overwritten) and an example deployment environment file.
if [ -e "$root$sysconfdir/rmc.yaml" ]; then
  echo "install.sh: keeping $root$sysconfdir/rmc.yaml"
else
  install_file 0644 "$share/config/rmc.yaml" "$root$sysconfdir/rmc.yaml"
fi
# From the installed templates (the repository's names: with --dry-run nothing is installed yet).
install_unit "$share/deploy/systemd/rmc.env.example" "$root$sysconfdir/rmc.env.example"
for u in "$repo"/deploy/systemd/*.service "$repo"/deploy/systemd/*.target; do
  install_unit "$share/deploy/systemd/$(basename "$u")" "$root$unitdir/$(basename "$u")"
done

if [ -z "$destdir" ] && [ $create_user = 1 ]; then
  if ! getent passwd rmc >/dev/null 2>&1; then
    run useradd --system --no-create-home --home-dir /var/lib/rmc --shell /usr/sbin/nologin rmc
  fi
fi
if [ -z "$destdir" ] && [ $dry_run = 0 ] && [ -d /run/systemd/system ]; then
  systemctl daemon-reload || echo "install.sh: systemctl daemon-reload failed; run it yourself" >&2
fi
[ $dry_run = 1 ] && echo "install.sh: dry run: nothing was changed"
echo "install.sh: installed into ${destdir:+$destdir (staging) }$prefix; units in $unitdir. Next: cp $sysconfdir/rmc.env.example $sysconfdir/NAME.env, edit it, systemctl enable --now rmc-bridge@NAME (deploy/README.md)"
