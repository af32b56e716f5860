#!/usr/bin/env bash
# Capture benchmark on the Middlebury dinoSparseRing (../shared/data/middlebury; 16 photos, dark
# background, no masks given): texforge capture -> GLB, then texforge render from every input
# camera (mask and textured) scored by bench/capture_score.py: silhouette IoU against the photo
# mask (texforge's own segmentation, saved by --save-masks, and a plain 0.19 threshold) and PSNR
# inside it. Then the bundled-sample timing: texforge render's turntable frames of data/spot
# captured back (with and without the rendered masks). Run by hand, not in CI.
#   bench/capture.sh                     ARGS="--faces 4500" (extra capture options), PARTS="dino spot"
# Writes $BENCH_OUT (default /tmp/texforge-capture-bench)/... and a table on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
data="${TEXFORGE_SHARED_DATA:-../shared/data}"
[ -d "$data/middlebury" ] || data=/work/shared/data
tf="${TEXFORGE:-build/texforge}"
[ -x "$tf" ] || { echo "capture.sh: build texforge first (scripts/setup)" >&2; exit 1; }
out="${BENCH_OUT:-/tmp/texforge-capture-bench}"
args="${ARGS:-}"
parts="${PARTS:-dino spot}"
py=/usr/bin/python3
rm -rf "$out" && mkdir -p "$out"

dino="$data/middlebury/dinoSparseRing"
if [[ " $parts " != *" dino "* ]]; then
  :
elif [ -d "$dino" ]; then
  d="$out/dino"
  mkdir -p "$d/renders"
  start=$(date +%s.%N)
  # shellcheck disable=SC2086
  "$tf" capture --cameras "$dino/dinoSR_par.txt" -o "$d/dino.glb" --report "$d/report.json" --save-masks "$d/masks" -q $args
  end=$(date +%s.%N)
  echo "dinoSparseRing: capture wall $(echo "$end - $start" | bc) s"
  names=$(tail -n +2 "$dino/dinoSR_par.txt" | awk '{print $1}' | paste -sd,)
  i=0
  for n in ${names//,/ }; do
    s="${n%.*}"
    "$tf" render "$d/dino.glb" --cameras "$dino/dinoSR_par.txt" --camera $i --shading mask --background 0,0,0 -o "$d/renders/mask_$s.png" -q
    "$tf" render "$d/dino.glb" --cameras "$dino/dinoSR_par.txt" --camera $i --background 0,0,0 -o "$d/renders/tex_$s.png" -q
    i=$((i + 1))
  done
  $py bench/capture_score.py --photos "$dino" --names "$names" --renders "$d/renders" --masks "$d/masks" --json "$d/score.json"
  $py -c "import json,sys; r=json.load(open(sys.argv[1])); print('faces', r['faces'], 'closed_manifold', r['closed_manifold'], 'coverage %.3f' % r['coverage']); print('seconds', r['seconds'])" "$d/report.json"
else
  echo "capture.sh: $dino absent: dino part skipped" >&2
fi

# The bundled sample: 24 turntable frames of data/spot rendered by texforge, captured back.
[[ " $parts " == *" spot "* ]] || exit 0
s="$out/spot"
"$tf" render data/spot/spot.obj --turntable 24 --frames "$s/frames" -q
for masks in "" "--masks $s/frames/masks"; do
  start=$(date +%s.%N)
  # shellcheck disable=SC2086
  "$tf" capture --cameras "$s/frames/cameras.json" --images "$s/frames/images" $masks -o "$s/spot.glb" --report "$s/report.json" -q $args
  end=$(date +%s.%N)
  echo "spot turntable 24 frames ${masks:+(given masks)}: capture wall $(echo "$end - $start" | bc) s on $(nproc) cores"
  $py -c "import json,sys; r=json.load(open(sys.argv[1])); print('faces', r['faces'], 'closed_manifold', r['closed_manifold'], 'coverage %.3f' % r['coverage']); print('seconds', r['seconds'])" "$s/report.json"
done
