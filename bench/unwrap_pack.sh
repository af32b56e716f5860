#!/usr/bin/env bash
# Unwrap on small meshes, packing and utilization (issue 17): two texforge builds side by side.
#   TF=build/texforge TF_BEFORE=/path/to/main/texforge bench/unwrap_pack.sh [OUT_DIR]
# Inputs (in OUT_DIR/in, default /tmp/texforge-unwrap-pack): every bench/unwrap.sh mesh below 100k
# triangles, the four 4,500-face seed cases (bench/decimate, as in bench/unwrap.sh; DECIMATE=path
# when build-bench/ is not built) and the blade (bench/blade.py, two 10:1 charts).
# Per mesh, RUNS (3) interleaved runs of each binary: `unwrap IN -o OUT --resolution 1024
# --padding 2 --json`; reported: the median of the unwrap stage times (charts + flatten + pack +
# write, as bench/unwrap.sh) and of the pack stage, user+sys CPU seconds of the whole process
# (/usr/bin/time), and texforge's own distortion report (measure_distortion: the definitions of
# ../shared/tools/uvmetrics.py at 2048^2). The 1-minute load average is printed per mesh.
set -uo pipefail
cd "$(dirname "$0")/.."
out="${1:-/tmp/texforge-unwrap-pack}"
tf="${TF:-build/texforge}"
before="${TF_BEFORE:-}"
runs="${RUNS:-3}"
py=/usr/bin/python3
data="${TEXFORGE_SHARED_DATA:-../shared/data}"
[ -d "$data/meshes" ] || data=/work/shared/data
m=$data/meshes
dec="${DECIMATE:-build-bench/bench/decimate}"
mkdir -p "$out/in" "$out/out"
prep() {  # name source kind
  local in="$out/in/$1.obj"
  [ -s "$in" ] && return 0
  case "$3" in
    plain) "$tf" convert "$2" -o "$in" >/dev/null ;;
    d4500) "$dec" "$2" "$in" 4500 >/dev/null ;;
    blade) $py bench/blade.py "$in" >/dev/null ;;
  esac
}
cases=("spot|$m/spot/spot_triangulated.obj|plain" "fandisk|$m/fandisk/fandisk.obj|plain"
  "rocker-arm|$m/rocker-arm/rocker-arm.off|plain" "stanford-bunny|$m/bunny/stanford-bunny.obj|plain"
  "elephant|$m/elephant/refined_elephant.off|plain" "camelhead|$m/camelhead/camelhead.off|plain"
  "armadillo|$m/armadillo/armadillo.off|plain" "horse|$m/horse/horse.ply|plain"
  "max-planck|$m/max-planck/decimated-max.obj|plain" "camel|$m/camel/camel.off|plain"
  "teapot|$m/teapot/teapot.obj|plain"
  "bunny-4.5k|$m/bunny/stanford-bunny.obj|d4500" "armadillo-4.5k|$m/armadillo/armadillo.off|d4500"
  "horse-4.5k|$m/horse/horse.ply|d4500" "ogre-4.5k|$m/ogre/ogre.obj|d4500" "blade|-|blade")
results="$out/results.jsonl"
: >"$results"
for c in "${cases[@]}"; do
  IFS='|' read -r name src kind <<<"$c"
  prep "$name" "$src" "$kind" || { echo "unwrap_pack.sh: cannot prepare $name" >&2; continue; }
  in="$out/in/$name.obj"
  load=$(cut -d' ' -f1 /proc/loadavg)
  echo "== $name (load $load)" >&2
  for ((i = 1; i <= runs; i++)); do
    for tag in before after; do
      bin=$tf
      [ $tag = before ] && bin=$before
      [ -n "$bin" ] || continue
      /usr/bin/time -f '%U %S' -o "$out/out/$name.$tag.time" "$bin" unwrap "$in" -o "$out/out/$name.$tag.obj" \
        --resolution 1024 --padding 2 --json >"$out/out/$name.$tag.json" 2>/dev/null || { echo "  $tag failed" >&2; continue; }
      $py - "$name" "$tag" "$load" "$out/out/$name.$tag.json" "$out/out/$name.$tag.time" "$in" >>"$results" <<'PY'
import json, sys
name, tag, load, jf, tf, inp = sys.argv[1:]
j = json.load(open(jf))
u, s = map(float, open(tf).read().split()[-2:])
tris = sum(1 for l in open(inp) if l.startswith('f '))
sec = j['seconds']
print(json.dumps({'mesh': name, 'tag': tag, 'load': float(load), 'triangles': tris, 'charts': j['charts'],
                  'stages_s': sec['total'], 'pack_s': sec['pack'], 'cpu_s': u + s,
                  'aspect_cuts': j.get('aspect_cuts'), 'max_chart_aspect': j.get('max_chart_aspect'),
                  'distortion': j['distortion']}))
PY
    done
  done
done
$py - "$results" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
print('| mesh | triangles | build | ms / 1k tri (stages) | pack ms | CPU s (process) | charts | angle RMS | L2 | flips | overlap texels | utilization | seam ratio | max aspect | load |')
print('|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|')
for mesh in dict.fromkeys(r['mesh'] for r in rows):
    for tag in ('before', 'after'):
        rs = [r for r in rows if r['mesh'] == mesh and r['tag'] == tag]
        if not rs:
            continue
        r = rs[0]
        d = r['distortion']
        dm = d
        med = lambda k: statistics.median(x[k] for x in rs)
        asp = '' if r['max_chart_aspect'] is None else '%.1f' % r['max_chart_aspect']
        print(f"| {mesh} | {r['triangles']} | {tag} | {1e6 * med('stages_s') / r['triangles']:.1f} | {1e3 * med('pack_s'):.0f} "
              f"| {med('cpu_s'):.2f} | {r['charts']} | {dm['angle_rms_deg']:.2f} | {dm['l2_stretch']:.3f} | {dm['flipped']} "
              f"| {d['overlap_texels']} | {100 * d['utilization']:.1f}% | {d['seam_ratio']:.3f} | {asp} | {r['load']:.1f} |")
PY
