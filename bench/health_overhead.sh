#!/usr/bin/env bash
# What the health tools cost the simulation they watch (issue 5: "< 5 % of the lockstep wall
# time of the paper scenario while attached"). Runs the paper scenario (lockstep, default lineup)
# ROUNDS times in each of three conditions, interleaved (order rotating) so that machine load
# drifts hit all of them alike:
#   none    nothing attached;
#   top     `quadsmc top --json` attached for the whole run (its default: Status + a 0.1 s data
#           slice every 2 s);
#   status  `quadsmc status` started every 0.5 s for the whole run;
#   list    `quadsmc list` started every 0.5 s (discovery only, no data reader);
#   top-no-data  `quadsmc top --no-data` (Status and discovery only);
#   hz      `quadsmc hz PlantState` attached (its default: above 2 kHz it listens 0.15 s of every s);
#   hz-continuous  `quadsmc hz PlantState --continuous` (a reader of every sample throughout);
# the last four only when chosen, e.g. QUADSMC_OVERHEAD_CONDITIONS="none top hz hz-continuous"
# (default: "none top status").
# The wall time is the plant's own "N steps in X s of stepping" (first to last step: start-up and
# the wait for the monitor's outputs excluded). Each run's
# telemetry.csv must equal the first one (the tools never change the result).
# Prints one JSON object: per condition the runs, their median and its change vs none, the
# median of the per-round (paired) changes, and the CPU seconds the tool itself used.
# Usage: bench/health_overhead.sh BUILD_DIR [ROUNDS]   (default 5; ~15 s per round)
set -euo pipefail
BUILD="${1:?usage: bench/health_overhead.sh BUILD_DIR [ROUNDS]}"
ROUNDS="${2:-5}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="$BUILD/bin/quadsmc"
TMP="$(mktemp -d)"
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$TMP"' EXIT

wall_of() {  # the plant's stepping seconds from a launch log
  grep -oE 'quadsmc-plant: [0-9]+ steps in [0-9.]+ s of stepping' "$1" | grep -oE '[0-9.]+ s of' | grep -oE '^[0-9.]+'
}

run_one() {  # condition round
  local cond="$1" i="$2" tag="qsm-ovh-$$-$1-$2" out="$TMP/$1-$2"
  "$BIN" launch "$ROOT/configs/paper.yaml" --out "$out" --tag "$tag" > "$out.log" 2>&1 &
  local launch=$!
  local tool=""
  case "$cond" in
    top) "$BIN" top --tag "$tag" --json --timeout 30 > "$out.top" 2>&1 & tool=$! ;;
    top-no-data) "$BIN" top --tag "$tag" --json --no-data --timeout 30 > "$out.top" 2>&1 & tool=$! ;;
    hz) "$BIN" hz PlantState --tag "$tag" --timeout 30 > "$out.hz" 2>&1 & tool=$! ;;
    hz-continuous) "$BIN" hz PlantState --tag "$tag" --timeout 30 --continuous > "$out.hz" 2>&1 & tool=$! ;;
    status|list) (while kill -0 "$launch" 2>/dev/null; do
               "$BIN" "$cond" --tag "$tag" --timeout 2 >> "$out.$cond" 2>&1 || true
               sleep 0.5
             done) & tool=$! ;;
  esac
  local rc=0
  wait "$launch" || rc=$?
  local cpu=0
  if [ -n "$tool" ]; then
    # CPU seconds of the tool: its own (top) or its finished children's (the status loop).
    cpu=$(awk -v hz="$(getconf CLK_TCK)" '{printf "%.3f", ($14 + $15 + $16 + $17) / hz}' "/proc/$tool/stat" 2>/dev/null || echo 0)
    kill "$tool" 2>/dev/null || true
    wait "$tool" 2>/dev/null || true
  fi
  if [ "$rc" -ne 0 ]; then echo "bench: launch ($cond, round $i) exited $rc" >&2; tail -5 "$out.log" >&2; exit 1; fi
  if [ -f "$TMP/ref.csv" ]; then
    cmp -s "$out/telemetry.csv" "$TMP/ref.csv" || { echo "bench: $cond run $i telemetry differs" >&2; exit 1; }
  else
    cp "$out/telemetry.csv" "$TMP/ref.csv"
  fi
  echo "$(wall_of "$out.log") $cpu"
}

declare -A runs cpus wall
read -r -a conds <<< "${QUADSMC_OVERHEAD_CONDITIONS:-none top status}"
n=${#conds[@]}
for i in $(seq 1 "$ROUNDS"); do
  for j in $(seq 0 $((n - 1))); do  # the order rotates from round to round
    cond=${conds[$(( (i + j) % n ))]}
    echo "bench: round $i/$ROUNDS, $cond..." >&2
    read -r w cpu < <(run_one "$cond" "$i")
    echo "bench:   plant wall $w s, tool CPU $cpu s" >&2
    runs[$cond]="${runs[$cond]:-}${runs[$cond]:+ }$w"
    cpus[$cond]="${cpus[$cond]:-}${cpus[$cond]:+ }$cpu"
    wall[$cond,$i]=$w
  done
done

median() { tr ' ' '\n' | sort -n | awk '{a[NR]=$1} END {if (NR % 2) print a[(NR+1)/2]; else printf "%.3f\n", (a[NR/2]+a[NR/2+1])/2}'; }
m_none=$(echo "${runs[none]}" | median)
printf '{"rounds": %d, "loadavg_at_end": "%s"' "$ROUNDS" "$(cut -d' ' -f1-3 /proc/loadavg)"
for cond in "${conds[@]}"; do
  m=$(echo "${runs[$cond]}" | median)
  paired=""
  for i in $(seq 1 "$ROUNDS"); do
    paired="$paired $(awk -v a="${wall[$cond,$i]}" -v b="${wall[none,$i]}" 'BEGIN {printf "%.2f", 100 * (a - b) / b}')"
  done
  printf ', "%s": {"wall_s": [%s], "median_s": %s, "change_vs_none_pct": %s, "paired_change_median_pct": %s, "tool_cpu_s": [%s]}' "$cond" \
    "$(echo "${runs[$cond]}" | tr ' ' ',')" "$m" "$(awk -v a="$m" -v b="$m_none" 'BEGIN {printf "%.1f", 100 * (a - b) / b}')" \
    "$(echo $paired | median)" "$(echo "${cpus[$cond]}" | tr ' ' ',')"
done
echo "}"
