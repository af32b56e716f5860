#!/usr/bin/env bash
# The viewer's look (issue 14, parts 3-4) in headless Chromium (tests/e2e/viewer_look.mjs): Spot's
# turntable renderings (black backdrop, as scripts/demo) as the photos of a photo-textured asset:
# PSNR at each photographed camera before/after, one background, --ui/--start-view, the panel, and
# presentation mode under strong radial lens distortion (silhouette IoU >= 0.99).
# Skips (77) without node, playwright-core (npm ci) or /usr/bin/chromium, except under CI.
. "${TEXFORGE_SOURCE_DIR:?}/tests/e2e/lib/browser.sh"
"$TEXFORGE" render --help 2>/dev/null | grep -q -- --frames || { echo "SKIP: texforge render --frames not built"; exit 77; }
"$TEXFORGE" convert "$src/data/spot/spot.obj" -o "$tmp/spot.glb" -q || { echo "FAIL: convert spot"; exit 1; }
"$TEXFORGE" render "$tmp/spot.glb" --turntable 4 --elevation 15 --size 320x240 --background 0,0,0 --frames "$tmp/tt" -q &&
  "$TEXFORGE" render "$tmp/spot.glb" --turntable 3 --elevation 15 --view 0,15,0.8 --fov 60 --size 400x300 --background 0,0,0 \
    --frames "$tmp/wide" -q || { echo "FAIL: texforge render --frames"; exit 1; }
cd "$src" && timeout 300 node "$src/tests/e2e/viewer_look.mjs" "$TEXFORGE" "$tmp/spot.glb" "$tmp/tt" --distort "$tmp/wide" \
  ${VIEWER_TEST_OUT:+--shots "$VIEWER_TEST_OUT"}
