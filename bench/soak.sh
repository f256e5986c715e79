#!/usr/bin/env bash
# Soak (issue 16, not in CI): one real-time run of the paper scenario at 1 kHz for DURATION_S
# (default 600 s) with `quadsmc top` attached all along and `quadsmc status` polled every 10 s.
# Every 10 s it samples the resident memory (VmRSS) and the CPU time of each process (the roles,
# the launcher, top) from /proc, while the plant steps; at the end it fits a line to each
# process's RSS from SOAK_FIT_FROM_S on (default 120 s: Cyclone's receive buffers and the start-up
# allocations excluded) and reports the slope in MB per hour, the CPU share, the plant's misses
# and the verdict.
# Targets: every process's RSS slope < 1 MB/h, misses < 1 % of the steps, verdict passing.
# It loads the machine for DURATION_S: run it alone (the roles run SCHED_FIFO where permitted, so
# `nice` lowers only the tools and this script). Prints one JSON object (samples in OUT/rss.csv
# when OUT is given); exit 0 when every target is met, 1 otherwise, 3 when the run failed.
# The monitor writes its outputs (figures of every step) after the last step, which takes about as
# long again as the run: with SOAK_NO_VERDICT=1 the soak stops the launch once the plant is done
# stepping and takes the misses from the plant's last line (no verdict).
# Usage: [SOAK_NO_VERDICT=1] [SOAK_FIT_FROM_S=120] bench/soak.sh BUILD_DIR [DURATION_S] [OUT_DIR]
set -uo pipefail
BUILD="${1:?usage: bench/soak.sh BUILD_DIR [DURATION_S] [OUT_DIR]}"
DURATION="${2:-600}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="${3:-$(mktemp -d)}"
mkdir -p "$OUT"
Q="$BUILD/bin/quadsmc"
TAG="qsoak-$$"
LOG="$OUT/launch.log"
TOP=""
trap '[ -n "$TOP" ] && kill "$TOP" 2>/dev/null' EXIT

"$Q" launch "$ROOT/configs/paper.yaml" --out "$OUT/run" --tag "$TAG" \
  --set scenario.mode=realtime --set scenario.duration_s="$DURATION" > "$LOG" 2>&1 &
LAUNCH=$!
for _ in $(seq 1 1500); do grep -q "launch: step " "$LOG" && break; sleep 0.02; done
"$Q" top --tag "$TAG" > "$OUT/top.txt" 2>&1 < /dev/null &
TOP=$!
echo "t_s,pid,name,rss_kb,cpu_ticks" > "$OUT/rss.csv"
hz=$(getconf CLK_TCK)
t0=$(date +%s)
sample() {
  local now=$(( $(date +%s) - t0 ))
  local pids="$LAUNCH $TOP $(grep -oE 'started quadsmc-[a-z]+(\[[a-z-]+\])? pid [0-9]+' "$LOG" | grep -oE '[0-9]+$' | tr '\n' ' ')"
  for p in $pids; do
    [ -r "/proc/$p/status" ] || continue
    local name rss cpu
    name=$(grep -oE "started quadsmc-[a-z]+(\[[a-z-]+\])? pid $p " "$LOG" | sed -E 's/started (.*) pid .*/\1/')
    [ "$p" = "$LAUNCH" ] && name=launch
    [ "$p" = "$TOP" ] && name=top
    rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$p/status")
    cpu=$(awk '{print $14 + $15}' "/proc/$p/stat")
    echo "$now,$p,$name,${rss:-0},${cpu:-0}" >> "$OUT/rss.csv"
  done
}
STATUS=""
next=$(date +%s)
while kill -0 "$LAUNCH" 2>/dev/null; do
  # Samples while the plant steps only: after its last step the launcher gathers the run's
  # outputs (hundreds of MB for a 10-minute run) and the monitor renders its figures.
  grep -qE "s of stepping|launch: step [0-9]+/[0-9]+ \(100%\)" "$LOG" && break
  sample
  # status in the background (it takes a few seconds on a loaded machine), one at a time
  if [ -z "$STATUS" ] || ! kill -0 "$STATUS" 2>/dev/null; then
    "$Q" status --tag "$TAG" >> "$OUT/status.txt" 2>&1 &
    STATUS=$!
  fi
  next=$(( next + 10 ))
  while kill -0 "$LAUNCH" 2>/dev/null && [ "$(date +%s)" -lt "$next" ]; do sleep 0.5; done
