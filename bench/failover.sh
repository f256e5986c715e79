#!/usr/bin/env bash
# Failover and pacing figures (the tests assert the behaviour, these are the numbers):
#   - real time: detection-to-takeover wall time over TRIALS kill -9 of the active controller;
#   - lockstep: detection of a SIGSTOPped active controller over TRIALS (the heartbeat must stop
#     too: target within the 1 s staleness plus one 0.25 s heartbeat period, 1350 ms);
#   - an undisturbed 30 s real-time run at 1 kHz: false failovers (target 0), the achieved rate
#     (target within 2 % of 1 kHz) and the steps that missed their deadline (target < 5 %).
# Prints one JSON object; exit 0 when every target is met, 1 otherwise.
# Usage: bench/failover.sh BUILD_DIR [TRIALS]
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
stop=()
for i in $(seq 1 "$TRIALS"); do
  echo "bench: lockstep SIGSTOP trial $i/$TRIALS..." >&2
  log="$TMP/s$i.log"
  "$Q" launch "$ROOT/configs/paper.yaml" --out "$TMP/s$i" --tag "qfs-$$-$i" --set scenario.duration_s=10 > "$log" 2>&1 &
  L=$!
  for _ in $(seq 1 1500); do grep -q "launch: step " "$log" && break; sleep 0.02; done
  pid=$(grep -oE 'started quadsmc-controller\[amsmc-ssosm\] pid [0-9]+' "$log" | grep -oE '[0-9]+$')
  kill -STOP "$pid"
  wait "$L" || true
  kill -9 "$pid" 2>/dev/null || true
  d=$(grep -oE 'failover 0 -> 4 at step [0-9]+ \(detection [0-9.]+ ms\)' "$log" | grep -oE '[0-9.]+ ms' | grep -oE '[0-9.]+')
  stop+=("${d:-null}")
done
echo "bench: undisturbed 30 s real-time run (false failovers, rate, misses)..." >&2
"$Q" launch "$ROOT/configs/paper.yaml" --out "$TMP/quiet" --tag "qfo-$$-q" \
  --set scenario.mode=realtime > "$TMP/quiet.log" 2>&1 || true
false_fo=$(grep -c "failover" "$TMP/quiet.log" || true)
misses=$(grep -oE '"misses": [0-9]+' "$TMP/quiet/summary.json" | grep -oE '[0-9]+' || echo null)
rate=$(grep -oE '"achieved_rate_hz": [0-9.e+-]+' "$TMP/quiet/summary.json" | grep -oE '[0-9.e+-]+$' || echo null)
list() { printf '%s\n' "$@" | sort -n | paste -sd, - | sed 's/,/, /g'; }
med() { printf '%s\n' "$@" | grep -v null | sort -n | awk '{a[NR]=$1} END {if (NR==0) print "null"; else print a[int((NR+1)/2)]}'; }
worst() { printf '%s\n' "$@" | sort -n | tail -1; }
awk -v f="$false_fo" -v m="$misses" -v r="$rate" -v n="$TRIALS" -v det="$(list "${det[@]}")" \
    -v dmed="$(med "${det[@]}")" -v dworst="$(worst "${det[@]}")" -v st="$(list "${stop[@]}")" \
    -v smed="$(med "${stop[@]}")" -v sworst="$(worst "${stop[@]}")" 'function ok(c) { return c ? "true" : "false" }
BEGIN {
  m_stop = (sworst != "null" && sworst + 0 < 1350); m_fo = (f == 0)
  m_rate = (r != "null" && (r - 1000) ^ 2 < 400); m_miss = (m != "null" && m < 0.05 * 30000)
  printf "{\"trials\": %d, \"realtime_kill9_detection_ms\": [%s], \"median_ms\": %s, \"worst_ms\": %s,\n", n, det, dmed, dworst
  printf " \"lockstep_sigstop_detection_ms\": [%s], \"lockstep_median_ms\": %s, \"lockstep_worst_ms\": %s, \"lockstep_target\": \"< 1350 ms\", \"lockstep_met\": %s,\n", st, smed, sworst, ok(m_stop)
  printf " \"false_failovers_30s_1kHz\": %d, \"false_failovers_met\": %s, \"achieved_rate_hz\": %s, \"rate_target\": \"1000 Hz within 2 %%\", \"rate_met\": %s,\n", f, ok(m_fo), r, ok(m_rate)
  printf " \"misses_30s_1kHz\": %s, \"misses_target\": \"< 5 %% of 30000 steps\", \"misses_met\": %s}\n", m, ok(m_miss)
  exit !(m_stop && m_fo && m_rate && m_miss)
}'
