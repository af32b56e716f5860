#!/usr/bin/env bash
# texforge edit on the bundled Spot split into 3 segments by a label file (unwrap --charts
# segments, 128-texel atlas, a ramp texture attached through an MTL): a checker painted into one
# segment; an independent Python check that no texel under another segment's UV triangles
# changed and that the changes stay within the segment's triangles + gutter; the Khronos
# validator on the edited GLB; the OBJ output; bad input (one-line errors, no output left).
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
src="$TEXFORGE_SOURCE_DIR"
spot="$src/data/spot/spot.obj"
export PYTHONPATH="$src/tests/e2e"

# Labels by face centroid: 1 = the right flank, 2 = the head, 0 = the rest.
python3 - "$spot" "$tmp/labels.txt" <<'PY'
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
        flank = c[0] > 0.22 and -0.3 < c[1] < 0.4 and -0.5 < c[2] < 0.5
        out.write("%d\n" % (2 if c[1] > 0.4 else 1 if flank else 0))
PY
"$TEXFORGE" unwrap "$spot" --labels "$tmp/labels.txt" --resolution 128 --padding 2 -o "$tmp/seg.obj" -q 2>"$tmp/err" \
  || { echo "FAIL: unwrap: $(cat "$tmp/err")"; exit 1; }
# A 128 x 128 ramp texture on one material used by every group.
python3 - "$tmp" <<'PY'
import sys
from pngio import write_png
d = sys.argv[1]
px = []
for y in range(128):
    for x in range(128): px += [40 + x, 40 + y, 150]
write_png(d + "/base.png", 128, 128, 3, px)
open(d + "/model.mtl", "w").write("newmtl paint\nKd 1 1 1\nmap_Kd base.png\n")
lines = [l for l in open(d + "/seg.obj") if not l.startswith(("mtllib", "usemtl"))]
out = ["mtllib model.mtl\n"]
for l in lines:
    out.append(l)
    if l.startswith("g "): out.append("usemtl paint\n")
