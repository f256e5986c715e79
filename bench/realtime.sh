#!/usr/bin/env bash
# Real-time misses of the default real-time run (configs/paper.yaml, hot standby, 1 kHz), RUNS
# pairs interleaved: a run alone, then a run with `quadsmc top` attached (from the first step
# to the end), so that both see the same machine. Per run: misses of the plant (steps whose
# input came after its deadline), misses in % of the steps, the verdict, the achieved rate.
# Target (issue 16): with top attached < 1 % misses in every run and every verdict passing.
# Prints one JSON object; exit 0 when the target is met, 1 otherwise, 3 when a run could not run.
# Usage: bench/realtime.sh BUILD_DIR [RUNS] [DURATION_S] [-- extra launch args, e.g. --set k=v]
set -uo pipefail
BUILD="${1:?usage: bench/realtime.sh BUILD_DIR [RUNS] [DURATION_S] [-- launch args]}"
RUNS="${2:-10}"
DURATION="${3:-12}"
shift $(( $# < 3 ? $# : 3 ))
[ "${1:-}" = "--" ] && shift
EXTRA=("$@")
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
TMP="$(mktemp -d)"
TOP_PID=""
trap '[ -n "$TOP_PID" ] && kill "$TOP_PID" 2>/dev/null; rm -rf "$TMP"' EXIT
Q="$BUILD/bin/quadsmc"

# run NAME WITH_TOP: one launch; prints "misses steps pass rate" (or "fail" when it did not run)
run() {
  local name="$1" with_top="$2" tag="qrt-$$-$1" log="$TMP/$1.log"
  "$Q" launch "$ROOT/configs/paper.yaml" --out "$TMP/$name" --tag "$tag" \
    --set scenario.mode=realtime --set scenario.duration_s="$DURATION" "${EXTRA[@]}" > "$log" 2>&1 &
  local launch=$!
  if [ "$with_top" = 1 ]; then
    for _ in $(seq 1 1500); do grep -q "launch: step " "$log" && break; sleep 0.02; done
    "$Q" top --tag "$tag" > "$TMP/$name.top" 2>&1 < /dev/null &
    TOP_PID=$!
  fi
  wait "$launch"
  local rc=$?
  if [ -n "$TOP_PID" ]; then
    kill -INT "$TOP_PID" 2>/dev/null
    wait "$TOP_PID" 2>/dev/null
    TOP_PID=""
  fi
  local sj="$TMP/$name/summary.json"
  if [ ! -f "$sj" ] || [ "$rc" -gt 1 ]; then
    echo "bench: $name: launch exited $rc" >&2
    tail -5 "$log" >&2
    echo fail
    return
  fi
  python3 - "$sj" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
rs = j.get("run_stats", {})
print(rs.get("misses", -1), j.get("steps", 0), 1 if j["verdict"]["pass"] else 0, rs.get("achieved_rate_hz", 0))
PY
}

alone=()
with=()
for i in $(seq 1 "$RUNS"); do
  for mode in alone top; do
    echo "bench: real-time run $i/$RUNS ($mode)..." >&2
    r=$(run "$mode$i" "$([ "$mode" = top ] && echo 1 || echo 0)")
    [ "$r" = fail ] && exit 3
    echo "bench:   misses, steps, pass, rate: $r" >&2
    if [ "$mode" = alone ]; then alone+=("$r"); else with+=("$r"); fi
  done
done
python3 - "$RUNS" "$DURATION" "$(printf '%s;' "${alone[@]}")" "$(printf '%s;' "${with[@]}")" <<'PY'
import json, sys
runs, duration = int(sys.argv[1]), float(sys.argv[2])
def parse(s):
    out = []
    for r in s.strip(";").split(";"):
        m, n, p, rate = r.split()
        out.append({"misses": int(m), "steps": int(n), "pass": p == "1", "rate_hz": round(float(rate), 1)})
    return out
def summary(rs):
    pct = sorted(100.0 * r["misses"] / r["steps"] for r in rs)
    return {"misses": [r["misses"] for r in rs], "misses_pct": [round(100.0 * r["misses"] / r["steps"], 3) for r in rs],
            "median_pct": round(pct[len(pct) // 2], 3), "worst_pct": round(pct[-1], 3),
            "verdicts_passed": sum(r["pass"] for r in rs), "rates_hz": [r["rate_hz"] for r in rs]}
a, t = summary(parse(sys.argv[3])), summary(parse(sys.argv[4]))
met = t["worst_pct"] < 1.0 and t["verdicts_passed"] == runs
print(json.dumps({"runs": runs, "duration_s": duration, "alone": a, "top_attached": t,
                  "target": "with top attached: < 1 % misses in every run, every verdict passing",
                  "met": met}))
sys.exit(0 if met else 1)
PY
