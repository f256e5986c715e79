#!/usr/bin/env bash
# Runs every benchmark and prints their results. Usage: bench/run.sh BUILD_DIR
set -euo pipefail
BUILD="${1:?usage: bench/run.sh BUILD_DIR}"
echo "== closed loop (in process) ==" >&2
"$BUILD/bench/bench_closed_loop" --benchmark_counters_tabular=true
if [ -x "$BUILD/bench/dds/bench_dds_roundtrip" ]; then
  echo "== lockstep vs round trip ==" >&2
  "$(dirname "$0")/lockstep.sh" "$BUILD"
  echo "== health tools attached: lockstep wall time (3 rounds; more: bench/health_overhead.sh BUILD N) ==" >&2
  "$(dirname "$0")/health_overhead.sh" "$BUILD" 3
fi
for b in "$BUILD"/bench/dds/bench_*; do
  [ -x "$b" ] || continue
  echo "== $(basename "$b") ==" >&2
  "$b"
done
