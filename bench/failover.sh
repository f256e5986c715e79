#!/usr/bin/env bash
# Real-time failover (issue 4): detection-to-takeover wall time over N trials of kill -9 of the
# active controller, and false failovers in an undisturbed 30 s run at 1 kHz.
# Prints one JSON object. Usage: bench/failover.sh BUILD_DIR [TRIALS]
set -euo pipefail
BUILD="${1:?usage: bench/failover.sh BUILD_DIR [TRIALS]}"
TRIALS="${2:-10}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
Q="$BUILD/bin/quadsmc"
det=()
for i in $(seq 1 "$TRIALS"); do
  echo "bench: failover trial $i/$TRIALS..." >&2
  log="$TMP/t$i.log"
  "$Q" launch "$ROOT/configs/paper.yaml" --out "$TMP/t$i" --tag "qfo-$$-$i" \
    --set scenario.mode=realtime --set scenario.duration_s=4 > "$log" 2>&1 &
  L=$!
  for _ in $(seq 1 300); do grep -q "launch: step " "$log" && break; sleep 0.02; done
  sleep 0.5
  pid=$(grep -oE 'started quadsmc-controller\[amsmc-ssosm\] pid [0-9]+' "$log" | grep -oE '[0-9]+$')
  kill -9 "$pid"
  wait "$L" || true
  d=$(grep -oE 'failover 0 -> 4 at step [0-9]+ \(detection [0-9.]+ ms\)' "$log" | grep -oE '[0-9.]+ ms' | grep -oE '[0-9.]+')
  det+=("${d:-null}")
done
echo "bench: undisturbed 30 s real-time run (false failovers)..." >&2
"$Q" launch "$ROOT/configs/paper.yaml" --out "$TMP/quiet" --tag "qfo-$$-q" \
  --set scenario.mode=realtime > "$TMP/quiet.log" 2>&1 || true
false_fo=$(grep -c "failover" "$TMP/quiet.log" || true)
misses=$(grep -oE '"misses": [0-9]+' "$TMP/quiet/summary.json" | grep -oE '[0-9]+' || echo null)
printf '%s\n' "${det[@]}" | sort -n > "$TMP/d.txt"
awk -v f="$false_fo" -v m="$misses" -v n="$TRIALS" '{a[NR]=$1} END {
  printf "{\"trials\": %d, \"detection_ms\": [", n; for (i=1;i<=NR;i++) printf "%s%s", a[i], (i<NR?", ":"");
  printf "], \"median_ms\": %s, \"worst_ms\": %s, \"false_failovers_30s_1kHz\": %d, \"misses_30s_1kHz\": %s}\n",
    a[int((NR+1)/2)], a[NR], f, m }' "$TMP/d.txt"
