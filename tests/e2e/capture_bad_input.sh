#!/usr/bin/env bash
# texforge capture on bad input, made on the fly from 8 turntable frames of data/spot at 160x120
# (texforge render --frames): each case must give its one-line error (exit 1, no output file, no
# report) or its warning (exit 0) naming the views / cameras concerned, never a silent wrong model.
#   all-black / all-white photos          -> error "nothing segmented", the views named
#   one or two views                      -> error "at least 3"
#   camera 003 turned around              -> error "looks away", 003.png named, 180 degrees off axis
#   all cameras given one rotation        -> error "parallel"
#   the object fills the frame (close)    -> error "everything segmented"; fills_frame in the report
#   a little closer than framed           -> warning "fills the frame" / "leaves the frame" for the views
#   leaves the frame in 3 views (masks)   -> warning naming 000.png, 001.png, 007.png, and that the
#                                            hull's min-views rule may cut there; the model written
#   the same, segmented (light object on a light backdrop cut by the frame) -> error "disagree"
#   a good ring                           -> the unseen area in the report, the bottom warning, --fill
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
die() { echo "FAIL: $*"; fail=1; }
py=/usr/bin/python3
[ -x "$py" ] || py=python3
spot="$TEXFORGE_SOURCE_DIR/data/spot/spot.obj"
small=(--grid 40 --faces 600 --resolution 128 -q)

"$TEXFORGE" render "$spot" --turntable 8 --size 160x120 --frames "$tmp/f" -q || { echo "FAIL: render --frames"; exit 1; }
"$TEXFORGE" render "$spot" --turntable 8 --size 160x120 --view 0,20,0.7 --frames "$tmp/near" -q || die "render near"
"$TEXFORGE" render "$spot" --turntable 8 --size 160x120 --view 0,20,0.4 --frames "$tmp/nearer" -q || die "render nearer"
"$TEXFORGE" render "$spot" --turntable 8 --size 160x120 --view 0,20,0.35 --frames "$tmp/close" -q || die "render close"

# The bad scenes: solid photos, subsets of the cameras, a camera turned around, parallel cameras.
"$py" - "$tmp/f" "$TEXFORGE_SOURCE_DIR/tests/e2e" <<'PY' || die "making the scenes"
import copy, json, os, shutil, sys
sys.path.insert(0, sys.argv[2])
from pngio import write_png
src = sys.argv[1]
cams = json.load(open(f"{src}/cameras.json"))
imgs = cams["images"]
w, h = imgs[0]["width"], imgs[0]["height"]
def scene(name, images, solid=None):
    d = f"{src}/../{name}"
    os.makedirs(f"{d}/images", exist_ok=True)
    for im in images:
        if solid is None:
            shutil.copy(f"{src}/images/{im['name']}", f"{d}/images/{im['name']}")
        else:
            write_png(f"{d}/images/{im['name']}", w, h, 3, [solid] * (w * h * 3))
    c = dict(cams)
    c["images"] = images
    json.dump(c, open(f"{d}/cameras.json", "w"))
scene("black", imgs, 0)
scene("white", imgs, 255)
scene("two", imgs[:2])
scene("one", imgs[:1])
def flipped(im):  # turned 180 degrees about its image's vertical axis, the centre kept
    im = copy.deepcopy(im)
    f = (-1, 1, -1)
    im["R"] = [[f[i] * im["R"][i][j] for j in range(3)] for i in range(3)]
    im["t"] = [f[i] * im["t"][i] for i in range(3)]
    return im
scene("away", [flipped(im) if k == 3 else im for k, im in enumerate(imgs)])
R0 = imgs[0]["R"]
par = []
for im in imgs:  # every camera with camera 000's rotation, its centre kept
    c = [-sum(im["R"][j][i] * im["t"][j] for j in range(3)) for i in range(3)]
    im = copy.deepcopy(im)
    im["R"] = R0
    im["t"] = [-sum(R0[i][j] * c[j] for j in range(3)) for i in range(3)]
    par.append(im)
scene("parallel", par)
PY

# expect_error PATTERN SCENE ARGS...: exit 1, one line naming PATTERN, no model, no report.
expect_error() {
  local pattern=$1 scene=$2
  shift 2
  rm -f "$tmp/x.glb" "$tmp/x.json"
  "$TEXFORGE" capture --cameras "$tmp/$scene/cameras.json" --images "$tmp/$scene/images" -o "$tmp/x.glb" --report "$tmp/x.json" \
    "${small[@]}" "$@" 2>"$tmp/err" >/dev/null
  local rc=$?
  [ $rc = 1 ] || die "$scene $*: exit $rc, want 1"
  [ "$(wc -l <"$tmp/err")" = 1 ] || die "$scene $*: not one line: $(cat "$tmp/err")"
  grep -q -- "$pattern" "$tmp/err" || die "$scene $*: message '$(head -1 "$tmp/err")' lacks '$pattern'"
  [ ! -e "$tmp/x.glb" ] && [ ! -e "$tmp/x.json" ] || die "$scene $*: left output behind"
  echo "$scene: $(cat "$tmp/err")"
}
# expect_warning PATTERN SCENE ARGS...: exit 0, a model, a warning line with PATTERN.
expect_warning() {
  local pattern=$1 scene=$2
  shift 2
  rm -f "$tmp/x.glb" "$tmp/x.json"
  "$TEXFORGE" capture --cameras "$tmp/$scene/cameras.json" --images "$tmp/$scene/images" -o "$tmp/x.glb" --report "$tmp/x.json" \
    "${small[@]}" "$@" 2>"$tmp/err" >/dev/null
  local rc=$?
  [ $rc = 0 ] || die "$scene $*: exit $rc, want 0: $(cat "$tmp/err")"
  [ -s "$tmp/x.glb" ] || die "$scene $*: no model"
  grep -q -- "warning: .*$pattern" "$tmp/err" || die "$scene $*: no warning with '$pattern' in: $(cat "$tmp/err")"
  echo "$scene: $(grep -- "$pattern" "$tmp/err")"
}

