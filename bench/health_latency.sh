#!/usr/bin/env bash
# How fast and how exact the health tools are (the figures the tests no longer bound):
#   1. `quadsmc status` against a running lockstep launch: whole command, discovery included,
#      ROUNDS runs (target: under 1 s each);
#   2. hz PlantState on a real-time run: arrival and source rate against 1 kHz (target: 1 %);
#   3. kill -9 of the controller of a real-time run: seconds until an attached `top --json
#      --no-proc` (DDS only) shows it not OK (target: 1 s);
#   4. SIGSTOP of the controller of a lockstep run: seconds until `doctor` names the role that
#      holds the step (target: under the default 2 s watchdog).
# Prints one JSON object with the figures, the targets and whether each was met; exit 0 when
# every target is met, 1 otherwise. Usage: bench/health_latency.sh BUILD_DIR [ROUNDS]
set -euo pipefail
BUILD="${1:?usage: bench/health_latency.sh BUILD_DIR [ROUNDS]}"
ROUNDS="${2:-5}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
Q="$BUILD/bin/quadsmc"
PAPER="$ROOT/configs/paper.yaml"
TMP="$(mktemp -d)"
PIDS=()
cleanup() { for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null || true; done; rm -rf "$TMP"; }
trap cleanup EXIT
now() { date +%s.%N; }
wait_for() {  # wait_for FILE PATTERN SECONDS
  for _ in $(seq 1 $(( $3 * 50 ))); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.02; done
  echo "bench: '$2' did not appear in $1" >&2; return 1
}
pid_of() { grep -oE "started quadsmc-$2(\[[a-z-]*\])? pid [0-9]+" "$1" | head -1 | grep -oE '[0-9]+$'; }
median() { sort -n | awk '{a[NR]=$1} END {if (NR==0) print "null"; else print a[int((NR+1)/2)]}'; }

# 1. status latency (lockstep launch, long enough to stay up)
echo "bench: status answer time, $ROUNDS rounds..." >&2
tag="qhl-$$-ok"
"$Q" launch "$PAPER" --out "$TMP/ok" --tag "$tag" --set scenario.duration_s=600 > "$TMP/ok.log" 2>&1 &
PIDS+=("$!")
wait_for "$TMP/ok.log" "launch: step " 60
status_s=()
for _ in $(seq 1 "$ROUNDS"); do
  t0=$(now)
  "$Q" status --tag "$tag" > /dev/null 2>&1 || true
  status_s+=("$(awk -v a="$t0" -v b="$(now)" 'BEGIN {printf "%.3f", b - a}')")
done
kill -INT "${PIDS[-1]}" 2>/dev/null || true
wait "${PIDS[-1]}" 2>/dev/null || true
status_med=$(printf '%s\n' "${status_s[@]}" | median)
status_max=$(printf '%s\n' "${status_s[@]}" | sort -n | tail -1)

# 2 + 3. hz accuracy and kill -9 detection on a real-time launch (no standby: the controller stays dead)
echo "bench: hz accuracy and STALE detection (real time)..." >&2
tag="qhl-$$-rt"
"$Q" launch "$PAPER" --out "$TMP/rt" --tag "$tag" --set scenario.mode=realtime --set scenario.duration_s=60 \
  --set 'variants.standbys=[]' > "$TMP/rt.log" 2>&1 &
PIDS+=("$!")
wait_for "$TMP/rt.log" "launch: step " 60
hz=$("$Q" hz PlantState --tag "$tag" --window 1000 --duration 2.5 --json 2>/dev/null | tail -1)
arrival=$(echo "$hz" | grep -oE '"arrival": *\{[^}]*"rate_hz": *[0-9.e+-]+' | grep -oE '[0-9.e+-]+$' || echo null)
source_hz=$(echo "$hz" | grep -oE '"source": *\{[^}]*"rate_hz": *[0-9.e+-]+' | grep -oE '[0-9.e+-]+$' || echo null)
"$Q" top --tag "$tag" --json --no-proc --period 0.1 > "$TMP/top.jsonl" 2>/dev/null &
PIDS+=("$!")
sleep 1.5
ctl=$(pid_of "$TMP/rt.log" controller)
killed=$(now)
kill -9 "$ctl"
sleep 2
kill "${PIDS[-1]}" 2>/dev/null || true
detect=$(python3 - "$TMP/top.jsonl" "$ctl" "$killed" <<'PY'
import json, sys
path, pid, t_fault = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
for line in open(path):
    try:
        f = json.loads(line)
    except ValueError:
        continue
    if f.get("time_s", 0) < t_fault:
        continue
    level = next((p.get("level") for p in f.get("processes", [])
                  if p.get("pid") == pid and not p.get("gone", False)), "MISSING")
    if level != "OK":
        print("%.3f" % (f["time_s"] - t_fault))
        sys.exit(0)
print("null")
PY
)
kill -INT "${PIDS[-2]}" 2>/dev/null || true
wait "${PIDS[-2]}" 2>/dev/null || true

# 4. doctor names a lockstep stall
echo "bench: doctor on a stalled lockstep step..." >&2
tag="qhl-$$-stall"
"$Q" launch "$PAPER" --out "$TMP/st" --tag "$tag" --set dds.watchdog_s=30 --set scenario.duration_s=600 \
  --set 'variants.standbys=[]' > "$TMP/st.log" 2>&1 &
PIDS+=("$!")
wait_for "$TMP/st.log" "launch: step " 60
ctl=$(pid_of "$TMP/st.log" controller)
kill -STOP "$ctl"
t0=$(now)
"$Q" doctor --tag "$tag" --json > "$TMP/doctor.json" 2>/dev/null || true
doctor_s=$(awk -v a="$t0" -v b="$(now)" 'BEGIN {printf "%.3f", b - a}')
named=$(grep -q "held by" "$TMP/doctor.json" && echo true || echo false)
kill -CONT "$ctl" 2>/dev/null || true
kill -INT "${PIDS[-1]}" 2>/dev/null || true
wait "${PIDS[-1]}" 2>/dev/null || true

awk -v sm="$status_med" -v sx="$status_max" -v sa="$(IFS=,; echo "${status_s[*]}")" -v ar="$arrival" \
    -v sr="$source_hz" -v d="$detect" -v ds="$doctor_s" -v dn="$named" 'function ok(c) { return c ? "true" : "false" }
BEGIN {
  m1 = (sx != "" && sx < 1.0); m2 = (ar != "null" && sr != "null" && (ar - 1000) ^ 2 < 100 && (sr - 1000) ^ 2 < 100)
  m3 = (d != "null" && d <= 1.0); m4 = (dn == "true" && ds < 2.0)
  printf "{\"status_s\": [%s], \"status_median_s\": %s, \"status_target\": \"< 1 s\", \"status_met\": %s,\n", sa, sm, ok(m1)
  printf " \"hz_arrival_hz\": %s, \"hz_source_hz\": %s, \"hz_target\": \"1000 Hz within 1 %%\", \"hz_met\": %s,\n", ar, sr, ok(m2)
  printf " \"stale_after_kill9_s\": %s, \"stale_target\": \"<= 1 s\", \"stale_met\": %s,\n", d, ok(m3)
  printf " \"doctor_names_stall_s\": %s, \"doctor_named\": %s, \"doctor_target\": \"< 2 s\", \"doctor_met\": %s}\n", ds, dn, ok(m4)
  exit !(m1 && m2 && m3 && m4)
}'
