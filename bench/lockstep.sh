#!/usr/bin/env bash
# Lockstep cost against Cyclone's loopback round trip, measured in the same run (issue 3):
#   1. ddsperf ping/pong between two processes (waitset mode, loopback-only config), 5 s;
#   2. the wrapper's own ping-pong (bench_dds_roundtrip, loopback UDP);
#   3. the paper scenario distributed (quadsmc launch, lockstep), wall time per simulated step.
# Prints one JSON object. Usage: bench/lockstep.sh BUILD_DIR [RUNS]
set -euo pipefail
BUILD="${1:?usage: bench/lockstep.sh BUILD_DIR [RUNS]}"
RUNS="${2:-3}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
echo "bench: ddsperf ping/pong (5 s)..." >&2
DDSPERF_P50=$("$ROOT/bench/ddsperf_rtt.sh" waitset)
echo "bench: wrapper ping-pong..." >&2
WRAP=$("$BUILD/bench/dds/bench_dds_roundtrip" --samples 20000 --topology udp 2>/dev/null | tail -1)
WRAP_P50=$(echo "$WRAP" | grep -oE '"median_us": [0-9.]+' | tail -1 | grep -oE '[0-9.]+$')
best=""
for i in $(seq 1 "$RUNS"); do
  echo "bench: quadsmc launch configs/paper.yaml (run $i/$RUNS)..." >&2
  "$BUILD/bin/quadsmc" launch "$ROOT/configs/paper.yaml" --out "$TMP/run$i" > "$TMP/run$i.log" 2>&1
  rate=$(grep -oE 'quadsmc-plant: [0-9]+ steps in [0-9.]+ s of stepping \(stepping rate [0-9]+ steps/s' "$TMP/run$i.log" |
    grep -oE 'rate [0-9]+' | grep -oE '[0-9]+')
  us=$(awk -v r="$rate" 'BEGIN {printf "%.1f", 1e6 / r}')
  cmp -s "$TMP/run$i/telemetry.csv" "$TMP/run1/telemetry.csv" || { echo "runs differ" >&2; exit 1; }
  if [ -z "$best" ] || awk -v a="$us" -v b="$best" 'BEGIN {exit !(a < b)}'; then best="$us"; fi
  all="${all:-}${all:+, }$us"
done
awk -v d="$DDSPERF_P50" -v w="$WRAP_P50" -v s="$best" -v all="$all" 'BEGIN {
  printf "{\"ddsperf_rtt_median_us\": %s, \"wrapper_rtt_median_us\": %s, \"lockstep_us_per_step_best\": %s, \"lockstep_us_per_step_runs\": [%s], \"scenario_30s_wall_s\": %.2f, \"ratio_to_ddsperf\": %.2f, \"ratio_to_wrapper\": %.2f}\n",
    d, w, s, all, s * 30001 / 1e6, s / d, s / w }'
