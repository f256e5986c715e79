#!/usr/bin/env bash
# The cost of recording (docs/recording.md):
#   1. bench_mcap_writer: the MCAP writer's payload rate on 100-byte messages (target >= 50 MB/s
#      with zstd chunks, the default of run.mcap);
#   2. `quadsmc sim` of the paper scenario with and without run.mcap, ROUNDS interleaved pairs
#      (no figures): the medians and the median of the per-round changes;
#   3. with LAUNCH_ROUNDS > 0: `quadsmc launch` of the paper scenario --no-mcap, default (run.mcap
#      merged from the roles' parts) and --record (a quadsmc record process), interleaved: wall
#      medians and the median of the paired changes against --no-mcap (target: default < 5 %).
# Usage: bench/mcap.sh BUILD_DIR [ROUNDS (5)] [LAUNCH_ROUNDS (0)]. Exit 0 target met, 1 missed,
# 3 could not run.
set -uo pipefail
BUILD="${1:?usage: bench/mcap.sh BUILD_DIR [ROUNDS]}"
ROUNDS="${2:-5}"
LAUNCH_ROUNDS="${3:-0}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
json="$(mktemp)"
out="$(mktemp -d)"
trap 'rm -rf "$json" "$out"' EXIT
"$BUILD/bench/bench_mcap_writer" --benchmark_out="$json" --benchmark_out_format=json >&2 || exit 3
times=()
for r in $(seq 1 "$ROUNDS"); do
  for mode in with without; do
    flag=""; [ "$mode" = without ] && flag="--no-mcap"
    s=$(date +%s.%N)
    "$BUILD/bin/quadsmc" sim "$ROOT/configs/paper.yaml" --out "$out/$mode" --no-figures $flag > /dev/null 2>&1 || exit 3
    e=$(date +%s.%N)
    times+=("$r $mode $(echo "$e - $s" | bc)")
  done
done
size=$(stat -c %s "$out/with/run.mcap")
for r in $(seq 1 "$LAUNCH_ROUNDS"); do
  for mode in nomcap default record; do
    flag=""; [ "$mode" = nomcap ] && flag="--no-mcap"; [ "$mode" = record ] && flag="--record"
    rm -rf "$out/launch"
    s=$(date +%s.%N)
    "$BUILD/bin/quadsmc" launch "$ROOT/configs/paper.yaml" --out "$out/launch" $flag > "$out/launch.log" 2>&1 || exit 3
    e=$(date +%s.%N)
    t=$(echo "$e - $s" | bc)
    times+=("$r launch-$mode $t")
    echo "launch round $r ${flag:-(default run.mcap)}: $t s wall" >&2
  done
done
printf '%s\n' "${times[@]}" | python3 -c '
import json, statistics, sys
rows = [l.split() for l in sys.stdin.read().strip().splitlines()]
w = [float(t) for r, m, t in rows if m == "with"]
# (the launch rows are read below)
wo = [float(t) for r, m, t in rows if m == "without"]
paired = [100 * (a - b) / b for a, b in zip(w, wo)]
bench = json.load(open(sys.argv[1]))["benchmarks"]
rate = {b["name"].split("/")[0]: b["bytes_per_second"] / 1e6 for b in bench}
print("mcap writer, 100-byte messages: zstd %.1f MB/s, uncompressed %.1f MB/s (target >= 50 MB/s with zstd)"
      % (rate["BM_McapWriterZstd"], rate["BM_McapWriterUncompressed"]))
print("sim paper.yaml, %d interleaved rounds: without run.mcap median %.3f s, with %.3f s (%+.1f %%; median of the paired changes %+.1f %%); run.mcap %.1f MB"
      % (len(w), statistics.median(wo), statistics.median(w),
         100 * (statistics.median(w) - statistics.median(wo)) / statistics.median(wo),
         statistics.median(paired), int(sys.argv[2]) / 1e6))
ok = rate["BM_McapWriterZstd"] >= 50
lw = {m: [float(t) for r, mm, t in rows if mm == m] for m in ("launch-nomcap", "launch-default", "launch-record")}
if lw["launch-nomcap"]:
    base = lw["launch-nomcap"]
    for m, label in (("launch-default", "run.mcap from the roles (default)"), ("launch-record", "--record")):
        pc = [100 * (a - b) / b for a, b in zip(lw[m], base)]
        print("launch paper.yaml, %d interleaved rounds: --no-mcap median %.2f s, %s %.2f s (median of the paired changes %+.1f %%)"
              % (len(base), statistics.median(base), label, statistics.median(lw[m]), statistics.median(pc)))
    ok = ok and statistics.median([100 * (a - b) / b for a, b in zip(lw["launch-default"], base)]) < 5
sys.exit(0 if ok else 1)
' "$json" "$size"
