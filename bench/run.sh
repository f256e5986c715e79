#!/usr/bin/env bash
# Runs every benchmark, prints its figures, and compares those that have a target with it.
# These are the speed and latency figures the tests do not bound (a test asserts behaviour and
# waits on events; a loaded machine must not turn it red): run them on a quiet machine.
# Usage: bench/run.sh BUILD_DIR. Exit 0 when every target is met, 1 when one is missed (the
# figures are printed either way), 3 when a benchmark could not run.
set -uo pipefail
BUILD="${1:?usage: bench/run.sh BUILD_DIR}"
HERE="$(cd "$(dirname "$0")" && pwd)"
missed=()
failed=()
# target NAME CMD...: runs CMD; exit 1 counts as a missed target, anything else non-zero as failed.
target() {
  local name="$1" rc=0
  shift
  echo "== $name ==" >&2
  "$@" || rc=$?
  case "$rc" in 0) ;; 1) missed+=("$name") ;; *) failed+=("$name (exit $rc)") ;; esac
}
echo "== closed loop (in process) ==" >&2
"$BUILD/bench/bench_closed_loop" --benchmark_counters_tabular=true || failed+=("closed loop")
echo "== fleets in process: cost per vehicle-step, N = 1, 10, 100, 1000 (docs/fleet.md) ==" >&2
"$BUILD/bench/bench_fleet" --benchmark_counters_tabular=true || failed+=("fleet")
if [ -x "$BUILD/bench/dds/bench_dds_roundtrip" ]; then
  echo "== lockstep vs round trip ==" >&2
  "$HERE/lockstep.sh" "$BUILD" || failed+=("lockstep")
  echo "== health tools attached: lockstep wall time (3 rounds; more: bench/health_overhead.sh BUILD N) ==" >&2
  "$HERE/health_overhead.sh" "$BUILD" 3 || failed+=("health overhead")
  target "health tools: status latency, hz accuracy, STALE detection, doctor on a stall" \
    "$HERE/health_latency.sh" "$BUILD" 5
  target "MCAP writer rate and the sim's recording cost (3 rounds; more: bench/mcap.sh BUILD N)" "$HERE/mcap.sh" "$BUILD" 3
  target "distributed fleets: lockstep per step and per vehicle-step, N = 1, 10, 100, vs ddsperf (docs/fleet.md)" \
    "$HERE/fleet_launch.sh" "$BUILD"
  target "failover and real-time pacing (3 trials; more: bench/failover.sh BUILD N)" "$HERE/failover.sh" "$BUILD" 3
  target "real time on 2 cores: misses alone and with top attached (3 pairs; more: bench/realtime.sh BUILD N)" \
    "$HERE/realtime.sh" "$BUILD" 3
  target "on-demand swap pid in real time: started, in sync and active within 1 s, bumpless (3 runs; more: bench/ondemand.sh BUILD N)" \
    "$HERE/ondemand.sh" "$BUILD" 3
  pki="$(mktemp -d)"
  if "$BUILD/bin/quadsmc" security init "$pki/pki" > /dev/null 2>&1; then
    target "DDS Security: secured vs plain round trip" "$BUILD/bench/dds/bench_security_roundtrip" "$pki/pki"
  else
    failed+=("security round trip (security init failed)")
  fi
  rm -rf "$pki"
  echo "== bench_dds_roundtrip ==" >&2
  "$BUILD/bench/dds/bench_dds_roundtrip" || failed+=("dds round trip")
fi
echo >&2
[ ${#missed[@]} -gt 0 ] && printf 'bench: target missed: %s\n' "${missed[@]}" >&2
[ ${#failed[@]} -gt 0 ] && printf 'bench: could not run: %s\n' "${failed[@]}" >&2
if [ ${#failed[@]} -gt 0 ]; then exit 3; fi
if [ ${#missed[@]} -gt 0 ]; then exit 1; fi
echo "bench: every target met" >&2
