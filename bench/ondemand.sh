#!/usr/bin/env bash
# On-demand variants (docs/control-room.md): `quadsmc swap pid` on the default launch (the
# paper's law + hover; pid is not running), in real time. Per run: the wall time from the command
# to pid started, in sync (its offer within the bumpless bound) and active, as the tool reports
# it; the swap's |du1| ratio from summary.json (bumpless: <= 10); the run's verdict. RUNS runs
# (default 10), each a fresh 8 s real-time launch. Prints one JSON line per run and a summary
# line; exit 0 when every swap was done within 1 s and bumpless, 1 otherwise.
# Usage: bench/ondemand.sh BUILD_DIR [RUNS] [MODE]   (MODE realtime (default) or lockstep)
set -uo pipefail
BUILD="${1:?usage: bench/ondemand.sh BUILD_DIR [RUNS] [MODE]}"
RUNS="${2:-10}"
MODE="${3:-realtime}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
Q="$BUILD/bin/quadsmc"
ok=true
totals=()
for i in $(seq 1 "$RUNS"); do
  echo "bench: ondemand run $i/$RUNS ($MODE)" >&2
  tag="bench-ondemand-$$-$i"
  "$Q" launch "$ROOT/configs/paper.yaml" --out "$TMP/run$i" --tag "$tag" \
    --set "scenario.mode=$MODE" --set scenario.duration_s=8 > "$TMP/launch$i.log" 2>&1 &
  lpid=$!
  for _ in $(seq 1 600); do grep -q "launch: step " "$TMP/launch$i.log" && break; sleep 0.05; done
  "$Q" swap pid --tag "$tag" --timeout 20 > "$TMP/swap$i.log" 2>&1
  src=$?
  wait "$lpid"
  lrc=$?
  total=$(grep -oE 'active [0-9.]+ ms after the command' "$TMP/swap$i.log" | grep -oE '[0-9.]+' || echo -1)
  sync=$(grep -oE 'in sync as a standby at step [0-9]+: [^,]*, [0-9.]+ ms' "$TMP/swap$i.log" | grep -oE '[0-9.]+ ms$' | grep -oE '[0-9.]+' || echo -1)
  ratio=$(python3 -c "import json,sys; s=json.load(open('$TMP/run$i/summary.json')); w=s['swaps']; print(w[0]['du1_ratio'] if w and w[0]['du1_ratio'] is not None else -1)" 2>/dev/null || echo -1)
  verdict=$(python3 -c "import json; print(str(json.load(open('$TMP/run$i/summary.json'))['verdict']['pass']).lower())" 2>/dev/null || echo false)
  printf '{"run": %d, "mode": "%s", "swap_exit": %d, "synced_ms": %s, "active_ms": %s, "du1_ratio": %s, "launch_exit": %d, "verdict_pass": %s}\n' \
    "$i" "$MODE" "$src" "$sync" "$total" "$ratio" "$lrc" "$verdict"
  if [ "$src" -ne 0 ] || ! python3 -c "import sys; sys.exit(0 if 0 <= $total <= 1000 and 0 <= $ratio <= 10 else 1)"; then
    ok=false
    cat "$TMP/swap$i.log" >&2
  fi
  totals+=("$total")
done
python3 - "${totals[@]}" <<'EOF'
import statistics, sys
v = sorted(float(x) for x in sys.argv[1:] if float(x) >= 0)
if v:
    print('{"runs": %d, "active_ms_median": %.1f, "active_ms_max": %.1f, "active_ms_min": %.1f}' %
          (len(v), statistics.median(v), max(v), min(v)))
EOF
$ok
