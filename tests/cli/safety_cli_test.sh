#!/usr/bin/env bash
# ctest cli.safety: `rmc safety stop` makes the running bridge stop in a controlled way and stay in HOLD
# although commands keep coming; `rmc safety enable` re-arms it (explicit re-arm, docs/deployment.md).
# Runs in a network namespace of its own (its DDS traffic never meets other tests); exit 77 = skipped.
# Usage: safety_cli_test.sh BIN_DIR SCENARIO VENDOR
set -uo pipefail
bin="$1"; scenario="$2"; vendor="$3"
if [ "$(id -u)" != 0 ]; then echo "SKIP: needs root to create a network namespace"; exit 77; fi
ns="rmc-safety-$$"
if ! err=$(ip netns add "$ns" 2>&1); then echo "SKIP: cannot create a network namespace: $err"; exit 77; fi
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  sleep 1
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null; done
  for p in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$p" 2>/dev/null; done
  ip netns del "$ns" 2>/dev/null
}
trap cleanup EXIT
ip -n "$ns" link set lo up
in_ns() { ip netns exec "$ns" "$@"; }
common=(--dds "$vendor" --domain 5 --loopback --realtime --duration 60 --log-level warn)
for service in bridge trajectory controller; do
  in_ns "$bin/rmc-$service" "$scenario" "${common[@]}" > "/tmp/$ns-$service.log" 2>&1 &
  pids+=($!)
done
fail() { echo "FAIL: $*"; for s in bridge trajectory controller; do echo "--- $s"; tail -20 "/tmp/$ns-$s.log"; done; exit 1; }
watch=(--robot 2dof_planar --dds "$vendor" --domain 5 --loopback)
state() {  # the supervisor state in the newest joint_state
  in_ns "$bin/rmc" topic echo joint_state "${watch[@]}" --json --count 1 --timeout 3 | grep -o '"supervisor_state":[^,}]*' | head -1
}
for i in $(seq 1 50); do [ "$(state)" = '"supervisor_state":2' ] && break; sleep 0.2; done
[ "$(state)" = '"supervisor_state":2' ] || fail "the bridge never became ACTIVE ($(state))"

out=$(in_ns "$bin/rmc" safety stop "${watch[@]}" --wait 2 2>&1); code=$?
echo "$out"
[ $code = 0 ] || fail "rmc safety stop exited $code"
echo "$out" | grep -q "ACTIVE -> STOPPING.*operator_request" || fail "no ACTIVE -> STOPPING for the operator request"
echo "$out" | grep -q "STOPPING -> HOLD" || fail "no STOPPING -> HOLD within 2 s"
sleep 1   # commands keep arriving; after an operator stop they must not re-arm the bridge
[ "$(state)" = '"supervisor_state":1' ] || fail "the bridge left HOLD without an enable request ($(state))"

out=$(in_ns "$bin/rmc" safety enable "${watch[@]}" --wait 1.5 2>&1); code=$?
echo "$out"
[ $code = 0 ] || fail "rmc safety enable exited $code"
echo "$out" | grep -q "HOLD -> ACTIVE" || fail "no HOLD -> ACTIVE after enable"
[ "$(state)" = '"supervisor_state":2' ] || fail "not ACTIVE after enable ($(state))"

out=$(in_ns "$bin/rmc" safety enable --robot 2dof_planar --dds "$vendor" --domain 6 --loopback 2>&1); code=$?
[ $code = 1 ] || fail "no bridge on domain 6: expected exit 1, got $code ($out)"
echo "$out" | grep -q "no bridge reads rmc/2dof_planar/safety_request" || fail "unclear message without a bridge: $out"
echo "PASS"
