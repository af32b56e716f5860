#!/usr/bin/env bash
# Editable atlases (issue 16 item 5): texforge unwrap --charts segments, before/after, on meshes
# split into 3-6 segments (run by hand, not in CI).
#   TF=build/texforge TF_BEFORE=/path/to/old/texforge bench/unwrap_segments.sh
# Cases: spot in 3 slabs along its longest axis, max-planck in 4, bunny in 5 (slab borders smoothed
# by a majority filter: bench/segment_labels.py --smooth), the teapot's 4
# parts (connected components: body, lid, handle, spout), all via --labels (bench/segment_labels.py).
# Per run: texforge's --report (time, flips, overlaps), ../shared/tools/uvmetrics.py (charts,
# utilization, flips, overlaps) and bench/segment_borders.py (angle RMS per segment, inner chart
# borders: length and the fraction of sharp turns). Writes $OUT/segments.md (default
# /tmp/texforge-segments-bench). Extra runs: SEG_LIMITS="0 2" adds rows with
# --segment-max-angle-rms 0 and 2 for the new binary.
set -uo pipefail
cd "$(dirname "$0")/.."
tf="${TF:-build/texforge}"
before="${TF_BEFORE:-}"
out="${OUT:-/tmp/texforge-segments-bench}"
data="${TEXFORGE_SHARED_DATA:-../shared/data}"
uvm="$(dirname "$data")/tools/uvmetrics.py"
py=/usr/bin/python3
mkdir -p "$out"
m=$data/meshes
cases=("spot|$m/spot/spot_triangulated.obj|3" "max-planck|$m/max-planck/decimated-max.obj|4"
  "bunny|$m/bunny/bunny.off|5" "teapot|$m/teapot/teapot.obj|components")
md="$out/segments.md"
echo "| mesh | segments | binary | limit | islands | charts per segment | utilization | angle RMS per segment (deg) | inner border / sqrt(A) | sharp turns | perimeter / sqrt(area) | flips | overlaps | time (s) |" >"$md"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|" >>"$md"
run() {  # NAME MESH LABELS BINARY TAG [extra args]
  local name=$1 mesh=$2 labels=$3 bin=$4 tag=$5; shift 5
  local o="$out/$name-$tag"
  "$bin" unwrap "$mesh" -o "$o.obj" --labels "$labels" --report "$o.json" -q "$@" || { echo "| $name | | $tag | failed |" >>"$md"; return; }
  $py "$uvm" "$o.obj" -o "$o.uvm.json" >/dev/null
  $py bench/segment_borders.py "$o.obj" "$labels" >"$o.borders.json"
  $py - "$o.json" "$o.uvm.json" "$o.borders.json" "$name" "$tag" "$*" "$(sort -u "$labels" | wc -l)" >>"$md" <<'PY'
import json, sys
r, u, b = (json.load(open(p)) for p in sys.argv[1:4])
name, tag, extra, nseg = sys.argv[4:8]
limit = extra.split()[-1] if extra else ("default" if tag != "before" else "-")
d = r["distortion"]
print("| %s | %s | %s | %s | %d | %s | %.1f%% | %s | %.2f | %.0f%% | %.2f | %d | %d | %.2f |" % (
    name, nseg, tag, limit, u["charts"], " ".join(str(x) for x in b["charts_by_segment"].values()), 100 * u["utilization"],
    " ".join("%.2f" % x for x in b["angle_rms_by_segment"].values()), b["inner_border_rel"],
    100 * b["inner_turn_frac"], b["perim_per_sqrt_area"], u["flipped"] + d["flipped"],
    u["overlap_texels"] + d["overlap_texels"], r["seconds"]["total"]))
PY
}
for c in "${cases[@]}"; do
  IFS='|' read -r name mesh n <<<"$c"
  labels="$out/$name.labels"
  if [ "$n" = components ]; then $py bench/segment_labels.py "$mesh" --components >"$labels"
  else $py bench/segment_labels.py "$mesh" "$n" --smooth >"$labels"; fi
  [ -n "$before" ] && run "$name" "$mesh" "$labels" "$before" before
  run "$name" "$mesh" "$labels" "$tf" after
  for l in ${SEG_LIMITS:-}; do run "$name" "$mesh" "$labels" "$tf" "after-$l" --segment-max-angle-rms "$l"; done
done
cat "$md"
