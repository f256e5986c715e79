#!/usr/bin/env bash
# The suite's rule (README, "Tests"): no test bounds a wall-clock figure from above. Load can
# only make a process slower, so an upper bound on a duration, a latency or a real-time rate
# turns a busy machine into a red CI; those figures belong to bench/. Lower bounds ("a 3 s
# real-time run cannot end sooner") and deadlines that only catch a hang are fine.
# This check fails on any EXPECT/ASSERT _LT, _LE or _NEAR whose line mentions a clock or a
# timing quantity. Usage: wallclock_bounds.sh TESTS_DIR. Exit 0 clean, 1 offenders listed.
set -euo pipefail
dir="${1:?usage: wallclock_bounds.sh TESTS_DIR}"
words='delay|steady_clock|system_clock|high_resolution_clock|now\(\)|Since\(|took|elapsed|seconds|latency|_ms\b|_us\b|rate_hz|arrival|steps_per_wall|rtf|p50|p90|p99|detection|wall'
hits=$(grep -rnE --include='*.cpp' --include='*.hpp' "(EXPECT|ASSERT)_(LT|LE|NEAR)\(" "$dir" | grep -iE "$words" || true)
if [ -n "$hits" ]; then
  echo "wall-clock upper bounds in tests (move the figure to bench/, assert the behaviour):"
  echo "$hits"
  exit 1
fi
echo "no wall-clock upper bound in $(grep -rlE --include='*.cpp' 'TEST(_F|_P)?\(' "$dir" | wc -l) test files"
