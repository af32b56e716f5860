#!/usr/bin/env bash
# texforge edit benchmark (run by hand): Spot split into 3 segments by a label file, unwrapped with
# --charts segments at 512 texels, an 8-square checker as the base texture; a checker pattern
# pasted into each segment (the flank first) (a) on its flattened surface (texforge's way) and (b) on its UVs
# (the naive way). For each: the pattern map's Jacobian on the mesh (cell aspect, size variation,
# orientation against world up, from `edit --report`), changed texels under other segments'
# UV triangles counted independently (bench/edit_leak.py), and rendered views
# (texforge render, 4 views each) for the eye, and checker cells found and measured on rendered
# views (bench/edit_render_cells.py). Results: bench/RESULTS.md.
#   bench/edit_checker.sh [BUILD_DIR] [OUT_DIR]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
build=${1:-$src/build}
out=${2:-/tmp/edit_bench}
tf="$build/texforge"
mkdir -p "$out"
spot="$src/data/spot/spot.obj"
python3 - "$spot" "$out/labels.txt" <<'PY'
import sys
v, f = [], []
for line in open(sys.argv[1]):
    if line.startswith("v "): v.append([float(x) for x in line.split()[1:4]])
    elif line.startswith("f "):
        ids = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
        for k in range(1, len(ids) - 1): f.append([ids[0], ids[k], ids[k + 1]])
with open(sys.argv[2], "w") as out:
    for t in f:
        c = [sum(v[i][k] for i in t) / 3 for k in range(3)]
        # 1 = the right flank (a disk), 2 = the head, 0 = the rest (body with holes, legs)
        flank = c[0] > 0.22 and -0.3 < c[1] < 0.4 and -0.5 < c[2] < 0.5
        out.write("%d\n" % (2 if c[1] > 0.4 else 1 if flank else 0))
PY
"$tf" unwrap "$spot" --labels "$out/labels.txt" --resolution 512 --checker 8 -o "$out/seg.obj" --report "$out/unwrap.json" -q
python3 -c "import json; d=json.load(open('$out/unwrap.json')); print('unwrap: charts', d['charts'])"
# A 64-pixel checker of 2 x 2 cells with a coloured corner, so rotation and mirroring show.
PYTHONPATH="$src/tests/e2e" python3 - "$out/pattern.png" <<'PY'
import sys
from pngio import write_png
px = []
for y in range(64):
    for x in range(64):
        on = ((x // 32) ^ (y // 32)) & 1
        px += [230, 60, 40] if on and y < 32 else ([250, 250, 250] if on else [30, 30, 90])
write_png(sys.argv[1], 64, 64, 3, px)
PY
for seg in "label 1" "label 2" "label 0"; do
for space in surface uv; do
  tag="${seg// /}_$space"
  /usr/bin/time -f "edit $seg $space: %e s, %M KB" "$tf" edit "$out/seg.obj" --segment "$seg" --image "$out/pattern.png" \
    --scale 0.12 --space "$space" -o "$out/edit_$tag.obj" --report "$out/edit_$tag.json" -q
  "$tf" edit "$out/seg.obj" --segment "$seg" --image "$out/pattern.png" --scale 0.12 --space "$space" -o "$out/edit_$tag.glb" -q
  python3 "$here/edit_leak.py" "$out/seg.obj" "$(ls "$out"/seg_tex*.png | head -1)" "$out/edit_${tag}_texture.png" "$seg"
  python3 -c "
import json; d = json.load(open('$out/edit_$tag.json')); p = d['pattern_map']
print('$seg $space: flattening %s (whole-segment aspect %.2f), charts %d, area %.3f, changed %d texels, aspect mean %.3f p95 %.3f max %.2f, size cv %.3f p95/p5 %.2f, orientation rms %.1f deg, seam jump %.3f tiles at %d vertices'
      % (d['flattening'], d['whole_segment_aspect'], d['charts'], d['area'], d['changed_texels'], p['aspect_mean'], p['aspect_p95'], p['aspect_max'], p['size_cv'], p['size_p95_over_p5'], p['orientation_rms_deg'], p['seam_jump_tiles'], p['seam_vertices']))"
  "$tf" render "$out/edit_$tag.glb" --turntable 4 --elevation 15 --size 256x256 --columns 4 -o "$out/render_$tag.png" -q
done
done
# docs/images/edit_viewer.png (needs node_modules/playwright-core and /usr/bin/chromium):
#   node bench/weather/viewer_shot.mjs "$tf" "$out/edit_label1_surface.glb" docs/images/edit_viewer.png studio 75
"$tf" render "$out/edit_label1_surface.glb" --view 60,15 --size 512x512 --samples 4 -o "$out/spot_edit_surface.png" -q
"$tf" render "$out/edit_label1_uv.glb" --view 60,15 --size 512x512 --samples 4 -o "$out/spot_edit_uv.png" -q
echo "renders: $out/render_*.png $out/spot_edit_surface.png $out/spot_edit_uv.png"
# Cells measured on rendered views (4 head-on-ish views per segment, un-projected through face-id
# renders): aspect, area CV and count per segment and space (bench/edit_render_cells.py).
/usr/bin/python3 "$here/edit_render_cells.py" "$tf" "$out"
# docs/images/edit_spot_flank.png: the flank, texforge's way and the naive way, and the layout.
for space in surface uv; do
  "$tf" render "$out/edit_label1_$space.glb" --view 90,10,0.8 --size 384x384 --samples 4 -o "$out/flank_$space.png" -q
done
"$tf" edit "$out/seg.obj" --segment "label 1" --image "$out/pattern.png" --scale 0.12 -o "$out/layout_run.glb" \
  --layout "$out/layout.png" --layout-size 384 -q
python3 "$here/weather/montage.py" "$out/edit_spot_flank.png" 384 "$out/flank_surface.png" "$out/flank_uv.png" "$out/layout.png"
echo "picture: $out/edit_spot_flank.png"
