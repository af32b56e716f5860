#!/usr/bin/env bash
# Makes the issue-13 capture scenes (Blender turntable renders, bench/capture_scenes.py) and checks
# each scene's cameras: truth.obj rendered by texforge from every camera (--shading mask) against
# Blender's reference mask (IoU ~1 when cameras.json and truth.obj agree). Run by hand, not in CI.
#   bench/capture_scenes.sh [SCENE...]     (default: all; `blender ... -- --list` names them)
#   env CAPBENCH (default /work/capbench if it exists, else /tmp/capbench), BLENDER_ARGS
#   (extra options of capture_scenes.py, e.g. "--samples 8"), TEXFORGE (default build/texforge)
# Needs Debian's blender (3.4): apt-get install -y blender. A scene took 9-16 min on 2 busy cores.
set -euo pipefail
cd "$(dirname "$0")/.."
tf="${TEXFORGE:-build/texforge}"
[ -x "$tf" ] || { echo "capture_scenes.sh: build texforge first" >&2; exit 1; }
command -v blender >/dev/null || { echo "capture_scenes.sh: blender not found (apt-get install -y blender)" >&2; exit 1; }
out="${CAPBENCH:-}"
[ -n "$out" ] || { [ -d /work/capbench ] && out=/work/capbench || out=/tmp/capbench; }
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(teapot_cloth bowl_sweep chair_cloth chair_sweep teapot_plain_sweep bowl_cloth)
py=/usr/bin/python3
for s in "${scenes[@]}"; do
  d="$out/$s"
  mkdir -p "$d"
  # shellcheck disable=SC2086
  blender -b --factory-startup --python bench/capture_scenes.py -- "$s" "$d" ${BLENDER_ARGS:-} > "$d/blender.log" 2>&1 ||
    { tail -20 "$d/blender.log" >&2; echo "capture_scenes.sh: $s: blender failed" >&2; exit 1; }
  grep -a SCENE_DONE "$d/blender.log"
  rm -rf "$d/check" && mkdir -p "$d/check"
  n=$($py -c "import json,sys; print(len(json.load(open(sys.argv[1]))['images']))" "$d/cameras.json")
  names=""
  for ((i = 0; i < n; i++)); do
    nm=$(printf '%03d.png' $i)
    "$tf" render "$d/truth.obj" --cameras "$d/cameras.json" --camera $i --shading mask --samples 1 --background 0,0,0 -o "$d/check/$nm" -q
    names="$names${names:+,}$nm"
  done
  $py bench/capture_real.py iou --masks "$d/masks" --renders "$d/check" --names "$names" --json "$d/check/iou.json"
done
