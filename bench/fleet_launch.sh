#!/usr/bin/env bash
# Distributed fleets (docs/fleet.md): the wall time per step and per vehicle-step of `quadsmc
# launch` of configs/fleet.yaml in lockstep for N vehicles (N = 1 is configs/paper.yaml, a
# one-vehicle run), against ddsperf's loopback round trip (ping/pong, default listener mode)
# measured in the same run. Fleets run with --no-telemetry (verdicts and summaries, no CSV:
# the closed loop, not the disk) unless FLEET_TELEMETRY=1; FLEET_SETS="k=v ..." adds overrides to
# every run (e.g. FLEET_SETS="variants.standbys=[]": no hot standby). Prints a table and one JSON
# object.
# Usage: bench/fleet_launch.sh BUILD_DIR [N...]   (default N: 1 10 100; FLEET_SECONDS=30)
set -euo pipefail
BUILD="${1:?usage: bench/fleet_launch.sh BUILD_DIR [N...]}"
shift
SIZES=("$@")
[ ${#SIZES[@]} -gt 0 ] || SIZES=(1 10 100)
SECONDS_SIM="${FLEET_SECONDS:-30}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
echo "bench: ddsperf ping/pong, listener mode (5 s)..." >&2
RTT=$("$ROOT/bench/ddsperf_rtt.sh")
echo "bench: ddsperf round trip p50 ${RTT} us" >&2
sets=()
for kv in ${FLEET_SETS:-}; do sets+=(--set "$kv"); done
rows=""
printf '%8s %14s %22s %14s %16s %8s\n' N "us/step" "us/vehicle-step" "x ddsperf" "x real time" verdict >&2
for n in "${SIZES[@]}"; do
  log="$TMP/n$n.log"
  if [ "$n" -le 1 ]; then
    "$BUILD/bin/quadsmc" launch "$ROOT/configs/paper.yaml" --no-mcap "${sets[@]}" --set scenario.duration_s="$SECONDS_SIM" \
      --out "$TMP/n$n" > "$log" 2>&1 && rc=0 || rc=$?
    rate=$(grep -oE 'stepping rate [0-9]+ steps/s' "$log" | grep -oE '[0-9]+' | head -1)
  else
    extra=()
    [ "${FLEET_TELEMETRY:-0}" = 1 ] || extra=(--no-telemetry)
    "$BUILD/bin/quadsmc" launch "$ROOT/configs/fleet.yaml" "${extra[@]}" "${sets[@]}" --set fleet.count="$n" \
      --set scenario.duration_s="$SECONDS_SIM" --out "$TMP/n$n" > "$log" 2>&1 && rc=0 || rc=$?
    rate=$(grep -oE 'of stepping \([0-9]+ steps/s' "$log" | grep -oE '[0-9]+' | head -1)
  fi
  [ -n "$rate" ] || { echo "bench: N=$n: no stepping rate (exit $rc); log:" >&2; tail -20 "$log" >&2; exit 1; }
  verdict=$([ "$rc" = 0 ] && echo PASS || echo "FAIL($rc)")
  awk -v n="$n" -v r="$rate" -v d="$RTT" -v v="$verdict" 'BEGIN {
    us = 1e6 / r; printf "%8d %14.1f %22.2f %14.2f %16.2f %8s\n", n, us, us / n, us / d, r / 1000.0, v }' >&2
  rows="${rows}${rows:+, }$(awk -v n="$n" -v r="$rate" -v d="$RTT" -v v="$verdict" 'BEGIN {
    us = 1e6 / r; printf "{\"n\": %d, \"us_per_step\": %.1f, \"us_per_vehicle_step\": %.3f, \"ratio_to_ddsperf\": %.2f, \"realtime_factor\": %.3f, \"verdict\": \"%s\"}", n, us, us / n, us / d, r / 1000.0, v }')"
done
echo "{\"ddsperf_rtt_p50_us\": ${RTT}, \"seconds\": ${SECONDS_SIM}, \"runs\": [${rows}]}"
# The targets of issue 13 (exit 1 when one is missed): 100 vehicles at least 5x real time; the
# wall time per vehicle-step at N = 100 at most 1.2x that at N = 10; one vehicle at most 2x
# ddsperf's round trip per step.
echo "{\"runs\": [${rows}]}" | python3 -c '
import json, sys
runs = {r["n"]: r for r in json.load(sys.stdin)["runs"]}
missed = 0
def check(name, ok, text):
    global missed
    print("target %s: %s (%s)" % (name, "met" if ok else "MISSED", text), file=sys.stderr)
    missed += 0 if ok else 1
if 100 in runs:
    check("100 vehicles >= 5x real time", runs[100]["realtime_factor"] >= 5, "%.2fx" % runs[100]["realtime_factor"])
if 100 in runs and 10 in runs:
    r = runs[100]["us_per_vehicle_step"] / runs[10]["us_per_vehicle_step"]
    check("linear cost, N = 100 vs 10 per vehicle-step <= 1.2", r <= 1.2, "%.2f" % r)
if 1 in runs:
    check("one vehicle <= 2x ddsperf", runs[1]["ratio_to_ddsperf"] <= 2, "%.2fx" % runs[1]["ratio_to_ddsperf"])
sys.exit(1 if missed else 0)
'
