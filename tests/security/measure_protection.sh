#!/usr/bin/env bash
# Measures the state->command latency of `rmc launch --realtime` (1 kHz, panda pick and place) per vendor,
# without security and with each governance protection choice (topic data : topic metadata), interleaved and
# repeated so that load changes of a shared machine hit every variant alike. Not a ctest (it takes minutes);
# deploy/security/README.md quotes its results.
#   tests/security/measure_protection.sh BUILD_DIR [REPEATS=2] [DURATION_S=6] [DOMAIN=230]
set -euo pipefail
build="$(cd "$1" && pwd)"
repeats="${2:-2}"
duration="${3:-6}"
domain="${4:-230}"
src="$(cd "$(dirname "$0")/../.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"; "$src/tests/dds/clean_shm.sh" >/dev/null 2>&1 || true' EXIT
variants=(encrypt:encrypt none:sign none:encrypt encrypt:none sign:sign)
for v in "${variants[@]}"; do
  QUIET=1 "$src/deploy/security/rmc-keystore" create "$work/ks_${v/:/_}" --data-protection "${v%%:*}" \
    --metadata-protection "${v#*:}" >/dev/null
done
printf '%-11s %-16s %8s %8s %8s %10s\n' vendor "data:metadata" median p99 p99.9 missed
for ((r = 1; r <= repeats; ++r)); do
  for vendor in cyclonedds fastdds; do
    for v in unsecured "${variants[@]}"; do
      extra=()
      [[ "$v" == unsecured ]] || extra=(--security --keystore "$work/ks_${v/:/_}")
      line="$("$build/bin/rmc" launch "$src/config/scenarios/panda_pick_and_place.yaml" --realtime --dds "$vendor" \
        --domain "$domain" --loopback --set "duration_s=$duration" "${extra[@]}" --out "$work/run.csv" 2>/dev/null |
        grep 'state->command latency' || true)"
      if [[ "$line" =~ median\ ([0-9.na]+),\ p99\ ([0-9.na]+),\ p99.9\ ([0-9.na]+).*\(after\ the\ first\)\ ([0-9]+) ]]; then
        printf '%-11s %-16s %8s %8s %8s %10s\n' "$vendor" "$v" "${BASH_REMATCH[1]}" "${BASH_REMATCH[2]}" \
          "${BASH_REMATCH[3]}" "${BASH_REMATCH[4]}"
      else
        printf '%-11s %-16s %s\n' "$vendor" "$v" "run failed (no latency line)"
      fi
    done
  done
done
