#!/usr/bin/env bash
# Weathering degree map benchmark (weather/, the paper's chapter 5; results in
# bench/results_weather_degree.md). Run by hand, not in CI:
#   cmake -S . -B build-bench -G Ninja -DCMAKE_BUILD_TYPE=Release -DTEXFORGE_BENCH=ON -DTEXFORGE_TESTS=OFF
#   cmake --build build-bench --target weather_degree_bench -j2
#   bench/weather_degree.sh
# 1. synthetic: the clean and the rusted steel photo blended through known degree fields (Spearman
#    of the recovered degree with the field); 2. real: the rust-patches photo with hand-marked seeds
#    and evaluation rectangles (degree inside each, AUC), its colour view written to
#    bench/results_weather_degree/; 3. timing: that photo upscaled to 2048 x 2048 (4.2 MP), as it is
#    and with added noise, 3 runs each on all cores and pinned to one core (taskset).
# Writes the synthetic cases' blends and views to $BENCH_OUT (default /tmp/texforge-weather-degree).
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${BENCH_BIN:-build-bench/bench/weather_degree_bench}"
[ -x "$bin" ] || { echo "weather_degree.sh: build $bin first (see the top of this script)" >&2; exit 1; }
data=bench/data/weather
out="${BENCH_OUT:-/tmp/texforge-weather-degree}"
mkdir -p "$out" bench/results_weather_degree
echo "## synthetic blends (clean: $data/painted_steel_clean.jpg, weathered: $data/steel_rusted.jpg)"
"$bin" synthetic "$data/painted_steel_clean.jpg" "$data/steel_rusted.jpg" "$out"
echo
echo "## real photo with hand-marked seeds and regions ($data/paint_rust_patches.jpg)"
"$bin" real "$data/paint_rust_patches.jpg" "$data/paint_rust_patches_seeds.json" "$data/paint_rust_patches_regions.json" \
  bench/results_weather_degree/paint_rust_patches_degree.png
echo
echo "## timing, 4x upscale, $(nproc) cores (load before: $(cut -d' ' -f1-3 /proc/loadavg))"
"$bin" timing "$data/paint_rust_patches.jpg" "$data/paint_rust_patches_seeds.json" 4 3
echo "## timing, 4x upscale + Gaussian noise sigma 4 (many more distinct colours: the grid coarsens to max_nodes)"
BENCH_NOISE=4 "$bin" timing "$data/paint_rust_patches.jpg" "$data/paint_rust_patches_seeds.json" 4 3
if command -v taskset > /dev/null; then
  echo "## timing, 4x upscale, one core (taskset -c 0)"
  taskset -c 0 "$bin" timing "$data/paint_rust_patches.jpg" "$data/paint_rust_patches_seeds.json" 4 3
  echo "## timing, 4x upscale + noise sigma 4, one core (taskset -c 0)"
  BENCH_NOISE=4 taskset -c 0 "$bin" timing "$data/paint_rust_patches.jpg" "$data/paint_rust_patches_seeds.json" 4 3
fi
