#!/usr/bin/env bash
# Unwrap at scale (run by hand, not in CI): texforge unwrap on ~1M and ~5M-triangle inputs made by
# bench/scale_inputs.py, with wall time and peak memory (/usr/bin/time -v), and uvmetrics.py on
# the result (4096^2 raster).   bench/scale.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-/tmp/texforge-scale}"
data="${TEXFORGE_SHARED_DATA:-../shared/data}"
[ -d "$data/meshes" ] || data=/work/shared/data
[ -x build/texforge ] || scripts/setup
/usr/bin/python3 bench/scale_inputs.py "$data/meshes" "$out"
for m in bunny_x16 scan5m; do
  echo "== $m"
  build/texforge info "$out/$m.obj" | head -5
  /usr/bin/time -v build/texforge unwrap "$out/$m.obj" -o "$out/$m.uv.obj" 2>&1 | grep -E "wrote|Maximum resident|Elapsed"
  /usr/bin/python3 "$(dirname "$data")/tools/uvmetrics.py" "$out/$m.uv.obj" --res 4096 -o "$out/$m.metrics.json" >/dev/null
  python3 -c "import json; d=json.load(open('$out/$m.metrics.json')); print({k: d[k] for k in ('faces','charts','flipped','overlap_texels','angle_rms_deg','l2_stretch','utilization')})"
done