if not any(l.startswith("g ") for l in lines): out.insert(1, "usemtl paint\n")
open(d + "/model.obj", "w").writelines(out)
PY
python3 - "$tmp" <<'PY'
import sys
from pngio import write_png
px = []
for y in range(32):
    for x in range(32): px += [255 if ((x // 16) ^ (y // 16)) & 1 else 0] * 3
write_png(sys.argv[1] + "/checker.png", 32, 32, 3, px)
PY
seg_name="label 1"
for g in "label 0" "label 1" "label 2"; do
  grep -qx "g $g" "$tmp/model.obj" || { echo "FAIL: no group '$g' in the unwrapped OBJ"; exit 1; }
done

if ! "$TEXFORGE" edit "$tmp/model.obj" --segment "$seg_name" --image "$tmp/checker.png" --scale 0.1 \
     -o "$tmp/edited.obj" --report "$tmp/r.json" --layout "$tmp/layout.png" --layout-size 256 -q 2>"$tmp/err"; then
  echo "FAIL: edit: $(cat "$tmp/err")"; exit 1
fi
[ -s "$tmp/layout.png" ] || { echo "FAIL: no layout picture"; fail=1; }
python3 - "$tmp" "$seg_name" <<'PY' || fail=1
import json, sys
from pngio import read_png
d, name = sys.argv[1], sys.argv[2]
r = json.load(open(d + "/r.json"))
assert r["segment_name"] == name and r["space"] == "surface", r
W, H, _, ch, a = read_png(d + "/base.png")
W2, H2, _, ch2, b = read_png(d + "/edited_texture.png")
assert (W, H) == (W2, H2) == (128, 128), (W2, H2)
changed = {(x, y) for y in range(H) for x in range(W) if a[y][3 * x:3 * x + 3] != b[y][ch2 * x:ch2 * x + 3]}
assert len(changed) == r["changed_texels"], (len(changed), r["changed_texels"])
assert len(changed) > 300, len(changed)
# The model's UV triangles by group, read independently of texforge.
vt, tris, group = [], [], None
for l in open(d + "/model.obj"):
    p = l.split()
    if not p: continue
    if p[0] == "vt": vt.append((float(p[1]), float(p[2])))
    elif p[0] == "g": group = " ".join(p[1:])
    elif p[0] == "f":
        ids = [int(t.split("/")[1]) - 1 for t in p[1:]]
        for k in range(1, len(ids) - 1): tris.append((group == name, [vt[ids[0]], vt[ids[k]], vt[ids[k + 1]]]))
def texels_inside(t):
    xs = [u * W for u, v in t]; ys = [(1 - v) * H for u, v in t]
    out = set()
    for y in range(max(0, int(min(ys)) - 1), min(H, int(max(ys)) + 2)):
        for x in range(max(0, int(min(xs)) - 1), min(W, int(max(xs)) + 2)):
            px, py = x + 0.5, y + 0.5
            s = [(xs[(i + 1) % 3] - xs[i]) * (py - ys[i]) - (ys[(i + 1) % 3] - ys[i]) * (px - xs[i]) for i in range(3)]
            if all(v >= 0 for v in s) or all(v <= 0 for v in s): out.add((x, y))
    return out
mine, others = set(), set()
for is_seg, t in tris: (mine if is_seg else others).update(texels_inside(t))
leak = changed & others
assert not leak, "%d changed texels under other segments, e.g. %s" % (len(leak), sorted(leak)[:5])
# Changes stay within the segment's triangles grown by the 8-texel gutter (+1 for border texels).
grown = {(x + dx, y + dy) for x, y in mine for dx in range(-9, 10) for dy in range(-9, 10)}
assert changed <= grown, sorted(changed - grown)[:5]
# And most of the segment's interior texels were painted (the checker is black and white).
assert len(changed & mine) > 0.5 * len(mine), (len(changed & mine), len(mine))
print("edit: %d texels changed, 0 under other segments (%d texels), segment %d texels" % (len(changed), len(others), len(mine)))
PY

# GLB output: the Khronos validator accepts it, and texforge reads it back with its segments.
"$TEXFORGE" edit "$tmp/model.obj" --segment 0 --image "$tmp/checker.png" --mode multiply --fit contain --rotate 30 \
  -o "$tmp/edited.glb" -q 2>"$tmp/err" || { echo "FAIL: edit -> glb: $(cat "$tmp/err")"; fail=1; }
if [ -d "$src/node_modules/gltf-validator" ] && command -v node >/dev/null; then
  node "$src/tests/e2e/gltf_validate.mjs" "$tmp/edited.glb" || fail=1
elif [ -n "${CI:-}" ]; then
  echo "FAIL: gltf-validator not installed (run npm ci)"; fail=1
fi
# The GLB in turn is editable (segments survive as primitives with extras.name).
"$TEXFORGE" edit "$tmp/edited.glb" --segment "$seg_name" --image "$tmp/checker.png" --mode overlay -o "$tmp/again.glb" -q \
  2>"$tmp/err" || { echo "FAIL: edit of the GLB: $(cat "$tmp/err")"; fail=1; }

# Bad input: one error line, exit 1 (2 for bad options), no output left.
check_error() {  # WHAT RC PATTERN -- command...
  local what=$1 want=$2 pattern=$3; shift 4
  rm -f "$tmp/bad.glb"
  "$@" >"$tmp/out" 2>"$tmp/err"; local rc=$?
  [ $rc -eq "$want" ] || { echo "FAIL: $what: exit $rc"; cat "$tmp/err"; fail=1; }
  [ "$(grep -c '^texforge: error: ' "$tmp/err")" -eq 1 ] && grep -qF -- "$pattern" "$tmp/err" \
    || { echo "FAIL: $what: $(cat "$tmp/err")"; fail=1; }
  [ ! -e "$tmp/bad.glb" ] || { echo "FAIL: $what left an output"; fail=1; }
}
E="$TEXFORGE edit"
check_error "unknown segment" 1 "texforge: error: $tmp/model.obj: no segment 'sole' (segments: 0 '" -- \
  $E "$tmp/model.obj" --segment sole --image "$tmp/checker.png" -o "$tmp/bad.glb"
check_error "segment index" 1 "no segment '7'" -- $E "$tmp/model.obj" --segment 7 --image "$tmp/checker.png" -o "$tmp/bad.glb"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\ng part\nf 1/1 2/2 3/3\n' >"$tmp/notex.obj"
check_error "no texture" 1 "texforge: error: $tmp/notex.obj: segment 'part' has no base colour texture" -- \
  $E "$tmp/notex.obj" --segment part --image "$tmp/checker.png" -o "$tmp/bad.glb"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$tmp/nouv.obj"
check_error "no uvs" 1 "texforge: error: $tmp/nouv.obj: mesh has no UVs" -- \
  $E "$tmp/nouv.obj" --segment 0 --image "$tmp/checker.png" -o "$tmp/bad.glb"
printf 'not a png' >"$tmp/broken.png"
check_error "bad pattern" 1 "texforge: error: --image: $tmp/broken.png" -- \
  $E "$tmp/model.obj" --segment 0 --image "$tmp/broken.png" -o "$tmp/bad.glb"
check_error "missing pattern" 1 "texforge: error: --image: " -- \
  $E "$tmp/model.obj" --segment 0 --image "$tmp/none.png" -o "$tmp/bad.glb"
check_error "bad offset" 2 "texforge: error: --offset: expected U,V (two numbers), got '1;2'" -- \
  $E "$tmp/model.obj" --segment 0 --image "$tmp/checker.png" --offset '1;2' -o "$tmp/bad.glb"
check_error "bad mode" 2 "--mode: magic not in {replace,multiply,overlay}" -- \
  $E "$tmp/model.obj" --segment 0 --image "$tmp/checker.png" --mode magic -o "$tmp/bad.glb"
check_error "negative scale" 2 "--scale" -- \
  $E "$tmp/model.obj" --segment 0 --image "$tmp/checker.png" --scale -2 -o "$tmp/bad.glb"
check_error "output type" 2 "unknown output extension (expected .glb .gltf or .obj)" -- \
  $E "$tmp/model.obj" --segment 0 --image "$tmp/checker.png" -o "$tmp/bad.ply"
exit $fail
