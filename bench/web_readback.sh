#!/usr/bin/env bash
# texforge reading its own compressed GLBs back (issue 14), by hand, not CI: for each asset that
# bench/web_size.sh left in OUT_DIR/glb, `texforge render` (texforge's own rasterizer, 8 turntable
# views at 20° elevation, 256x256, unlit texture) of the texforge_web (meshopt) and texforge_draco
# GLBs against the uncompressed reference GLB's render: PSNR over the whole frame.
#   bench/web_readback.sh [BUILD_DIR] [OUT_DIR]     (run bench/web_size.sh with the same OUT_DIR first)
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$src/build}"
out="${2:-/tmp/texforge_web_bench}"
tf="$build/texforge"
py=/usr/bin/python3
rb="$out/readback"
mkdir -p "$rb"
echo "| asset | GLB | bytes | texforge render PSNR mean / min (dB) | info: triangles (ref) |"
echo "|---|---|---:|---|---|"
for ref in "$out"/glb/*_ref.glb; do
  name=$(basename "$ref" _ref.glb)
  rm -rf "$rb/$name"_*
  "$tf" render "$ref" --turntable 8 --elevation 20 --size 256x256 --frames "$rb/${name}_ref" -q >/dev/null
  reftri=$("$tf" info "$ref" --json | "$py" -c 'import json,sys; print(json.load(sys.stdin)["triangles"])')
  for tool in texforge_web texforge_draco; do
    f="$out/glb/${name}_${tool}.glb"
    [ -f "$f" ] || continue
    "$tf" render "$f" --turntable 8 --elevation 20 --size 256x256 --frames "$rb/${name}_${tool}" -q >/dev/null
    tri=$("$tf" info "$f" --json | "$py" -c 'import json,sys; print(json.load(sys.stdin)["triangles"])')
    p=$(PYTHONPATH="$src/tests/e2e" "$py" - "$rb/${name}_ref" "$rb/${name}_${tool}" <<'PY'
import glob, math, os, sys
from pngio import read_png
vals = []
for a in sorted(glob.glob(sys.argv[1] + "/images/*.png")):
    _, _, _, _, ra = read_png(a)
    _, _, _, _, rb = read_png(os.path.join(sys.argv[2], "images", os.path.basename(a)))
    se = n = 0
    for x, y in zip(ra, rb):
        for p, q in zip(x, y):
            se += (p - q) ** 2
            n += 1
    vals.append(99.0 if se == 0 else 10 * math.log10(255.0 ** 2 * n / se))
print("%.2f / %.2f" % (sum(vals) / len(vals), min(vals)))
PY
)
    echo "| $name | $tool | $(stat -c %s "$f") | $p | $tri ($reftri) |"
  done
done
