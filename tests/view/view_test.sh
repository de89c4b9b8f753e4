#!/usr/bin/env bash
# The live view in headless Chromium (issue 15): rmc launch (real time) + rmc view + the page checks of
# tests/node_tools/view_page.mjs; the screenshot lands in WORKDIR/view.png (docs/view_panda.png is one).
#   view_test.sh RMC SCENARIO DOMAIN PORT NODE_TOOLS WORKDIR
# Exit 77 (skipped, with the reason) without node, playwright-core (scripts/setup.sh) or /usr/bin/chromium.
set -u
rmc=$1 scenario=$2 domain=$3 port=$4 tools=$5 work=$6
mkdir -p "$work"
command -v node >/dev/null || { echo "SKIP: node is not installed"; exit 77; }
[ -x /usr/bin/chromium ] || { echo "SKIP: /usr/bin/chromium is missing (Debian package chromium)"; exit 77; }
[ -d "$tools/node_modules/playwright-core" ] || { echo "SKIP: playwright-core missing: run scripts/setup.sh"; exit 77; }
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$work/chromium-profile"; }
trap cleanup EXIT
fail() { echo "FAILED: $*" >&2; for f in "$work"/*.log; do echo "--- $f" >&2; tail -15 "$f" >&2; done; exit 1; }
"$rmc" launch "$scenario" --realtime --loopback --domain "$domain" --duration 120 >"$work/launch.out" 2>"$work/launch.log" &
pids+=($!)
"$rmc" view --port "$port" --scenario "$scenario" --loopback --domain "$domain" --duration 130 2>"$work/view.log" &
pids+=($!)
for i in $(seq 50); do curl -sf "http://127.0.0.1:$port/api/config" >/dev/null 2>&1 && break; sleep 0.2; done
sleep 4
rm -rf "$work/chromium-profile"; mkdir -p "$work/chromium-profile"
node "$tools/view_page.mjs" "http://127.0.0.1:$port/" "$work/view.png" "$work/chromium-profile" \
  >"$work/page.json" 2>"$work/page.log" || { cat "$work/page.log"; fail "page checks"; }
cat "$work/page.log" "$work/page.json"
echo "view_test: passed (screenshot $work/view.png)"
