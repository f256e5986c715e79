#!/usr/bin/env bash
# fuzz/run.sh [BUILD_DIR]: the fuzzing stage of `./quadsmc test` (also usable alone).
#   1. configures BUILD_DIR (default build-fuzz) with clang-14, libFuzzer, ASan + UBSan, and builds
#      the fuzz targets (fuzz_scenario, fuzz_codec, fuzz_cdr, fuzz_mcap) and their replay drivers;
#   2. replays fuzz/regressions/<target>/ and fuzz/corpus/<target>/ (ctest -L fuzz);
#   3. fuzzes each target for its share of QUADSMC_FUZZ_SECONDS (default 60: scenario 40 %,
#      cdr 25 %, codec 15 %, mcap 20 %) and prints the inputs executed per target.
# New interesting inputs go to BUILD_DIR/fuzz-corpus/<target>/ (kept between local runs, never
# into the repository). Exit 0: no finding; 1: a finding (input saved under
# BUILD_DIR/fuzz-artifacts/<target>/: add it to fuzz/regressions/<target>/ with the fix);
# 4: configure/build failed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${1:-$ROOT/build-fuzz}"
JOBS="${QUADSMC_JOBS:-2}"
TOTAL="${QUADSMC_FUZZ_SECONDS:-60}"
CC_BIN="${QUADSMC_FUZZ_CC:-clang-14}"
CXX_BIN="${QUADSMC_FUZZ_CXX:-clang++-14}"

say() { echo "[fuzz] $*" >&2; }

if [ ! -f "$BUILD/build.ninja" ]; then
  say "configuring $BUILD ($CXX_BIN, libFuzzer, ASan + UBSan)"
  cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER="$CC_BIN" -DCMAKE_CXX_COMPILER="$CXX_BIN" \
    -DQUADSMC_FUZZ=ON -DQUADSMC_SANITIZE=ON -DQUADSMC_BUILD_TESTS=OFF -DQUADSMC_BUILD_BENCH=OFF \
    >"$BUILD.configure.log" 2>&1 || { cat "$BUILD.configure.log" >&2; say "configure failed"; exit 4; }
  rm -f "$BUILD.configure.log"
fi
say "building the fuzz targets ($JOBS jobs)"
cmake --build "$BUILD" -j "$JOBS" --target fuzz_all >&2 || { say "build failed"; exit 4; }

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:halt_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"

say "replaying fuzz/regressions and fuzz/corpus"
ctest --test-dir "$BUILD/fuzz" --output-on-failure -L fuzz >&2 || { say "a regression or seed input fails"; exit 1; }

targets=(scenario cdr codec mcap)
declare -A share=([scenario]=40 [cdr]=25 [codec]=15 [mcap]=20)
declare -A extra=([scenario]="-dict=$ROOT/fuzz/scenario.dict" [cdr]="" [codec]="" [mcap]="")
summary=()
failed=0
for t in "${targets[@]}"; do
  secs=$(( TOTAL * ${share[$t]} / 100 ))
  [ "$secs" -lt 1 ] && secs=1
  corpus="$BUILD/fuzz-corpus/$t"
  art="$BUILD/fuzz-artifacts/$t"
  log="$BUILD/fuzz-logs/$t.log"
  mkdir -p "$corpus" "$art" "$(dirname "$log")"
  say "fuzzing $t for ${secs} s (log: $log)"
  rc=0
  # shellcheck disable=SC2086
  "$BUILD/fuzz/fuzz_$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$art/" ${extra[$t]} \
    "$corpus" "$ROOT/fuzz/corpus/$t" "$ROOT/fuzz/regressions/$t" >"$log" 2>&1 || rc=$?
  runs=$(grep -a -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1 || true)
  cov=$(grep -a -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || true)
  notes=$(grep -a -E '^fuzz_[a-z]+: (note|[0-9]+ inputs hit)' "$log" | sed 's/^/      /' || true)
  if [ "$rc" -ne 0 ]; then
    failed=1
    summary+=("$t: FINDING after ${runs:-?} inputs (exit $rc); input: $(ls -t "$art" 2>/dev/null | head -1 | sed "s|^|$art/|")")
    grep -a -E 'FINDING|ERROR|SUMMARY|runtime error|Test unit written' "$log" | head -20 >&2 || true
  else
    summary+=("$t: ${runs:-?} inputs in ${secs} s, coverage ${cov:-?} edges, no finding")
  fi
  [ -n "$notes" ] && summary+=("$notes")
done
for line in "${summary[@]}"; do say "$line"; done
if [ "$failed" -ne 0 ]; then
  say "a fuzz target found a crash: reproduce with $BUILD/fuzz/replay_<target> FILE, add FILE to fuzz/regressions/<target>/ with the fix"
  exit 1
fi
exit 0
