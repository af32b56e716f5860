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
# Without masks or --embed-background the element takes the photos' backdrop (black here), else white.
"$TEXFORGE" view "$tmp/plain.glb" --photos "$tmp/wide/cameras.json" --export "$tmp/bg" --embed -q &&
  grep -q 'background="#000000"' "$tmp/bg/snippet.html" || { echo "FAIL: the embed does not take the photos' black backdrop"; exit 1; }
"$TEXFORGE" view "$tmp/plain.glb" --export "$tmp/bg" --embed -q && grep -q 'background="#ffffff"' "$tmp/bg/snippet.html" ||
  { echo "FAIL: without photos the embed's background is not white"; exit 1; }
echo "ok   the embed's background: the photos' uniform backdrop when there are no masks, else white"
cd "$src" && timeout 120 node "$src/tests/e2e/embed_present.mjs" "$TEXFORGE" "$tmp" ${EMBED_TEST_OUT:+--shots "$EMBED_TEST_OUT"}
