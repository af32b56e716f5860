#!/usr/bin/env bash
# Shape from shading of weather/ (bench/results_weather_sfs.md): tsai-shah against multiscale, mean
# angular error of the normal map against the true normals, light given and light estimated.
#   analytic height fields (bench/weather_sfs.cpp): bumps, bumps with cast shadows, 1/f noise,
#   sharp ridges, pits with rims; Lambertian shading, exact normals
#   Blender Cycles scenes of ../weather-gt (bench/weather/make_intrinsic_scenes.py; layout in its
#   README.md): input the true shading pass, and the photo's intensity (mean of linear RGB)
# Needs the bench build: cmake -S . -B build-bench -G Ninja -DCMAKE_BUILD_TYPE=Release -DTEXFORGE_BENCH=ON
#                        cmake --build build-bench --target weather_sfs
# Usage: bench/weather_sfs.sh [GT_DIR]   (default ../weather-gt; $BUILD, default build-bench)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD:-$here/build-bench}
gt=${1:-$here/../weather-gt}
bin=$build/bench/weather_sfs
[[ -x $bin ]] || { echo "weather_sfs.sh: build $bin first (see the header)" >&2; exit 2; }

echo "## Analytic scenes (512 x 512)"
"$bin" analytic 512
echo
if compgen -G "$gt/*/light.json" > /dev/null; then
  echo "## Blender scenes ($gt)"
  "$bin" blender "$gt"/*/
  echo
else
  echo "weather_sfs.sh: no Blender scenes in $gt: skipped" >&2
fi
echo "## Time (noise scene tiled, light estimated)"
echo "| method | size | seconds |"
echo "|---|---|---|"
"$bin" timing 2048
"$bin" timing 4096
