#!/usr/bin/env bash
# The embed's presentation mode (issue 14): photos under a strong radial lens and their masks,
# exported with `texforge view --export DIR --embed --masks`, opened from file:// in headless
# Chromium: silhouette IoU >= 0.99 at each snapped camera, one background (photos matted), rest
# detection by time (tests/e2e/embed_present.mjs). Spot without its texture, 3 cameras, 400x300.
# Skips (77) without node, playwright-core (npm ci) or /usr/bin/chromium, except under CI.
. "${TEXFORGE_SOURCE_DIR:?}/tests/e2e/lib/browser.sh"
"$TEXFORGE" render --help 2>/dev/null | grep -q -- --frames || { echo "SKIP: texforge render --frames not built"; exit 77; }
grep -v '^mtllib\|^usemtl' "$src/data/spot/spot.obj" > "$tmp/plain.obj"
"$TEXFORGE" convert "$tmp/plain.obj" -o "$tmp/plain.glb" -q || { echo "FAIL: convert"; exit 1; }
"$TEXFORGE" render "$tmp/plain.glb" --turntable 3 --elevation 15 --view 0,15,0.8 --fov 60 --size 400x300 --background 0,0,0 \
  --frames "$tmp/wide" -q || { echo "FAIL: texforge render --frames"; exit 1; }
cd "$src" && timeout 120 node "$src/tests/e2e/embed_present.mjs" "$TEXFORGE" "$tmp" ${EMBED_TEST_OUT:+--shots "$EMBED_TEST_OUT"}
