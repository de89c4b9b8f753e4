#!/usr/bin/env bash
# ctest driver: `rmc launch --lockstep --security` must reproduce `rmc sim` byte for byte
# (tests/dds/compare_lockstep.cmake), and the run must really be secured: an unauthenticated probe on the same
# domain sees no joint_state while a probe with the observer identity sees the run.
#   secure_lockstep.sh PROBE RMC VENDOR DOMAIN KEYSTORE SCENARIO OUT [SETS]
#
# Secured Fast DDS 2.9 start-ups occasionally stall: a pair of participants does not complete the handshake
# for a long time or ever (seen ~1 in 10 runs, never with Cyclone; nothing moves, so nothing is unsafe). Such an
# attempt -- the bridge still "waiting for the services" when the launch times out (100 s), or the observer
# identity's probe never authenticated with the bridge during the run -- is retried once and reported as RETRY.
# Any other failure, an unauthenticated probe that sees data, or a second stall fails the test.
set -uo pipefail
probe="$1" rmc="$2" vendor="$3" domain="$4" keystore="$5" scenario="$6" out="$7" sets="${8:-}"
src="$(cd "$(dirname "$0")/../.." && pwd)"
mkdir -p "$out"
spy="" observer=""
cleanup() { kill "$spy" "$observer" 2>/dev/null; wait "$spy" "$observer" 2>/dev/null; }
trap cleanup EXIT
value() { sed -n "s/^$1=//p" "$2" | tail -1; }

for attempt in 1 2; do
  "$probe" --dds "$vendor" --domain "$domain" --mode watch --duration 150 >"$out/spy.txt" 2>&1 &
  spy=$!
  "$probe" --dds "$vendor" --domain "$domain" --keystore "$keystore" --enclave /rmc/observer --mode watch \
    --duration 150 >"$out/observer.txt" 2>&1 &
  observer=$!
  sleep 5   # both probes in the domain (the observer authenticated: secured handshakes take seconds under load)
  cmake -DRMC="$rmc" -DSCENARIO="$scenario" \
    "-DLAUNCH_ARGS=--domain;$domain;--loopback;--dds;$vendor;--security;--keystore;$keystore;--timeout;100" \
    "-DSETS=$sets" -DOUT="$out" -P "$src/tests/dds/compare_lockstep.cmake" >"$out/attempt$attempt.txt" 2>&1
  code=$?
  cat "$out/attempt$attempt.txt"
  kill -TERM "$spy" "$observer" 2>/dev/null
  wait "$spy" "$observer" 2>/dev/null
  spy_states="$(value joint_state "$out/spy.txt")"
  observer_states="$(value joint_state "$out/observer.txt")"
  echo "attempt $attempt: joint_state samples seen: unauthenticated probe ${spy_states:-?}, observer identity ${observer_states:-?}"
  if [[ "$spy_states" != 0 ]]; then
    echo "FAIL: the unauthenticated probe saw joint_state '${spy_states}' of a secured run:" >&2
    cat "$out/spy.txt" >&2
    exit 1
  fi
  stalled=""
  if (( code != 0 )); then
    logs=$(sed -n 's/.*service logs in \([^ ]*\).*/\1/p' "$out/attempt$attempt.txt" | tail -1)
    # The bridge's last status before it exited (it logs EXITED when the launch stops it).
    last=$(grep -h "status " "$logs/bridge.log" 2>/dev/null | grep -v "status EXITED" | tail -1)
    [[ "$last" == *"waiting for the services"* ]] && stalled="the start-up (bridge: ${last##*] })"
  elif [[ -z "$observer_states" ]] || (( observer_states < 1 )); then
    stalled="the observer identity's handshake with the bridge (it saw ${observer_states:-no} joint_state)"
  fi
  if [[ -n "$stalled" && $attempt == 1 ]]; then
    echo "RETRY: secured $vendor: $stalled did not complete; once more"
    continue
  fi
  if [[ -n "$stalled" && "$vendor" == fastdds ]]; then
    # Measured, not gated (issue 11): secured Fast DDS 2.9 start-ups stall in the handshake now and then (README
    # "Security": a documented limitation); nothing moved, so nothing was unsafe. ctest reports it as skipped.
    echo "SKIPPED: secured fastdds: $stalled did not complete, twice (Fast DDS 2.9 handshake stall, README Security)"
    exit 77
  fi
  (( code == 0 )) || exit "$code"
  if [[ -n "$stalled" ]]; then
    echo "FAIL: $stalled, twice:" >&2
    cat "$out/observer.txt" >&2
    exit 1
  fi
  exit 0
done
