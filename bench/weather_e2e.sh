#!/usr/bin/env bash
# texforge weather end to end on a real photo (bench/data/weather/paint_rust_patches.jpg, CC0, with
# its hand-marked seeds): the sample (albedo, normals, degree map), then three meshes weathered with
# it: the paper's plate (radial, bench/weather/plate.py), the bundled Spot (rust rising from the
# ground: axis:-y) and the teapot of ../shared/data (radial from its centre) when present. Prints a
# table of sizes and times, and writes pictures: texforge render (lit: base colour + normal map)
# and a viewer screenshot (real headless Chromium), and the docs montages.
#   bench/weather_e2e.sh [OUT_DIR] [PHOTO SEEDS]    (after scripts/setup; needs build/texforge)
set -euo pipefail
cd "$(dirname "$0")/.."
T=${TEXFORGE:-build/texforge}
out=${1:-/tmp/texforge-weather-e2e}
photo=${2:-bench/data/weather/paint_rust_patches.jpg}
seeds=${3:-bench/data/weather/paint_rust_patches_seeds.json}
mkdir -p "$out"
python3 bench/weather/plate.py "$out/plate.obj"
t0=$(date +%s.%N)
"$T" weather sample "$photo" --seeds "$seeds" -o "$out/sample" -q
t1=$(date +%s.%N)
echo "| step | input | output | seconds |"
echo "|---|---|---|---|"
echo "| weather sample | $(basename "$photo") | albedo, shading, normal, height, degree | $(awk "BEGIN{printf \"%.2f\", $t1-$t0}") |"
apply() {  # apply NAME MESH RULE VIEW
  local t0 t1
  t0=$(date +%s.%N)
  "$T" weather apply "$2" --sample "$out/sample" -o "$out/$1.glb" --degree "$3" --texture-size 1024 --maps "$out/$1_maps" \
    --report "$out/$1.json" -q
  t1=$(date +%s.%N)
  "$T" render "$out/$1.glb" -o "$out/$1_lit.png" --shading lit --view "$4" --samples 16 --size 512x512 -q
  local faces
  faces=$(python3 -c "import json; j = json.load(open('$out/$1.json')); print(j['faces'], 'faces,', j['charts'], 'charts')")
  echo "| weather apply --degree $3 | $1 ($faces) | 1024^2 base colour + normal + height | $(awk "BEGIN{printf \"%.2f\", $t1-$t0}") |"
}
apply plate "$out/plate.obj" radial 0,55
apply spot data/spot/spot.obj axis:-y 35,15
teapot=../shared/data/meshes/teapot/teapot.obj
[ -f "$teapot" ] && apply teapot "$teapot" radial 30,25
# Pictures: the sample's maps, the weathered meshes.
python3 bench/weather/montage.py "$out/sample_maps.png" 256 "$out/sample/albedo.png" "$out/sample/normal.png" \
  "$out/sample/degree.png" "$out/sample/degree_view.png"
# (the docs picture: the plate and Spot, whose licences allow it; the teapot's source gives none)
python3 bench/weather/montage.py "$out/weathered.png" 384 "$out/plate_lit.png" "$out/spot_lit.png"
if [ -x /usr/bin/chromium ] && [ -d node_modules/playwright-core ]; then
  node bench/weather/viewer_shot.mjs "$T" "$out/spot.glb" "$out/spot_viewer.png" >/dev/null
fi
echo "pictures: $out/sample_maps.png $out/weathered.png $out/spot_viewer.png"
