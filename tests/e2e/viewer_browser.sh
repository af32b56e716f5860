#!/usr/bin/env bash
# `texforge view` in real headless Chromium (tests/e2e/viewer_browser.mjs): Spot as GLB, and a
# turntable of photographed views: renderings by `texforge render` (with masks, so the 3D/photo
# alignment is checked too) when it exists, stand-in pictures (viewer_photos.mjs) otherwise.
# Skips (77) without node, playwright-core (npm ci) or /usr/bin/chromium, except under CI.
. "${TEXFORGE_SOURCE_DIR:?}/tests/e2e/lib/browser.sh"
"$TEXFORGE" convert "$src/data/spot/spot.obj" -o "$tmp/spot.glb" -q || { echo "FAIL: convert spot"; exit 1; }
if "$TEXFORGE" render --help 2>/dev/null | grep -q -- --turntable; then
  "$TEXFORGE" render "$tmp/spot.glb" --turntable 8 --frames "$tmp/photos" --size 480x360 -q ||
    { echo "FAIL: texforge render --turntable"; exit 1; }
else
  echo "note: texforge render --turntable not available: stand-in photos"
  node "$src/tests/e2e/viewer_photos.mjs" "$src/data/spot/spot.obj" "$tmp/photos" 8 || exit 1
fi
# A baked Spot (base colour + occlusion + normal maps) for the map toggles: Spot baked onto a
# smoothed copy of itself, so that its normal map has visible detail.
node "$src/tests/e2e/smooth_obj.mjs" "$src/data/spot/spot.obj" "$tmp/spot_smooth.obj" 4 &&
  "$TEXFORGE" bake --high "$src/data/spot/spot.obj" --low "$tmp/spot_smooth.obj" --maps normal,ao,color --ao-rays 8 \
    --resolution 256 --ray-fraction 0.03 -o "$tmp/spot_baked.glb" -q || { echo "FAIL: bake spot"; exit 1; }
# A weathered Spot (texforge weather: base colour + normal map) from a synthetic rusted-plate photo.
python3 "$src/tests/e2e/weather_photo.py" "$tmp" 128 &&
  "$TEXFORGE" weather sample "$tmp/photo.png" --seeds "$tmp/seeds.json" --strength 3 -o "$tmp/wsample" -q &&
  "$TEXFORGE" weather apply "$src/data/spot/spot.obj" --sample "$tmp/wsample" -o "$tmp/spot_weathered.glb" --scale 0.004 \
    --texture-size 512 -q || { echo "FAIL: weather spot"; exit 1; }
out="${VIEWER_TEST_OUT:-$tmp/shots}"
mkdir -p "$out"
# NODE_PATH: the .mjs lives in tests/e2e but its packages in the source root's node_modules.
cd "$src" && timeout 600 node "$src/tests/e2e/viewer_browser.mjs" "$TEXFORGE" "$tmp/spot.glb" "$tmp/photos" "$out" "$tmp/spot_baked.glb" "$tmp/spot_weathered.glb"
