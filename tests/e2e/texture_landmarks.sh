#!/usr/bin/env bash
# texforge texture --image --landmarks on the bundled Spot: a photo rendered by texforge from a
# known camera, landmarks = vertices projected through it. The fitted camera (report and
# --save-camera file) lands near the true one; 3 landmarks warn that the fit is exact and get no
# leave-one-out error, 8 get one; a mirrored set (two pixels swapped), a pixel outside the photo, a
# vertex listed twice and a 1x1 photo are one-line errors with exit 1 and no output. --refine,
# --fill-color and --vertex-colors change the mesh, the unseen texels and the output as they say,
# and the report gives the unseen area; a bad --fill-color is a one-line error.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
src="$TEXFORGE_SOURCE_DIR"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
die() { echo "FAIL: $*"; fail=1; }
py=/usr/bin/python3
[ -x "$py" ] || py=python3
spot="$src/data/spot/spot.obj"

"$TEXFORGE" render "$spot" --turntable 4 --frames "$tmp/frames" --size 320x320 -q || { echo "FAIL: render frames"; exit 1; }
"$py" - "$tmp" "$spot" "$src/tests/e2e" <<'PY' || { echo "FAIL: landmark files"; exit 1; }
import json, math, sys
sys.path.insert(0, sys.argv[3])
from pngio import write_png
tmp, spot = sys.argv[1], sys.argv[2]
cams = json.load(open(tmp + "/frames/cameras.json"))
im = cams["images"][0]
K, R, t = im["K"], im["R"], im["t"]
K = [K[i * 3:i * 3 + 3] for i in range(3)] if len(K) == 9 else K
R = [R[i * 3:i * 3 + 3] for i in range(3)] if len(R) == 9 else R
W, H = im.get("width", cams.get("width")), im.get("height", cams.get("height"))
V = [list(map(float, l.split()[1:4])) for l in open(spot) if l.startswith("v ")]
def proj(X):
    c = [sum(R[r][k] * X[k] for k in range(3)) + t[r] for r in range(3)]
    return [K[0][0] * c[0] / c[2] + K[0][2], K[1][1] * c[1] / c[2] + K[1][2]], c[2]
# Vertices facing the camera (normal towards it, as a user clicks what they see), inside the photo.
F = [[int(x.split("/")[0]) - 1 for x in l.split()[1:4]] for l in open(spot) if l.startswith("f ")]
N = [[0.0, 0.0, 0.0] for _ in V]
for a, b, c in F:
    u = [V[b][k] - V[a][k] for k in range(3)]; w = [V[c][k] - V[a][k] for k in range(3)]
    n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]]
    for v in (a, b, c):
        for k in range(3): N[v][k] += n[k]
C = [-sum(R[k][r] * t[k] for k in range(3)) for r in range(3)]
def facing(i):
    d = [C[k] - V[i][k] for k in range(3)]
    return sum(N[i][k] * d[k] for k in range(3)) / (math.hypot(*N[i]) * math.hypot(*d) + 1e-30)
picked = []
for i in range(0, len(V), 29):
    p, z = proj(V[i])
    if z > 0 and 10 < p[0] < W - 10 and 10 < p[1] < H - 10 and facing(i) > 0.5:
        picked.append({"vertex": i, "pixel": p})
json.dump({"landmarks": picked[:8]}, open(tmp + "/lm8.json", "w"))
# Three on a part that faces the camera head on, well spread in the photo (as eyes and nose are
# on a face): the largest triangle among the landmarks whose normal is within 30 degrees of the view.
import itertools
def area(a, b, c):
    return abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) / 2
frontal = [x for x in picked if facing(x["vertex"]) > 0.87][:20]
three = list(max(itertools.combinations(frontal, 3), key=lambda t: area(*(x["pixel"] for x in t))))
json.dump({"landmarks": three}, open(tmp + "/lm3.json", "w"))
sw = json.loads(json.dumps(three)); sw[0]["pixel"], sw[1]["pixel"] = sw[1]["pixel"], sw[0]["pixel"]
json.dump({"landmarks": sw}, open(tmp + "/lm3_swapped.json", "w"))
# Other swaps that are no reflection: the fit sees a landmark through the surface (3 points), or
# disagrees with the landmarks by far more than a click (8 points).
sw = json.loads(json.dumps(three)); sw[1]["pixel"], sw[2]["pixel"] = sw[2]["pixel"], sw[1]["pixel"]
json.dump({"landmarks": sw}, open(tmp + "/lm3_swapped12.json", "w"))
sw = json.loads(json.dumps(picked[:8])); sw[1]["pixel"], sw[4]["pixel"] = sw[4]["pixel"], sw[1]["pixel"]
json.dump({"landmarks": sw}, open(tmp + "/lm8_swapped.json", "w"))
far = json.loads(json.dumps(three)); far[2]["pixel"] = [9000, 5]
json.dump({"landmarks": far}, open(tmp + "/lm_far.json", "w"))
json.dump({"landmarks": three + [{"vertex": three[1]["vertex"], "pixel": [20, 20]}]}, open(tmp + "/lm_twice.json", "w"))
write_png(tmp + "/tiny.png", 1, 1, 3, [200, 100, 50])
json.dump({"centre": C}, open(tmp + "/truth.json", "w"))
PY
photo="$tmp/frames/images/000.png"
[ -f "$photo" ] || photo=$(ls "$tmp/frames/images/"* | head -n 1)

