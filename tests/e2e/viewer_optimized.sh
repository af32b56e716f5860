#!/usr/bin/env bash
# Compressed GLBs in the browser (issue 14): Spot through `texforge optimize` (web preset, meshopt
# and --geometry draco) in `texforge view` at 4 photographed cameras (Spot's own renderings) within
# 1 dB of the uncompressed GLB, the Draco decoder fetched only for Draco, the Draco embed export
# from file://, no console errors (tests/e2e/viewer_optimized.mjs).
# Skips (77) without node, playwright-core (npm ci) or /usr/bin/chromium, except under CI.
. "${TEXFORGE_SOURCE_DIR:?}/tests/e2e/lib/browser.sh"
"$TEXFORGE" render --help 2>/dev/null | grep -q -- --frames || { echo "SKIP: texforge render --frames not built"; exit 77; }
"$TEXFORGE" convert "$src/data/spot/spot.obj" -o "$tmp/ref.glb" -q || { echo "FAIL: convert spot"; exit 1; }
"$TEXFORGE" optimize "$tmp/ref.glb" -o "$tmp/meshopt.glb" -q && "$TEXFORGE" optimize "$tmp/ref.glb" -o "$tmp/draco.glb" --geometry draco -q ||
  { echo "FAIL: texforge optimize"; exit 1; }
"$TEXFORGE" render "$tmp/ref.glb" --turntable 4 --elevation 15 --size 320x240 --background 0,0,0 --frames "$tmp/tt" -q ||
  { echo "FAIL: texforge render --frames"; exit 1; }
fail=0
"$TEXFORGE" view "$tmp/draco.glb" --export "$tmp/embed_draco" --embed --embed-size 320x240 -q &&
  "$TEXFORGE" view "$tmp/draco.glb" --export "$tmp/view_draco" -q &&
  "$TEXFORGE" view "$tmp/meshopt.glb" --export "$tmp/embed_meshopt" --embed --embed-size 320x240 -q || { echo "FAIL: view --export"; exit 1; }
for f in draco/draco_wasm_wrapper.js draco/draco_decoder.wasm draco/draco_wasm_wrapper.js.js draco/draco_decoder.wasm.js; do
  [ -s "$tmp/embed_draco/$f" ] || { echo "FAIL: the Draco embed export lacks $f"; fail=1; }
done
cmp -s "$tmp/view_draco/draco/draco_decoder.wasm" "$src/node_modules/three/examples/jsm/libs/draco/gltf/draco_decoder.wasm" ||
  { echo "FAIL: view --export's draco/draco_decoder.wasm is not three's"; fail=1; }
[ ! -e "$tmp/embed_meshopt/draco" ] || { echo "FAIL: a meshopt export carries the Draco decoder"; fail=1; }
[ $fail -eq 0 ] && echo "ok   the Draco decoder is exported with a Draco GLB (and its .js copies for file://), not with a meshopt one"
cd "$src" && timeout 300 node "$src/tests/e2e/viewer_optimized.mjs" "$TEXFORGE" "$tmp" ${VIEWER_TEST_OUT:+--shots "$VIEWER_TEST_OUT"} || fail=1
exit $fail
