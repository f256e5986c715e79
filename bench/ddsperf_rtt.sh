#!/usr/bin/env bash
# Cyclone's own loopback round trip: ddsperf ping/pong between two processes for 5 s on an
# isolated loopback-only domain (a discovery tag of its own); prints the median of the
# per-second medians (the first second dropped) in microseconds, or "null".
# Usage: bench/ddsperf_rtt.sh [MODE]   (MODE: "waitset", or empty for ddsperf's default listener)
set -euo pipefail
MODE="${1:-}"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
cat > "$TMP/lo.xml" <<XML
<CycloneDDS xmlns="https://cdds.io/config"><Domain id="any">
 <General><Interfaces><NetworkInterface name="lo"/></Interfaces><AllowMulticast>false</AllowMulticast></General>
 <Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
  <Peers><Peer address="127.0.0.1"/></Peers><Tag>quadsmc-ddsperf-$$</Tag></Discovery></Domain></CycloneDDS>
XML
export CYCLONEDDS_URI="file://$TMP/lo.xml"
# shellcheck disable=SC2086  # MODE is one word or none
timeout 8 ddsperf -D 7 pong $MODE >/dev/null 2>&1 &
PONG=$!
sleep 0.5
# shellcheck disable=SC2086
timeout 6 ddsperf -D 5 ping $MODE > "$TMP/ping.txt" 2>&1 || true
kill "$PONG" 2>/dev/null || true
wait "$PONG" 2>/dev/null || true
grep -oE ' 50% [0-9.]+us' "$TMP/ping.txt" | tail -n +2 | grep -oE '[0-9.]+' | sort -n |
  awk '{a[NR]=$1} END {if (NR==0) print "null"; else print a[int((NR+1)/2)]}'
