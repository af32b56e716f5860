#!/usr/bin/env bash
# Photo texturing benchmark on the mvtex scenes (../shared/data/mvtex, harness ../shared/tools/mvtex):
# texforge texture on each scene (scene.json cameras + masks), timed by the harness's timed_run.py
# (wall, peak RSS), scored by its evaluate.py (held-out renders: PSNR, SSIM, untextured %).
# Run by hand, not in CI (evaluate.py renders with Blender: ~30 s per scene).
#   bench/photo.sh                      all five scenes, default options
#   SCENES="spot_A_clean" ARGS="--selection angle --resolution 1024" bench/photo.sh
# Writes $BENCH_OUT (default /tmp/texforge-photo-bench)/SCENE/{textured.obj,metrics.json} and a
# table on stdout (the harness's collect.py).
set -uo pipefail
cd "$(dirname "$0")/.."
data="${TEXFORGE_SHARED_DATA:-../shared/data}"
[ -d "$data/mvtex" ] || data=/work/shared/data
tools="$(dirname "$data")/tools/mvtex"
[ -d "$tools" ] || tools=/work/shared/tools/mvtex
out="${BENCH_OUT:-/tmp/texforge-photo-bench}"
scenes="${SCENES:-spot_A_clean spot_B_realistic spot_C_sparse sceaux_loo_5 sceaux_loo_0}"
args="${ARGS:-}"
tf="${TEXFORGE:-build/texforge}"
[ -x "$tf" ] || { echo "photo.sh: build texforge first (scripts/setup)" >&2; exit 1; }
metrics=()
for sc in $scenes; do
  s="$data/mvtex/$sc"
  d="$out/$sc"
  rm -rf "$d" && mkdir -p "$d"
  # shellcheck disable=SC2086
  /usr/bin/python3 "$tools/timed_run.py" --json "$d/timing.json" --log "$d/log" -- \
    "$tf" texture "$s/mesh.obj" --cameras "$s/scene.json" --masks "$s/masks" -o "$d/textured.obj" \
    --report "$d/report.json" -q $args || { echo "photo.sh: texture failed on $sc: $(tail -2 "$d/log")" >&2; continue; }
  /usr/bin/python3 "$tools/evaluate.py" --scene "$s" --result "$d/textured.obj" --out "$d/metrics.json" \
    --tool texforge --timing "$d/timing.json" | tail -1
  metrics+=("$d/metrics.json")
done
[ ${#metrics[@]} -gt 0 ] && /usr/bin/python3 "$tools/collect.py" "${metrics[@]}"
