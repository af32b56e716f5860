#!/usr/bin/env bash
# texforge texture end to end on ../shared/data/mvtex/spot_C_sparse (8 calibrated photos + masks):
# the same scene through its three camera files (scene.json, COLMAP sparse/0, Middlebury par.txt)
# gives the same texture; the report; bad input (corrupt / missing photo, NaN in a camera file,
# no face visible): a one-line error naming the file, exit 1, no output left behind.
# Skips (77) without the shared data.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
shared="${TEXFORGE_SHARED_DATA:-$TEXFORGE_SOURCE_DIR/../shared/data}"
scene="$shared/mvtex/spot_C_sparse"
[ -f "$scene/scene.json" ] || { echo "SKIP: $scene not present"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
die() { echo "FAIL: $*"; fail=1; }
py=/usr/bin/python3
[ -x "$py" ] || py=python3

run() { "$TEXFORGE" texture "$scene/mesh.obj" --masks "$scene/masks" --resolution 256 -q "$@"; }
run --cameras "$scene/scene.json" -o "$tmp/json/t.obj" --report "$tmp/r.json" || die "texture (scene.json)"
run --cameras "$scene/sparse/0" -o "$tmp/colmap/t.obj" || die "texture (COLMAP)"
run --cameras "$scene/par.txt" --middlebury-half-pixel -o "$tmp/par/t.obj" || die "texture (par.txt)"
run --cameras "$scene/scene.json" -o "$tmp/t.glb" --selection angle || die "texture (GLB, angle rule)"
for d in json colmap par; do
  [ -s "$tmp/$d/t.obj" ] && [ -s "$tmp/$d/t.mtl" ] && [ -s "$tmp/$d/t_texture.png" ] || die "$d: OBJ+MTL+PNG missing"
done
grep -q "^map_Kd t_texture.png" "$tmp/json/t.mtl" || die "MTL does not reference the texture"
cmp -s "$tmp/json/t_texture.png" "$tmp/colmap/t_texture.png" || die "COLMAP cameras give a different texture than scene.json"
cmp -s "$tmp/json/t_texture.png" "$tmp/par/t_texture.png" || die "par.txt cameras give a different texture than scene.json"
"$TEXFORGE" info "$tmp/t.glb" | grep -q "texture (embedded" || die "GLB without its texture"
"$py" - "$tmp/r.json" <<'PY' || fail=1
import json, sys
r = json.load(open(sys.argv[1]))
ok = r["views"] == 8 and r["faces"] == 5856 and r["faces_unseen"] < r["faces"] * 0.1 \
     and r["energy"]["final"] <= r["energy"]["initial"] and sum(r["faces_per_view"]) + r["faces_unseen"] == r["faces"]
if not ok: print("FAIL: report", json.dumps(r)[:400])
sys.exit(0 if ok else 1)
PY

# Single-photo mode: landmarks = 10 mesh vertices projected by train_000's true camera.
"$py" - "$scene" "$tmp/lm.json" "$tmp/lm2.json" "$tmp/lm_bad.json" <<'PY'
import json, sys
scene, out, two, bad = sys.argv[1:5]
j = json.load(open(f"{scene}/scene.json"))
cam = j["images"][0]
V = [list(map(float, l.split()[1:4])) for l in open(f"{scene}/mesh.obj") if l.startswith("v ")]
K, R, t = cam["K"], cam["R"], cam["t"]
lms = []
for i in range(0, len(V), max(1, len(V) // 40)):
    X = V[i]
    c = [sum(R[r][k] * X[k] for k in range(3)) + t[r] for r in range(3)]
    u = K[0][0] * c[0] / c[2] + K[0][2]; v = K[1][1] * c[1] / c[2] + K[1][2]
    if c[2] > 0 and 0 < u < j["width"] and 0 < v < j["height"]:
        lms.append({"vertex": i, "pixel": [u, v]})
    if len(lms) == 10: break
json.dump({"landmarks": lms}, open(out, "w"))
json.dump({"landmarks": lms[:2]}, open(two, "w"))
json.dump({"landmarks": lms[:3] + [{"vertex": 10**7, "pixel": [1, 1]}]}, open(bad, "w"))
PY
"$TEXFORGE" texture "$scene/mesh.obj" --image "$scene/images/train_000.jpg" --landmarks "$tmp/lm.json" \
  --resolution 256 -o "$tmp/single/t.obj" --json -q > "$tmp/single.json" || die "single-photo mode"
"$py" -c "import json,sys; r=json.load(open('$tmp/single.json')); sys.exit(0 if r['landmark_camera']=='perspective' and r['landmark_rms_px'] < 0.5 and r['views']==1 else 1)" \
  || die "single-photo fit: $(cat "$tmp/single.json" | head -c 600)"
[ -s "$tmp/single/t_texture.png" ] || die "single-photo texture missing"

# Bad input.
expect_error() {  # expect_error [-2] PATTERN OUTPUT ARGS...: exit 1 (bad data), or 2 with -2 (bad option)
  local want=1
  if [ "$1" = -2 ]; then want=2; shift; fi
  local pattern=$1 out=$2; shift 2
  "$TEXFORGE" texture "$@" -o "$out" -q > "$tmp/stdout" 2> "$tmp/stderr"
  local rc=$?
  [ $rc -eq $want ] || die "texture $* exited $rc (expected $want)"
  head -n 1 "$tmp/stderr" | grep -q -- "$pattern" || die "texture $*: error should mention '$pattern': $(cat "$tmp/stderr")"
  [ $want -eq 2 ] || [ "$(wc -l < "$tmp/stderr")" -eq 1 ] || die "texture $*: expected a one-line error: $(cat "$tmp/stderr")"
  [ ! -e "$out" ] || die "texture $*: left $out behind"
}
mkdir -p "$tmp/bad/images"
cp "$scene/images/"*.jpg "$tmp/bad/images/"
cp "$scene/scene.json" "$tmp/bad/"
head -c 2000 "$scene/images/train_003.jpg" > "$tmp/bad/images/train_003.jpg"  # truncated JPEG
expect_error "train_003.jpg" "$tmp/e1.obj" "$scene/mesh.obj" --cameras "$tmp/bad/scene.json"
rm "$tmp/bad/images/train_003.jpg"
expect_error "train_003" "$tmp/e2.obj" "$scene/mesh.obj" --cameras "$tmp/bad/scene.json"
cp "$scene/images/train_003.jpg" "$tmp/bad/images/"
cp -r "$scene/images" "$tmp/par_images"
sed '3s/^\(train_001.jpg\) [^ ]*/\1 nan/' "$scene/par.txt" > "$tmp/bad/par.txt"
expect_error "par.txt" "$tmp/e3.obj" "$scene/mesh.obj" --cameras "$tmp/bad/par.txt" --images "$scene/images" --middlebury-half-pixel
"$py" - "$scene/scene.json" "$tmp/bad/away.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
for im in j["images"]:
    im["image"] = sys.argv[1].rsplit("/", 1)[0] + "/" + im["image"]
    im["t"] = [0.0, 0.0, -50.0]   # the mesh behind every camera
    im.pop("mask", None)
json.dump(j, open(sys.argv[2], "w"))
PY
expect_error "no face is visible" "$tmp/e4.obj" "$scene/mesh.obj" --cameras "$tmp/bad/away.json"
expect_error -2 "\.obj, \.glb or \.gltf" "$tmp/e5.ply" "$scene/mesh.obj" --cameras "$scene/scene.json"
expect_error "at least 3" "$tmp/e6.obj" "$scene/mesh.obj" --image "$scene/images/train_000.jpg" --landmarks "$tmp/lm2.json"
expect_error "lm_bad.json: landmarks\[3\]: vertex must be an index below" "$tmp/e7.obj" "$scene/mesh.obj" \
  --image "$scene/images/train_000.jpg" --landmarks "$tmp/lm_bad.json"
exit $fail
