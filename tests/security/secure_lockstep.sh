#!/usr/bin/env bash
# ctest driver: `rmc launch --lockstep --security` must reproduce `rmc sim` byte for byte
# (tests/dds/compare_lockstep.cmake), and the run must really be secured: an unauthenticated probe on the same
# domain sees no joint_state while a probe with the observer identity sees the run.
#   secure_lockstep.sh PROBE RMC VENDOR DOMAIN KEYSTORE SCENARIO OUT [SETS]
set -uo pipefail
probe="$1" rmc="$2" vendor="$3" domain="$4" keystore="$5" scenario="$6" out="$7" sets="${8:-}"
src="$(cd "$(dirname "$0")/../.." && pwd)"
mkdir -p "$out"
"$probe" --dds "$vendor" --domain "$domain" --mode watch --duration 250 >"$out/spy.txt" 2>&1 &
spy=$!
"$probe" --dds "$vendor" --domain "$domain" --keystore "$keystore" --enclave /rmc/observer --mode watch \
  --duration 250 >"$out/observer.txt" 2>&1 &
observer=$!
cleanup() { kill "$spy" "$observer" 2>/dev/null; wait "$spy" "$observer" 2>/dev/null; }
trap cleanup EXIT
sleep 5   # both probes in the domain (the observer authenticated: secured handshakes take seconds under load)
# Secured Fast DDS 2.9 start-ups occasionally stall: a pair of participants never completes the handshake and
# the bridge waits for the services forever (seen ~1 in 10 runs, never with Cyclone; nothing moves, so nothing
# is unsafe). Such a start-up (the bridge's last status still "waiting for the services" after 100 s) is retried
# once and reported; any other failure, or a second stall, fails the test.
for attempt in 1 2; do
  cmake -DRMC="$rmc" -DSCENARIO="$scenario" \
    "-DLAUNCH_ARGS=--domain;$domain;--loopback;--dds;$vendor;--security;--keystore;$keystore;--timeout;100" \
    "-DSETS=$sets" -DOUT="$out" -P "$src/tests/dds/compare_lockstep.cmake" >"$out/attempt$attempt.txt" 2>&1
  code=$?
  cat "$out/attempt$attempt.txt"
  (( code == 0 )) && break
  logs=$(sed -n 's/.*service logs in \([^ ]*\).*/\1/p' "$out/attempt$attempt.txt" | tail -1)
  last=$(grep -h "status " "$logs/bridge.log" 2>/dev/null | tail -1)
  if (( attempt == 1 )) && [[ "$last" == *"waiting for the services"* ]]; then
    echo "RETRY: the secured $vendor start-up stalled (bridge: ${last##*] }); starting once more"
    continue
  fi
  break
done
kill -TERM "$spy" "$observer" 2>/dev/null
wait "$spy" "$observer" 2>/dev/null
trap - EXIT
value() { sed -n "s/^$1=//p" "$2" | tail -1; }
spy_states="$(value joint_state "$out/spy.txt")"
observer_states="$(value joint_state "$out/observer.txt")"
echo "joint_state samples seen: unauthenticated probe ${spy_states:-?}, observer identity ${observer_states:-?}"
(( code == 0 )) || exit "$code"
if [[ "$spy_states" != 0 ]]; then
  echo "FAIL: the unauthenticated probe saw joint_state '${spy_states}' of a secured run:" >&2
  cat "$out/spy.txt" >&2
  exit 1
fi
if [[ -z "$observer_states" ]] || (( observer_states < 1 )); then
  echo "FAIL: the observer identity saw joint_state '${observer_states}' (expected the run's states; the probe's check of the secured side):" >&2
  cat "$out/observer.txt" >&2
  exit 1
fi
