#!/usr/bin/env bash
# texforge capture --carve (photo-consistency carving of the hull, capture/carve.cpp) end to end on
# 12 turntable frames of the bundled data/spot at small sizes: the refined model is a closed
# two-manifold GLB, the report's "refine" block is filled in (and no larger than the hull),
# --carve none reports nothing carved, and an unknown mode is a usage error (exit 2, no output).
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
die() { echo "FAIL: $*"; fail=1; }
py=/usr/bin/python3
[ -x "$py" ] || py=python3

"$TEXFORGE" render "$TEXFORGE_SOURCE_DIR/data/spot/spot.obj" --turntable 12 --frames "$tmp/f" --size 256x256 -q \
  || { echo "FAIL: render --frames"; exit 1; }
small=(--cameras "$tmp/f/cameras.json" --images "$tmp/f/images" --masks "$tmp/f/masks" --grid 48 --faces 800 --resolution 128 -q)
"$TEXFORGE" capture "${small[@]}" --carve fast -o "$tmp/fast.glb" --report "$tmp/fast.json" || die "capture --carve fast"
"$TEXFORGE" capture "${small[@]}" -o "$tmp/none.glb" --report "$tmp/none.json" || die "capture (default: no refinement)"
"$py" - "$tmp/fast.json" "$tmp/none.json" <<'PY' || fail=1
import json, sys
f, n = (json.load(open(p)) for p in sys.argv[1:3])
rf, rn = f["refine"], n["refine"]
ok = f["closed_manifold"] and rf["mode"] == "fast" and rf["iterations"] >= 1 and rf["inside_before"] > 0 \
     and rf["inside_after"] == rf["inside_before"] - rf["carved"] and rf["volume_after"] <= rf["volume_before"] \
     and rf["seconds"] > 0 and rf["noise"] >= 1 and rn["mode"] == "none" and rn["carved"] == 0 and rn["iterations"] == 0 \
     and f["hull"]["volume"] <= n["hull"]["volume"] * (1 + 1e-9)
if not ok: print("FAIL: refine report", json.dumps(rf), json.dumps(rn), f["hull"]["volume"], n["hull"]["volume"])
sys.exit(0 if ok else 1)
PY
"$TEXFORGE" capture "${small[@]}" --carve best -o "$tmp/x.glb" 2>"$tmp/err"
[ $? = 2 ] || die "--carve best: want exit 2"
grep -q -- "--carve" "$tmp/err" || die "--carve best: message '$(head -1 "$tmp/err")'"
[ ! -e "$tmp/x.glb" ] || die "--carve best left its output"
"$TEXFORGE" capture --help | grep -q -- "--carve" || die "capture --help lacks --carve"
exit $fail
