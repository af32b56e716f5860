#!/usr/bin/env bash
# Intrinsic decomposition benchmark (weather/, section 1 of weather.hpp): appgen (the default),
# Color Retinex and two trivial baselines on the Blender ground truth of
# bench/weather/make_intrinsic_scenes.py; LMSE (Grosse et al. 2009) and scale-invariant MSE on
# albedo and shading, a markdown table per scene (bench/weather_intrinsic.cpp).
#   bench/weather_intrinsic.sh                   renders the scenes if $GT has none, then scores
#   GT=/work/weather-gt-heldout SEED_OFFSET=1 bench/weather_intrinsic.sh   held-out scenes
#   ARGS="--out /tmp/views" bench/weather_intrinsic.sh                    also writes PNG views
# Needs the bench build: cmake -S . -B build-bench -G Ninja -DCMAKE_BUILD_TYPE=Release
#   -DTEXFORGE_BENCH=ON && cmake --build build-bench --target weather_intrinsic
set -euo pipefail
cd "$(dirname "$0")/.."
gt="${GT:-/work/weather-gt}"
bin="${WEATHER_INTRINSIC:-build-bench/bench/weather_intrinsic}"
[ -x "$bin" ] || { echo "weather_intrinsic.sh: build $bin first (see the header)" >&2; exit 1; }
if ! ls "$gt"/*/image.png > /dev/null 2>&1; then
  blender -b --factory-startup -P bench/weather/make_intrinsic_scenes.py -- "$gt" --samples 32 \
    --seed-offset "${SEED_OFFSET:-0}" 2>&1 | grep -E "^(SCENE|TOTAL_SECONDS)"
  cp bench/weather/README.md "$gt/README.md"
fi
# shellcheck disable=SC2086
"$bin" "$gt" ${ARGS:-}
