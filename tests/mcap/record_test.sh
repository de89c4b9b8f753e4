#!/usr/bin/env bash
# MCAP recording and replay end to end (issue 15):
#   record_test.sh RMC SCENARIO VENDOR DOMAIN REPLAY_DOMAIN NODE_TOOLS WORKDIR
# 1. rmc launch SCENARIO --realtime --ros2 runs; `rmc record --out run.mcap --duration 3 --loopback --domain D`
#    exits 0. 2. @mcap/core opens the file (check_recording.mjs: every channel has a schema, joint_state and
#    torque_command are there, every message decodes). 3. `rmc record --csv run.mcap` writes the run record.
#    4. `rmc replay run.mcap` on another domain reaches `rmc topic echo joint_state`.
# Exit 77 (skipped, with the reason) when node or the npm test tools (scripts/setup.sh) are missing.
set -u
rmc=$1 scenario=$2 vendor=$3 domain=$4 replay_domain=$5 tools=$6 work=$7
mkdir -p "$work"
if ! command -v node >/dev/null; then echo "SKIP: node is not installed (needed for @mcap/core)"; exit 77; fi
if [ ! -d "$tools/node_modules/@mcap/core" ]; then
  echo "SKIP: $tools/node_modules/@mcap/core is missing: run scripts/setup.sh (npm ci in tests/node_tools)"; exit 77
fi
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap cleanup EXIT
lowrt=(); [ "$(id -u)" = 0 ] && lowrt=(chrt -f 1)   # the recorder beside the real-time loop (see mirror_test.sh)
fail() { echo "FAILED: $*" >&2; for f in "$work"/*.log; do echo "--- $f" >&2; tail -15 "$f" >&2; done; exit 1; }

"$rmc" launch "$scenario" --realtime --loopback --ros2 --domain "$domain" --dds "$vendor" --duration 10 \
  >"$work/launch.out" 2>"$work/launch.log" &
pids+=($!)
sleep 3
"${lowrt[@]}" "$rmc" record --out "$work/run.mcap" --duration 3 --loopback --domain "$domain" --dds "$vendor" 2>"$work/record.log" \
  || fail "rmc record exited non-zero"
cat "$work/record.log"
node "$tools/check_recording.mjs" "$work/run.mcap" panda \
  >"$work/check.json" 2>"$work/check.log" || { cat "$work/check.log"; fail "@mcap/core check"; }
cat "$work/check.log" "$work/check.json"
"$rmc" record --csv "$work/run.mcap" --out "$work/run.csv" 2>"$work/csv.log" || fail "rmc record --csv"
rows=$(($(wc -l <"$work/run.csv") - 1))
head -c 200 "$work/run.csv"; echo
[ "$rows" -gt 1000 ] || fail "rmc record --csv: $rows rows (expected > 1000 of a 3 s recording at 1 kHz)"
head -1 "$work/run.csv" | grep -q '^t,q.0,' || fail "run record header"
wait "${pids[0]}"; pids=()
# Replay onto a domain of its own, watched by rmc topic echo.
"$rmc" topic echo joint_state --count 5 --timeout 20 --loopback --domain "$replay_domain" --dds "$vendor" \
  >"$work/echo.out" 2>"$work/echo.log" &
echo_pid=$!
pids+=($echo_pid)
sleep 1
"$rmc" replay "$work/run.mcap" --loopback --domain "$replay_domain" --dds "$vendor" --rate 2 2>"$work/replay.log" \
  || fail "rmc replay exited non-zero"
cat "$work/replay.log"
wait "$echo_pid" || fail "rmc topic echo did not see 5 replayed joint_state samples"
pids=()
grep -c '^robot: "panda"' "$work/echo.out" | grep -q 5 || fail "echo output"
echo "record_test: passed ($vendor, $rows rows)"