expect_error "000.png, 001.png, 002.png, 003.png, 004.png, 005.png, 006.png, 007.png: nothing segmented" black
expect_error "nothing segmented.*all-black or all-white" white
expect_error "2 views: a visual hull needs at least 3" two
expect_error "1 view: a visual hull needs at least 3" one
expect_error "camera 003.png looks away.*180 degrees off axis" away
expect_error "optical axes are parallel" parallel
expect_error "004.png: everything segmented as object" close --masks "$tmp/close/masks"
# The same scene with the checks as warnings: fills_frame is an error there too (6 of 8 views).
"$TEXFORGE" capture --cameras "$tmp/close/cameras.json" --images "$tmp/close/images" --masks "$tmp/close/masks" -o "$tmp/c.glb" \
  --report "$tmp/c.json" --no-checks "${small[@]}" 2>/dev/null || die "close --no-checks"
"$py" - "$tmp/c.json" <<'PY' || die "close --no-checks report"
import json, sys
r = json.load(open(sys.argv[1]))
c = {x["code"]: x for x in r["checks"]}
ok = "fills_frame" in c and c["fills_frame"]["level"] == "error" and len(c["fills_frame"]["views"]) == 6 \
     and c["full_silhouette"]["views"][0].endswith("004.png") and any("fills the frame" in w for w in r["warnings"])
if not ok: print("FAIL:", json.dumps(r["checks"])[:600])
sys.exit(0 if ok else 1)
PY
expect_warning "002.png, 006.png: the object fills the frame" nearer --masks "$tmp/nearer/masks"
expect_warning "000.png, 001.png, 007.png: the object leaves the frame" near --masks "$tmp/near/masks"
grep -q "warning: the object leaves 3 of 8 frames: .*min-views rule (6 views; --min-views 5 keeps it)" "$tmp/err" \
  || die "no min-views warning: $(cat "$tmp/err")"
"$py" - "$tmp/x.json" <<'PY' || die "leaving the frame: report"
import json, sys
r = json.load(open(sys.argv[1]))
# the silhouettes agree with the hull in every view: the frames did not cut it
ok = r["closed_manifold"] and all(s["hull_coverage"] > 0.95 for s in r["silhouettes"]) \
     and [c["code"] for c in r["checks"]] == ["leaves_frame"]
if not ok: print("FAIL:", json.dumps(r["silhouettes"])[:400], json.dumps(r["checks"])[:400])
sys.exit(0 if ok else 1)
PY
expect_error "the silhouettes disagree: the hull covers only .*000.png" near

# A good ring: the bottom no photo sees is reported and warned about; --fill choices.
"$TEXFORGE" capture --cameras "$tmp/f/cameras.json" --images "$tmp/f/images" --masks "$tmp/f/masks" -o "$tmp/g.glb" \
  --report "$tmp/g.json" "${small[@]}" 2>"$tmp/err" || die "good ring"
grep -q "warning: .*% of the surface area no photo sees (.*bottom .*never looks from below.*nearest seen colour" "$tmp/err" \
  || die "no bottom warning: $(cat "$tmp/err")"
echo "good ring: $(cat "$tmp/err")"
"$py" - "$tmp/g.json" <<'PY' || die "good ring: report"
import json, sys
r = json.load(open(sys.argv[1]))
u = r["unseen"]
ok = r["checks"] == [] and u["fill"] == "nearest" and 0.05 < u["area_fraction"] < 0.4 and u["bottom"] > u["top"] + u["side"] \
     and abs(u["bottom"] + u["top"] + u["side"] - u["area_fraction"]) < 1e-9 and u["faces"] == r["texture"]["faces_unseen"] \
     and abs(u["up"][1] - 1) < 1e-6
if not ok: print("FAIL:", json.dumps(u))
sys.exit(0 if ok else 1)
PY
"$TEXFORGE" capture --cameras "$tmp/f/cameras.json" --images "$tmp/f/images" --masks "$tmp/f/masks" -o "$tmp/g2.glb" \
  --fill-color 200,170,150 --unseen-warning 0.9 --json "${small[@]}" 2>"$tmp/err" \
  | "$py" -c "import json,sys; r=json.load(sys.stdin); sys.exit(0 if r['unseen']['fill'] == 'color' else 1)" || die "--fill-color"
! grep -q "no photo sees" "$tmp/err" || die "--unseen-warning 0.9 still warned"
rm -f "$tmp/x.glb"
"$TEXFORGE" capture --cameras "$tmp/f/cameras.json" --images "$tmp/f/images" -o "$tmp/x.glb" --fill color -q 2>"$tmp/err"
[ $? = 2 ] && grep -q -- "--fill: color needs --fill-color" "$tmp/err" && [ ! -e "$tmp/x.glb" ] || die "--fill color without a colour"
exit $fail
