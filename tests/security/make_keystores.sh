#!/usr/bin/env bash
# ctest fixture security.keystore_setup: the keystores the security tests use, made fresh in the build tree
# (never committed). DIR/keystore: the deployment's keystore (every domain, robot *); DIR/foreign: a second
# keystore with a CA of its own (its identities must be refused by the first one's participants).
set -euo pipefail
tool="$1"
dir="$2"
mkdir -p "$dir"
QUIET=1 "$tool" create "$dir/keystore" --all-domains --force
QUIET=1 "$tool" create "$dir/foreign" --all-domains --force
"$tool" verify "$dir/keystore"
"$tool" verify "$dir/foreign"