# 8 landmarks: auto picks perspective or orthographic; either way a leave-one-out error, the camera
# in the report and in the saved file, its centre near the true one.
"$TEXFORGE" texture "$spot" --image "$photo" --landmarks "$tmp/lm8.json" --resolution 128 -o "$tmp/t8.glb" \
  --save-camera "$tmp/cam8.json" --json -q > "$tmp/r8.json" 2> "$tmp/e8.txt" || die "texture with 8 landmarks: $(cat "$tmp/e8.txt")"
"$TEXFORGE" texture "$spot" --image "$photo" --landmarks "$tmp/lm3.json" --landmark-model orthographic --resolution 128 \
  -o "$tmp/t3.glb" --json > "$tmp/r3.json" 2> "$tmp/e3.txt" || die "texture with 3 landmarks: $(cat "$tmp/e3.txt")"
grep -q "fit the orthographic camera exactly" "$tmp/e3.txt" || die "3 landmarks: no exact-fit warning: $(cat "$tmp/e3.txt")"
"$py" - "$tmp" <<'PY' || fail=1
import json, math, sys
tmp = sys.argv[1]
ok = True
def check(c, what):
    global ok
    if not c: print("FAIL:", what); ok = False
r8, r3 = json.load(open(tmp + "/r8.json")), json.load(open(tmp + "/r3.json"))
check(isinstance(r8["landmark_loo_rms_px"], float) and r8["landmark_loo_rms_px"] < 5, "8 landmarks: leave-one-out %s" % r8["landmark_loo_rms_px"])
check(len(r8["landmark_residuals_px"]) == 8, "8 residuals")
check(r8["landmark_facing"] > 0.3, "8 landmarks seen from the front: facing %s" % r8["landmark_facing"])
check(r3["landmark_loo_rms_px"] is None, "3 landmarks: no leave-one-out")
check(r3["landmark_facing"] > 0, "3 landmarks seen from the front")
truth = json.load(open(tmp + "/truth.json"))["centre"]
c = r8["camera"]["centre"]
if r8["landmark_camera"] == "perspective":
    d = math.dist(c, truth) / math.hypot(*truth)
    check(d < 0.05, "perspective camera centre %s vs true %s (%.3f)" % (c, truth, d))
saved = json.load(open(tmp + "/cam8.json"))
check(len(saved["images"]) == 1 and abs(saved["images"][0]["t"][2] - r8["camera"]["t"][2]) < 1e-9 * max(1, abs(r8["camera"]["t"][2])),
      "the saved camera is the reported one")
sys.exit(0 if ok else 1)
PY
# The saved camera renders the mesh onto the photo: texforge render reads it back.
"$TEXFORGE" render "$spot" --cameras "$tmp/cam8.json" -o "$tmp/back.png" -q || die "render --cameras of the saved camera"

expect_error() {  # expect_error [-2] PATTERN OUTPUT ARGS...: exit 1 (bad data), or 2 with -2 (bad option)
  local want=1
  if [ "$1" = -2 ]; then want=2; shift; fi
  local pattern=$1 out=$2; shift 2
  "$TEXFORGE" texture "$spot" "$@" --resolution 64 -o "$out" -q > /dev/null 2> "$tmp/stderr"
  local rc=$?
  [ $rc -eq $want ] || die "texture $* exited $rc (expected $want)"
  head -n 1 "$tmp/stderr" | grep -q -- "$pattern" || die "texture $*: error should mention '$pattern': $(cat "$tmp/stderr")"
  [ $want -eq 2 ] || [ "$(wc -l < "$tmp/stderr")" -eq 1 ] || die "texture $*: expected a one-line error: $(cat "$tmp/stderr")"
  [ ! -e "$out" ] || die "texture $*: left $out behind"
}
expect_error "lm3_swapped.json: landmarks: the fitted camera sees the surface from behind" "$tmp/x1.glb" \
  --image "$photo" --landmarks "$tmp/lm3_swapped.json"
expect_error "lm3_swapped12.json: the fitted camera sees landmark 0 through the surface" "$tmp/x6.glb" \
  --image "$photo" --landmarks "$tmp/lm3_swapped12.json"
