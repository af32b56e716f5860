#!/usr/bin/env bash
# The viewer on real photos: `texforge capture` of Middlebury's dinoSparseRing (../shared/data),
# then viewer_real.mjs checks that the model drawn by the viewer at each photographed camera
# covers the photo's silhouette (mean IoU >= 0.9). Skips (77) without the data, `texforge
# capture`, node + playwright-core or chromium.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
src="$TEXFORGE_SOURCE_DIR"
shared="${TEXFORGE_SHARED_DATA:-$src/../shared/data}"
cams="$shared/middlebury/dinoSparseRing/dinoSR_par.txt"
[ -f "$cams" ] || { echo "SKIP: $cams not found"; exit 77; }
"$TEXFORGE" --help 2>/dev/null | grep -qE "^ +capture " || { echo "SKIP: texforge capture not built"; exit 77; }
command -v node >/dev/null && [ -d "$src/node_modules/playwright-core" ] && [ -x "${CHROMIUM:-/usr/bin/chromium}" ] ||
  { echo "SKIP: node, playwright-core or chromium missing"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$TEXFORGE" capture --cameras "$cams" -o "$tmp/dino.glb" --resolution 1024 -q || { echo "FAIL: texforge capture"; exit 1; }
timeout 600 node "$src/tests/e2e/viewer_real.mjs" "$TEXFORGE" "$tmp/dino.glb" "$cams" 0.9 35
