#!/bin/bash
# The maps of docs/robustness.md: four batches of the paper scenario (30 s each run) over the four
# controller laws, drawn with `quadsmc batch plot`, copied to docs/figures/robustness_*.png.
# Usage: tools/batch/scripts/robustness_maps.sh [BUILD_DIR] [WORK_DIR] [JOBS]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../../.." && pwd)"
BIN="${1:-$ROOT/build}/bin/quadsmc"
WORK="${2:-/tmp/quadsmc-robustness}"
JOBS="${3:-2}"
CFG="$ROOT/configs/paper.yaml"
V="--variants amsmc-ssosm,amsmc-fosm,amsmc-sta,pid"
FIG="$ROOT/docs/figures"
mkdir -p "$WORK" "$FIG"

# 1. tau_d1 (along the thrust axis) amplitude x frequency.
"$BIN" batch "$CFG" $V --jobs "$JOBS" --out "$WORK/tau_d1" \
  --sweep disturbance.tau_d1.0.amplitude=0:4:5 --sweep disturbance.tau_d1.0.frequency_hz=0.1:1.1:6
# 2. A forward world force (wind_x) amplitude x frequency: the A omega limit of the SSOSM gain.
"$BIN" batch "$CFG" $V --jobs "$JOBS" --out "$WORK/wind_x" \
  --set 'disturbance.wind_x=[{amplitude: 0.0, frequency_hz: 0.1, phase: 0.0}]' \
  --sweep disturbance.wind_x.0.amplitude=0:0.25:6 --sweep disturbance.wind_x.0.frequency_hz=0.05:0.55:6
# 3. A constant lateral world force (wind_y), its amplitude drawn per seed in [0.5, 1.5] x nominal.
"$BIN" batch "$CFG" $V --jobs "$JOBS" --out "$WORK/wind_y" --seeds 5 \
  --set 'disturbance.wind_y=[{amplitude: 0.0, frequency_hz: 0.0, phase: 1.5707963267948966}]' \
  --set uncertainty.disturbance.amplitude_min=0.5 --set uncertainty.disturbance.amplitude_max=1.5 \
  --sweep disturbance.wind_y.0.amplitude=0:0.05:6
# 4. Model error (the controllers' mass) x velocity measurement noise.
"$BIN" batch "$CFG" $V --jobs "$JOBS" --out "$WORK/mass_noise" --seeds 2 \
  --sweep uncertainty.model.mass_factor=0.5:1.5:5 --sweep uncertainty.sensor.noise.velocity=0:4e-5:5

for m in pass rms_s2_after; do
  "$BIN" batch plot "$WORK/tau_d1" --metric $m
  "$BIN" batch plot "$WORK/wind_x" --metric $m
  "$BIN" batch plot "$WORK/mass_noise" --metric $m
done
"$BIN" batch plot "$WORK/mass_noise" --metric z_min
"$BIN" batch plot "$WORK/wind_y" --metric max_abs_x2_after
"$BIN" batch plot "$WORK/wind_y" --metric pass
for d in tau_d1 wind_x mass_noise wind_y; do
  for f in "$WORK/$d"/map_*.png "$WORK/$d"/line_*.png; do
    [ -e "$f" ] && cp "$f" "$FIG/robustness_${d}_$(basename "$f")"
  done
done
echo "maps: $FIG/robustness_*.png"