"$TEXFORGE" texture "$spot" --image "$photo" --landmarks "$tmp/lm8_swapped.json" --resolution 64 -o "$tmp/swapped8.glb" -q \
  2> "$tmp/stderr" || die "8 landmarks with a swapped pair should still texture: $(cat "$tmp/stderr")"
grep -q "lm8_swapped.json: the landmarks disagree with the fitted camera by .* px RMS" "$tmp/stderr" ||
  die "a swapped pair among 8 landmarks should be a warning: $(cat "$tmp/stderr")"
expect_error "lm_far.json: landmarks\[2\]: pixel (9000, 5) is outside the 320x320 photo" "$tmp/x2.glb" \
  --image "$photo" --landmarks "$tmp/lm_far.json"
expect_error "are on the same 3D point" "$tmp/x3.glb" --image "$photo" --landmarks "$tmp/lm_twice.json"
expect_error "tiny.png: the photo is 1x1" "$tmp/x4.glb" --image "$tmp/tiny.png" --landmarks "$tmp/lm3.json"
"$TEXFORGE" texture "$spot" --cameras "$tmp/frames/cameras.json" --save-camera "$tmp/c.json" -o "$tmp/x5.glb" 2>/dev/null
[ $? -eq 2 ] || die "--save-camera without --image must be a usage error (exit 2)"

# --refine splits the faces the photo sees into <= 4 photo pixels each; --fill-color paints the
# faces it does not see; the report gives the refinement and the unseen area; --vertex-colors
# writes colours per vertex and no texture.
"$TEXFORGE" texture "$spot" --image "$photo" --landmarks "$tmp/lm8.json" --resolution 128 --refine --refine-pixels 4 \
  --fill-color 200,150,100 -o "$tmp/ref.obj" --json -q > "$tmp/rr.json" 2> "$tmp/er.txt" || die "--refine: $(cat "$tmp/er.txt")"
"$TEXFORGE" texture "$spot" --image "$photo" --landmarks "$tmp/lm8.json" --resolution 128 --vertex-colors \
  -o "$tmp/vc.obj" --json -q > "$tmp/rv.json" 2> "$tmp/ev.txt" || die "--vertex-colors: $(cat "$tmp/ev.txt")"
"$py" - "$tmp" "$src/tests/e2e" <<'PY' || fail=1
import json, sys
sys.path.insert(0, sys.argv[2])
from pngio import read_png
tmp = sys.argv[1]
ok = True
def check(c, what):
    global ok
    if not c: print("FAIL:", what); ok = False
r8, rr, rv = (json.load(open(tmp + f)) for f in ("/r8.json", "/rr.json", "/rv.json"))
ref = rr["refine"]
check(ref is not None and ref["faces_before"] == r8["faces"] and ref["faces_after"] > 1.3 * ref["faces_before"],
      "--refine adds faces: %s (plain %s)" % (ref, r8["faces"]))
check(rr["faces"] == ref["faces_after"], "the textured mesh is the refined one")
check(ref["passes"] >= 1 and ref["still_large"] == 0, "--refine reached its bound: %s" % ref)
check(r8["refine"] is None, "no --refine: refine is null")
# Spot from one side: the far side and the grazing rim are unseen, the near side seen.
for r in (r8, rr):
    check(0.3 < r["area_unseen_fraction"] < 0.9, "unseen area %s" % r["area_unseen_fraction"])
    check(0.2 < r["texels_unseen_fraction"] < 0.95, "unseen texels %s" % r["texels_unseen_fraction"])
check(r8["fill"] == "nearest" and rr["fill"] == "color", "fill modes %s %s" % (r8["fill"], rr["fill"]))
w, h, depth, ch, rows = read_png(tmp + "/ref_texture.png")
fill = sum(1 for y in range(h) for x in range(w) if tuple(rows[y][x * ch:x * ch + 3]) == (200, 150, 100))
check(fill > 0.1 * w * h, "the fill colour covers the unseen texels: %d of %d" % (fill, w * h))
obj = open(tmp + "/vc.obj").read().splitlines()
v = [l.split() for l in obj if l.startswith("v ")]
check(len(v) > 0 and all(len(x) == 7 for x in v), "--vertex-colors: every vertex has a colour")
cols = set(tuple(x[4:7]) for x in v)
check(len(cols) > 50, "--vertex-colors: %d distinct colours" % len(cols))
import glob
check(not glob.glob(tmp + "/vc*.png"), "--vertex-colors writes no texture")
check(rv["vertex_colors"] is True, "report says vertex_colors")
sys.exit(0 if ok else 1)
PY
expect_error -2 "fill-color: expected R,G,B" "$tmp/x6.glb" --image "$photo" --landmarks "$tmp/lm3.json" --fill-color 300,0,0
expect_error -2 "fill: color needs --fill-color" "$tmp/x7.glb" --image "$photo" --landmarks "$tmp/lm3.json" --fill color
[ $fail -eq 0 ] && echo "texture_landmarks: ok"
exit $fail
