#!/usr/bin/env bash
# Live parameter figures (docs/control-room.md; the tests assert the behaviour, these are the
# numbers): in one 30 s paper run, lockstep and then real time (1 kHz), N `quadsmc param set
# controller.gamma=V` as soon as possible, one after the other. Per set the tool prints the
# plant's latency (the request's arrival to PlantState(effective step) out: the 2-step margin in
# lockstep, the ~50 ms margin in real time), the tool's round trip (to the result, which waits
# for the 100 steps after the change), the steps between request and effect, and the real-time
# run's misses, and how long the plant took to validate each set (reload + checks). Prints one JSON object per mode; exit 0 (no targets).
# Usage: bench/param_latency.sh BUILD_DIR [N]
set -euo pipefail
BUILD="${1:?usage: bench/param_latency.sh BUILD_DIR [N]}"
N="${2:-5}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
Q="$BUILD/bin/quadsmc"
for mode in lockstep realtime; do
  log="$TMP/$mode.log"
  "$Q" launch "$ROOT/configs/paper.yaml" --out "$TMP/$mode" --tag "qpl-$$-$mode" \
    --set scenario.mode=$mode > "$log" 2>&1 &
  L=$!
  for _ in $(seq 1 1500); do grep -q "launch: step " "$log" && break; sleep 0.02; done
  lat=(); rtt=(); ahead=()
  for i in $(seq 1 "$N"); do
    out=$("$Q" param set "controller.gamma=$((10 + i))" --tag "qpl-$$-$mode" --timeout 30 2>&1 || true)
    echo "bench: $mode: $out" >&2
    lat+=("$(echo "$out" | grep -oE 'latency [0-9.]+ ms' | grep -oE '[0-9.]+' || echo null)")
    rtt+=("$(echo "$out" | grep -oE '[0-9.]+ ms round trip' | grep -oE '^[0-9.]+' || echo null)")
    s=$(echo "$out" | grep -oE 'effective at step [0-9]+ \(requested at step [0-9]+' | grep -oE '[0-9]+' | tr '\n' ' ' || true)
    ahead+=("$(echo "$s" | awk '{ if (NF == 2) print $1 - $2; else print "null" }')")
  done
  wait "$L" || true
  misses=$(grep -oE '[0-9]+ misses' "$log" | tail -1 | grep -oE '[0-9]+' || echo null)
  val=$(grep -oE 'validated in [0-9.]+ ms' "$log" | grep -oE '[0-9.]+' | tr '\n' ',' | sed 's/,$//' || true)
  join() { local IFS=,; echo "$*"; }
  echo "{\"mode\": \"$mode\", \"sets\": $N, \"latency_ms\": [$(join "${lat[@]}")], \"round_trip_ms\": [$(join "${rtt[@]}")], \"steps_ahead\": [$(join "${ahead[@]}")], \"validation_ms\": [$val], \"run_misses\": $misses}"
done
