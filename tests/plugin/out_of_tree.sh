#!/usr/bin/env bash
# Plugin.ExampleBuildsOutOfTreeAndFlies: examples/plugin configured and built as its own project
# against the installed package (find_package(quadsmc), quadsmc::plugin; the prefix is the
# Plugin.InstallsHeaderAndPackageConfig fixture), then flown by `quadsmc sim`: swapped in at
# 10 s, back at 20 s, the verdict passing.
# Usage: out_of_tree.sh SOURCE_DIR BINARY_DIR PREFIX
set -euo pipefail
src=$1 bin=$2 prefix=$3
work=$bin/test-plugin-example
rm -rf "$work"
gen=()
command -v ninja > /dev/null && gen=(-G Ninja)
cmake -S "$src/examples/plugin" -B "$work" "${gen[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix"
cmake --build "$work"
lib=$work/libmy_pd.so
test -f "$lib" || { echo "out_of_tree: $lib was not built"; exit 1; }
params='{heading_kp: 5.0, heading_kd: 0.02, lateral_gain: 1.0, yaw_rate_limit: 10.0, speed_kp: 20.0, speed_ki: 100.0, integral_limit: 5.0, accel_limit: 50.0}'
out=$("$bin/bin/quadsmc" sim "$src/configs/paper.yaml" --out "$work/run" --no-figures --no-mcap \
  --set "variants.plugins=[{name: my-pd, library: $lib, params: $params}]" \
  --set 'variants.standbys=[hover, my-pd]' \
  --set 'variants.schedule=[{t_s: 10.0, variant: my-pd}, {t_s: 20.0, variant: amsmc-ssosm}]' 2>&1) || {
  echo "$out"; echo "out_of_tree: quadsmc sim failed"; exit 1; }
echo "$out"
grep -q "verdict: PASS" <<< "$out" || { echo "out_of_tree: no PASS"; exit 1; }
grep -q "amsmc-ssosm -> my-pd" <<< "$out" || { echo "out_of_tree: no swap to my-pd"; exit 1; }
echo "out_of_tree: ok"
