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
# DIR/keystore_payload_only: submessage metadata unprotected, payloads still AES-GCM encrypted and authenticated
# (the setting for a secured Fast DDS loop at 1 kHz on a small computer, deploy/security/README.md).
QUIET=1 "$tool" create "$dir/keystore_payload_only" --all-domains --metadata-protection none --force
"$tool" verify "$dir/keystore"
"$tool" verify "$dir/foreign"
"$tool" verify "$dir/keystore_payload_only"
