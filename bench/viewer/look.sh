#!/usr/bin/env bash
# Viewer look (issue 14): PSNR of the viewer's 3D view at each photographed camera vs the photo,
# inside the silhouette, on the demo's captured product (scripts/demo's turntable + capture), for
# each lighting choice, with this build's viewer and (before) another build's.
#   bench/viewer/look.sh [BEFORE_TEXFORGE]   (run by hand from the source root; ~minutes)
set -euo pipefail
cd "$(dirname "$0")/../.."
before="${1:-}"
out=bench/viewer/out
mkdir -p "$out"
[ -f "$out/capture.glb" ] || {
  build/texforge render data/spot/spot.obj --turntable 12 --elevation 10,40 --size 640x480 --background 0,0,0 \
    --frames "$out/turntable" -q
  build/texforge capture --cameras "$out/turntable/cameras.json" --images "$out/turntable/images" \
    --masks "$out/turntable/masks" -o "$out/capture.glb" --resolution "${RESOLUTION:-2048}" -q
}
lightings=studio,flat,flat+neutral,studio+agx,photo
echo "== after: this build's viewer (build/texforge)"
mkdir -p "$out/after" "$out/before"
node tests/e2e/viewer_look.mjs build/texforge "$out/capture.glb" "$out/turntable" --bench "$lightings" --shots "$out/after"
if [ -n "$before" ]; then
  echo "== before: $before (its default and its presets)"
  node tests/e2e/viewer_look.mjs "$before" "$out/capture.glb" "$out/turntable" --bench studio,flat --shots "$out/before"
fi
