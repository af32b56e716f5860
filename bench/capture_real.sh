#!/usr/bin/env bash
# Capture on real products (issue 13): texforge capture on each scene of $CAPBENCH (made by
# bench/capture_scenes.sh and bench/capture_dino.sh), then per view the silhouette IoU of the
# result (texforge render --cameras C --camera i --shading mask) against the scene's reference
# masks, and for the renders the two-sided surface distance to truth.obj, genus / components of
# the result (texforge info --json), unseen faces and time (bench/capture_real.py). Run by hand.
#   bench/capture_real.sh [SCENE...]      (default: every folder of $CAPBENCH with a scene.json)
#   env ARGS="..." (extra capture options), CAPBENCH (default /work/capbench, else /tmp/capbench),
#   BENCH_OUT (default /tmp/texforge-capture-real), TEXFORGE (default build/texforge)
# Writes $BENCH_OUT/SCENE/{model.glb,model.obj,report.json,info.json,renders/,score.json} and
# $BENCH_OUT/table.md + table.json (one row per scene).
set -euo pipefail
cd "$(dirname "$0")/.."
tf="${TEXFORGE:-build/texforge}"
[ -x "$tf" ] || { echo "capture_real.sh: build texforge first" >&2; exit 1; }
cb="${CAPBENCH:-}"
[ -n "$cb" ] || { [ -d /work/capbench ] && cb=/work/capbench || cb=/tmp/capbench; }
out="${BENCH_OUT:-/tmp/texforge-capture-real}"
args="${ARGS:-}"
py=/usr/bin/python3
scenes=("$@")
if [ ${#scenes[@]} -eq 0 ]; then
  for d in "$cb"/*/; do [ -f "$d/scene.json" ] && scenes+=("$(basename "$d")"); done
fi
[ ${#scenes[@]} -gt 0 ] || { echo "capture_real.sh: no scenes in $cb (bench/capture_scenes.sh makes them)" >&2; exit 1; }
mkdir -p "$out"
results=()
refused=()
for s in "${scenes[@]}"; do
  d="$cb/$s"
  r="$out/$s"
  rm -rf "$r" && mkdir -p "$r/renders"
  # cameras and images: scene.json's "cameras" / "images" (relative to the scene), else the defaults
  read -r cams images < <($py -c "
import json, os, sys
d = sys.argv[1]; m = json.load(open(os.path.join(d, 'scene.json')))
print(os.path.join(d, m.get('cameras', 'cameras.json')), os.path.join(d, m.get('images', 'images')))" "$d")
  start=$(date +%s.%N)
  # shellcheck disable=SC2086
  if ! "$tf" capture --cameras "$cams" --images "$images" -o "$r/model.glb" --report "$r/report.json" -q $args 2>"$r/stderr.txt"; then
    # A refusal (capture's input checks) is a result too: the row says so, the other scenes go on.
    cat "$r/stderr.txt" >&2
    echo "| $s | refused: $(head -c 160 "$r/stderr.txt" | tr '\n|' '  ') |"
    refused+=("$s")
    continue
  fi
  cat "$r/stderr.txt" >&2
  end=$(date +%s.%N)
  wall=$(echo "$end - $start" | bc)
  "$tf" convert "$r/model.glb" -o "$r/model.obj" -q
  "$tf" info --json "$r/model.obj" > "$r/info.json"
  names=$($py -c "
import json, sys
p = sys.argv[1]
if p.endswith('.json'):
    print(','.join(im.get('name') or im['image'] for im in json.load(open(p))['images']))
else:
    print(','.join(l.split()[0] for l in open(p).read().splitlines()[1:] if l.strip()))" "$cams")
  i=0
  for n in ${names//,/ }; do
    "$tf" render "$r/model.glb" --cameras "$cams" --camera $i --shading mask --samples 1 --background 0,0,0 -o "$r/renders/${n%.*}.png" -q
    i=$((i + 1))
  done
  $py bench/capture_real.py score --scene "$d" --renders "$r/renders" --names "$names" --model "$r/model.obj" \
    --info "$r/info.json" --report "$r/report.json" --wall "$wall" --json "$r/score.json" | tail -1
  results+=("$r/score.json")
done
echo
[ ${#results[@]} -gt 0 ] && $py bench/capture_real.py table "${results[@]}" --markdown "$out/table.md" --json "$out/table.json"
[ ${#refused[@]} -eq 0 ] || echo "refused by capture's checks: ${refused[*]}"
