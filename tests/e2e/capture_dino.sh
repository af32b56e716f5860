#!/usr/bin/env bash
# texforge capture on real photos: the Middlebury dinoSparseRing (16 views, dark background, no
# masks: texforge segments them). The model must be closed and two-manifold, and rendered from
# every input camera (texforge render --shading mask) its silhouette must match the photo's
# (texforge's segmentation, --save-masks): IoU >= 0.95 on average, >= 0.93 in every view
# (bench/capture.sh measures 0.976 mean, 0.942 min). Skips (77) without the shared data.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
shared="${TEXFORGE_SHARED_DATA:-$TEXFORGE_SOURCE_DIR/../shared/data}"
dino="$shared/middlebury/dinoSparseRing"
[ -f "$dino/dinoSR_par.txt" ] || { echo "SKIP: $dino not present"; exit 77; }
py=/usr/bin/python3
"$py" -c "import numpy" 2>/dev/null || { echo "SKIP: numpy not available"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$TEXFORGE" capture --cameras "$dino/dinoSR_par.txt" -o "$tmp/dino.glb" --resolution 512 --save-masks "$tmp/masks" \
  --report "$tmp/r.json" -q || { echo "FAIL: capture"; exit 1; }
"$py" -c "import json,sys; r=json.load(open(sys.argv[1])); sys.exit(0 if r['closed_manifold'] and r['faces']['final'] <= 4500 else 1)" \
  "$tmp/r.json" || { echo "FAIL: not closed/manifold or over the face budget"; exit 1; }
mkdir -p "$tmp/renders"
names=$(tail -n +2 "$dino/dinoSR_par.txt" | awk '{print $1}' | paste -sd,)
i=0
for n in ${names//,/ }; do
  "$TEXFORGE" render "$tmp/dino.glb" --cameras "$dino/dinoSR_par.txt" --camera $i --shading mask --background 0,0,0 \
    -o "$tmp/renders/mask_${n%.*}.png" -q || { echo "FAIL: render camera $i"; exit 1; }
  i=$((i + 1))
done
"$py" "$TEXFORGE_SOURCE_DIR/bench/capture_score.py" --photos "$dino" --names "$names" --renders "$tmp/renders" \
  --masks "$tmp/masks" --iou-only --json "$tmp/score.json" >/dev/null || { echo "FAIL: scorer"; exit 1; }
"$py" - "$tmp/score.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["mean"]
print(f"IoU mean {m['iou']:.4f} min {m['iou_min']:.4f}")
sys.exit(0 if m["iou"] >= 0.95 and m["iou_min"] >= 0.93 else 1)
PY
