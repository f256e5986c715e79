#!/usr/bin/env bash
# The full chaos run (docs/faults.md; the CI test Chaos.* is a smaller one): a lockstep paper
# run of 30 s simulated with two standbys, FAULTS (default 20) kill -9 / SIGSTOP of a random
# controller at random steps from the seeded script, supervision restarting them. Checks: every
# fault fired, every step logged exactly once, the verdict passes, every failover of the plant's
# log is a change of the telemetry's variant column at its step. Prints one JSON object; exit 0
# when every check holds, 1 otherwise. Replay a run: the same SEED.
# Usage: bench/chaos.sh BUILD_DIR [SEED] [FAULTS] [PLANNED]
set -uo pipefail
BUILD="${1:?usage: bench/chaos.sh BUILD_DIR [SEED] [FAULTS]}"
SEED="${2:-$(date +%s)}"
FAULTS="${3:-20}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
echo "bench: chaos seed $SEED, $FAULTS faults (replay: bench/chaos.sh $BUILD $SEED $FAULTS)" >&2
start=$(date +%s.%N)
# The script plans PLANNED faults (default 2 x FAULTS): one fault at a time, each waiting until
# the previous victim has rejoined, so on a loaded machine the last planned ones may come too
# late for the run; the check is that at least FAULTS fired.
PLANNED="${4:-$((2 * FAULTS))}"
QUADSMC_CHAOS_SEED="$SEED" QUADSMC_CHAOS_FAULTS="$PLANNED" "$BUILD/bin/quadsmc" launch \
  "$ROOT/configs/paper.yaml" --out "$TMP/run" --set "variants.standbys=[amsmc-sta, amsmc-fosm]" \
  > "$TMP/log" 2>&1
rc=$?
wall=$(echo "$(date +%s.%N) - $start" | bc)
fired=$(grep -oE 'chaos: [0-9]+ of' "$TMP/log" | grep -oE '[0-9]+' || echo 0)
kills=$(grep -c 'chaos fault .*: kill -9' "$TMP/log" || true)
stops=$(grep -c 'chaos fault .*: SIGSTOP' "$TMP/log" || true)
restarts=$(grep -c 'launch: restarted quadsmc-controller' "$TMP/log" || true)
grep -oE 'failover [0-9]+ -> [0-9]+ at step [0-9]+' "$TMP/log" | awk '{print $7, $2, $4}' | sort -n > "$TMP/failovers"
awk -F, 'NR > 1 { if (NR == 2) { prev = $(NF-1) } else if ($(NF-1) != prev) { print $1, prev, $(NF-1); prev = $(NF-1) } }' \
  "$TMP/run/telemetry.csv" | sort -n > "$TMP/changes"
rows=$(($(wc -l < "$TMP/run/telemetry.csv") - 1))
ordered=$(awk -F, 'NR > 1 && $1 != NR - 2 { bad = 1 } END { print bad ? "false" : "true" }' "$TMP/run/telemetry.csv")
named=$(cmp -s "$TMP/failovers" "$TMP/changes" && echo true || echo false)
failovers=$(wc -l < "$TMP/failovers")
ok=true
[ "$rc" -eq 0 ] && [ "${fired:-0}" -ge "$FAULTS" ] && [ "$rows" -eq 30001 ] && [ "$ordered" = true ] && \
  [ "$named" = true ] || ok=false
printf '{"seed": %s, "faults_required": %s, "faults_planned": %s, "faults_fired": %s, "kill9": %s, "sigstop": %s, "restarts": %s, "failovers": %s, "rows": %s, "steps_in_order_once": %s, "failovers_named_in_telemetry": %s, "launch_exit": %s, "wall_s": %.1f, "pass": %s}\n' \
  "$SEED" "$FAULTS" "$PLANNED" "${fired:-0}" "$kills" "$stops" "$restarts" "$failovers" "$rows" "$ordered" "$named" "$rc" "$wall" "$ok"
$ok || { grep -E "chaos|failover|restarted|error|verdict|failed" "$TMP/log" | tail -40 >&2; exit 1; }