done
# With SOAK_NO_VERDICT=1, the launch stops once the plant has printed its last line (misses).
if [ "${SOAK_NO_VERDICT:-0}" = 1 ]; then
  while kill -0 "$LAUNCH" 2>/dev/null && ! grep -q "s of stepping" "$LOG"; do sleep 0.5; done
  kill -INT "$LAUNCH" 2>/dev/null
fi
[ -n "$STATUS" ] && wait "$STATUS" 2>/dev/null
wait "$LAUNCH"
rc=$?
kill -INT "$TOP" 2>/dev/null
wait "$TOP" 2>/dev/null
TOP=""
if [ "${SOAK_NO_VERDICT:-0}" != 1 ] && { [ ! -f "$OUT/run/summary.json" ] || [ "$rc" -gt 1 ]; }; then
  echo "soak: launch exited $rc" >&2
  tail -5 "$LOG" >&2
  exit 3
fi
python3 - "$OUT" "$DURATION" "$hz" "${SOAK_FIT_FROM_S:-120}" <<'PY'
import csv, json, sys
out, duration, hz, fit_from = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
rows = list(csv.DictReader(open(out + "/rss.csv")))
by = {}
for r in rows:
    by.setdefault((r["name"], r["pid"]), []).append((float(r["t_s"]), float(r["rss_kb"]), float(r["cpu_ticks"])))
procs = {}
for (name, pid), s in sorted(by.items()):
    pts = [p for p in s if fit_from <= p[0] <= duration - 10] or s  # the last 10 s: the run ends
    n = len(pts)
    mt = sum(p[0] for p in pts) / n
    mr = sum(p[1] for p in pts) / n
    var = sum((p[0] - mt) ** 2 for p in pts)
    slope_kb_s = sum((p[0] - mt) * (p[1] - mr) for p in pts) / var if var > 0 else 0.0
    span = s[-1][0] - s[0][0]
    cpu = (s[-1][2] - s[0][2]) / hz / span * 100 if span > 0 else 0.0
    procs[name] = {"pid": int(pid), "samples": len(s), "rss_mb_first": round(s[0][1] / 1024, 2),
                   "rss_mb_last": round(s[-1][1] / 1024, 2), "rss_slope_mb_per_h": round(slope_kb_s * 3600 / 1024, 3),
                   "cpu_pct_of_a_core": round(cpu, 1)}
import os, re
try:
    if os.environ.get("SOAK_NO_VERDICT") == "1":  # the launch was stopped: its summary has no verdict
        raise OSError
    j = json.load(open(out + "/run/summary.json"))
    rs = j.get("run_stats", {})
    steps, misses, rate, verdict = j.get("steps", 0), rs.get("misses", -1), rs.get("achieved_rate_hz"), j["verdict"]["pass"]
except (OSError, ValueError):  # SOAK_NO_VERDICT: the plant's own line
    m = re.search(r"quadsmc-plant: (\d+) steps in ([0-9.]+) s of stepping.*?, (\d+) misses", open(out + "/launch.log").read())
    steps, misses, verdict = (int(m.group(1)), int(m.group(3)), None) if m else (0, -1, None)
    rate = round(steps / float(m.group(2)), 3) if m else None
worst = max((p["rss_slope_mb_per_h"] for p in procs.values()), default=0.0)
met = worst < 1.0 and 0 <= misses < 0.01 * steps and verdict is not False
print(json.dumps({"duration_s": duration, "fit_from_s": fit_from, "steps": steps, "misses": misses,
                  "misses_pct": round(100.0 * misses / steps, 3) if steps else None,
                  "achieved_rate_hz": rate, "verdict_pass": verdict,
                  "processes": procs, "worst_rss_slope_mb_per_h": worst,
                  "target": "RSS slope < 1 MB/h per process, misses < 1 %, verdict passing", "met": met}))
sys.exit(0 if met else 1)
PY
