#!/usr/bin/env bash
# Silhouette benchmark (issue 13): texforge capture on scenes with reference masks, its
# --save-masks scored by bench/silhouette_iou.py (IoU per view against the reference, through-hole
# pixels kept). A scene = a folder with cameras.json, images/, masks/ (reference) and optionally
# background/ (clean plates: PLATE=1 passes --background-images); or, for real rings, a scene.json
# naming "cameras" and "images" (the capbench Middlebury scenes). Run by hand, not in CI.
#   bench/silhouette.sh SCENE...       ARGS="--segment grabcut" TEXFORGE=build/texforge PLATE=1
# Small capture settings (the masks are what is scored): --grid 64 --faces 1000 --resolution 256.
set -euo pipefail
cd "$(dirname "$0")/.."
tf="${TEXFORGE:-build/texforge}"
out="${BENCH_OUT:-/tmp/texforge-silhouette-bench}"
args="${ARGS:-}"
mkdir -p "$out"
for scene in "$@"; do
  name=$(basename "$scene")
  d="$out/$name"
  rm -rf "$d" && mkdir -p "$d"
  cams="$scene/cameras.json" imgs="$scene/images"
  if [ ! -f "$cams" ] && [ -f "$scene/scene.json" ]; then
    cams=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['cameras'])" "$scene/scene.json")
    imgs=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['images'])" "$scene/scene.json")
  fi
  plate=""
  [ "${PLATE:-0}" = 1 ] && [ -d "$scene/background" ] && plate="--background-images $scene/background"
  start=$(date +%s.%N)
  # shellcheck disable=SC2086
  "$tf" capture --cameras "$cams" --images "$imgs" -o "$d/model.glb" --grid 64 --faces 1000 --resolution 256 \
    --save-masks "$d/masks" --report "$d/report.json" -q $plate $args
  end=$(date +%s.%N)
  /usr/bin/python3 bench/silhouette_iou.py --masks "$d/masks" --ref "$scene/masks" --json "$d/iou.json" \
    --label "$name${args:+ ($args)}${plate:+ (plate)} [capture $(printf '%.1f' "$(echo "$end - $start" | bc)") s]"
done
