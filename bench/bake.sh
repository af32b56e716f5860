#!/usr/bin/env bash
# Bake benchmark: texforge bake vs Blender 3.4 Cycles, tangent-space normal maps (run by hand, not
# in CI).   bench/bake.sh
# 1. builds build-bench/ (Release, -DTEXFORGE_BENCH=ON: texforge + bench/decimate),
# 2. prepares OBJ inputs in $BENCH_OUT/in (default /tmp/texforge-bake-bench):
#      high = the shared mesh through `texforge convert` (bunny 69,451 tris, elephant 88,928),
#      low  = the high decimated (bench/decimate, meshopt_simplify) to $BUNNY_FACES (7000) and
#             $ELEPHANT_FACES (5600) faces, then `texforge unwrap LOW -o LOW.rRES.obj --resolution RES`
#             once per bake resolution (the atlas is packed for the size it is baked at),
#      scale high = the bunny high midpoint-subdivided 1:4 twice (bench/subdivide.py; 1.11M tris,
#             the same surface), baked onto the bunny low at 2048 by texforge only,
# 3. per mesh pair and resolution ($RESOLUTIONS, "1024 2048"), one after the other:
#      texforge bake --high H --low L -o DIR --maps normal --resolution RES --samples 1
#                    --ray-fraction $CAGE_FRACTION --coverage MASK.png --report R.json -q
#                    ($TF_RUNS times, 3; the run with the median wall time is reported)
#      blender -b --factory-startup --python bench/blender_bake.py -- H L OUT.png RES
#                    --cage-fraction $CAGE_FRACTION      (Cycles CPU, 1 sample, margin 16)
#    each under /usr/bin/time -v (wall, peak RSS) and `timeout $BAKE_TIMEOUT` (1200 s),
# 4. measures the angle between the two maps over texforge's coverage mask
#    (bench/compare_normal_maps.py), and for the scale case between the 1.1M-triangle map and the
#    69k-triangle maps of both tools; checks that mask against bench/uv_mask.py's own raster of the
#    low's UV triangles (IoU),
# 5. writes $BENCH_OUT/bake.md (Markdown table, also printed) and $BENCH_OUT/bake.json.
# Times: texforge 'bake s' = the stage seconds its report gives (setup + transfer + maps + dilate,
# whatever 'seconds*' keys it has), else its process wall; Blender 'bake s' = bpy.ops.object.bake
# alone (BAKE_SECONDS), 'script s' = its script from start to PNG written (imports included,
# TOTAL_SECONDS); 'wall s' = the whole process (Blender's own start-up included).
# THREADS=N pins both tools to N threads (default: each uses every core). SCALE=0 skips the 1.1M
# case; SCALE_BLENDER=1 runs Blender on it too. OGRE=0 skips the 2M-triangle case: the ogre
# (124,008 triangles) midpoint-subdivided 1:4 twice (1,984,128) baked onto the ogre decimated to
# $OGRE_FACES (10000) faces at 2048, by both tools. TF_OLD=PATH also runs that texforge binary
# (e.g. a build of main) in the same run, interleaved with the new one, as tool 'texforge-old'.
# BENCH_BUILD=DIR uses that build folder (Release, -DTEXFORGE_BENCH=ON) instead of build-bench/.
# Every run's CPU time (user + sys, /usr/bin/time -v) is reported next to its wall time. SHIPPED_LOWS=1 adds the shared data's own low/high
# pairs (bunny.off 6,966 and elephant.off 5,558 triangles: lows made independently, not decimated
# from the high, so farther from it).
set -uo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
out="${BENCH_OUT:-/tmp/texforge-bake-bench}"
resolutions="${RESOLUTIONS:-1024 2048}"
frac="${CAGE_FRACTION:-0.01}"
tf_runs="${TF_RUNS:-3}"
btimeout="${BAKE_TIMEOUT:-1200}"
threads="${THREADS:-0}"
scale="${SCALE:-1}"
scale_blender="${SCALE_BLENDER:-0}"
blender="${BLENDER:-/usr/bin/blender}"
py=/usr/bin/python3  # numpy + PIL
data="${TEXFORGE_SHARED_DATA:-../shared/data}"
[ -d "$data/meshes" ] || data=/work/shared/data
build="${BENCH_BUILD:-build-bench}"
ogre="${OGRE:-1}"
tf_old="${TF_OLD:-}"

if [ ! -f $build/build.ninja ]; then
  cmake -S . -B $build -G Ninja -DCMAKE_BUILD_TYPE=Release -DTEXFORGE_BENCH=ON -DTEXFORGE_TESTS=OFF \
    -DTEXFORGE_SHARED_DATA="$data" >/dev/null || exit 1
fi
cmake --build $build --target texforge decimate -- -j2 >/dev/null || { echo "bake.sh: build failed" >&2; exit 1; }
grep -q 'CMAKE_BUILD_TYPE:STRING=Release' $build/CMakeCache.txt || {
  echo "bake.sh: $build is not Release" >&2
  exit 1
}
tf=$repo/$build/texforge
dec=$repo/$build/bench/decimate
have_tf_bake=1
"$tf" bake --help 2>&1 | grep -q -- '--high' || {
  have_tf_bake=0
  echo "bake.sh: this texforge has no 'bake' command: Blender only, no comparison" >&2
}

mkdir -p "$out/in" "$out/out" "$out/log"
results="$out/results.jsonl"
: >"$results"

# wall seconds and peak RSS MB from a /usr/bin/time -v report
wall_of() {
  awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, a, ":"); s = 0
    for (i = 1; i <= n; i++) s = s * 60 + a[i]; print s}' "$1"
}
rss_of() { awk -F': ' '/Maximum resident set size/ {printf "%.1f", $2 / 1024}' "$1"; }
cpu_of() { awk -F': ' '/User time|System time/ {s += $2} END {printf "%.2f", s}' "$1"; }
tris_of() { grep -c '^f ' "$1"; }
# emit KEY=STRING or KEY:=JSON ...: appends one JSON record to $results
emit() {
  $py -c 'import json, sys
r = {}
for a in sys.argv[1:]:
    k, v = a.split("=", 1)
    r[k.rstrip(":")] = json.loads(v) if k.endswith(":") else v
print(json.dumps(r))' "$@" >>"$results"
}
# the stage seconds in a texforge bake report: the sum of its numeric 'seconds*' values (top level
# or in a 'seconds' object); empty when there are none
report_seconds() {
  $py -c 'import json, sys
try:
    j = json.load(open(sys.argv[1]))
except Exception:
    sys.exit(0)
s = j.get("seconds")
vals = list(s.values()) if isinstance(s, dict) else [v for k, v in j.items() if k.startswith("seconds")]
vals = [v for v in vals if isinstance(v, (int, float))]
if isinstance(s, dict) and "total" in s:
    vals = [s["total"]]
if vals:
    print(sum(vals))' "$1"
}

# one texforge bake, TF_RUNS times: emits the run with the median wall time
# tf_bake CASE RES HIGH LOW SLUG [BINARY TOOL]
tf_bake() {
  local case=$1 res=$2 high=$3 low=$4 tf=${6:-$tf} tool=${7:-texforge}
  local slug=$5.$tool runs=() i rc=0 d="$out/out/$5.$tool"
  local thr=()
  [ "$threads" -gt 0 ] && thr=(--threads "$threads")
  local load common=("case=$case" res:=$res "high=$high" "low=$low")
  load=$(cut -d' ' -f1 /proc/loadavg)
  for ((i = 1; i <= tf_runs; i++)); do
    rm -rf "$d" && mkdir -p "$d"
    /usr/bin/time -v -o "$out/log/$slug.tf.time$i" timeout "$btimeout" "$tf" bake --high "$high" --low "$low" \
      -o "$d" --maps normal --resolution "$res" --samples 1 --ray-fraction "$frac" --coverage "$d/coverage.png" \
      --report "$d/report.json" "${thr[@]}" -q >"$out/log/$slug.tf.log$i" 2>&1
    rc=$?
    [ $rc -eq 0 ] && [ -s "$d/normal.png" ] || break
    cp "$d/report.json" "$out/log/$slug.tf.report$i.json"
    runs+=("$(wall_of "$out/log/$slug.tf.time$i") $i")
  done
  if [ $rc -eq 124 ]; then
    emit "${common[@]}" tool=$tool error=timeout wall_s:=$btimeout
    return
  elif [ ${#runs[@]} -lt "$tf_runs" ]; then
    emit "${common[@]}" tool=$tool "error=exit status $rc ($(tail -n 1 "$out/log/$slug.tf.log$i"))"
    return
  fi
  read -r w i <<<"$(printf '%s\n' "${runs[@]}" | sort -n | sed -n "$(((${#runs[@]} + 1) / 2))p")"
  local s
  s=$(report_seconds "$out/log/$slug.tf.report$i.json")
  emit "${common[@]}" tool=$tool "bake_s:=${s:-null}" wall_s:=$w load_before:=$load \
    rss_mb:=$(rss_of "$out/log/$slug.tf.time$i") cpu_s:=$(cpu_of "$out/log/$slug.tf.time$i") runs:=${#runs[@]} \
    "all_wall_s:=[$(printf '%s\n' "${runs[@]}" | cut -d' ' -f1 | paste -sd,)]" \
    "all_cpu_s:=[$(for ((i = 1; i <= tf_runs; i++)); do cpu_of "$out/log/$slug.tf.time$i"; echo; done | paste -sd,)]" \
    "report:=$(cat "$out/log/$slug.tf.report$i.json")" \
    "map=$d/normal.png" "mask=$d/coverage.png"
}

# blender_bake CASE RES HIGH LOW SLUG
blender_bake() {
  local case=$1 res=$2 high=$3 low=$4 slug=$5 o="$out/out/$5.blender.png" rc r load
  local common=("case=$case" res:=$res "high=$high" "low=$low")
  rm -f "$o"
  load=$(cut -d' ' -f1 /proc/loadavg)
  /usr/bin/time -v -o "$out/log/$slug.blender.time" timeout "$btimeout" "$blender" -b --factory-startup \
    --python bench/blender_bake.py -- "$high" "$low" "$o" "$res" --cage-fraction "$frac" --threads "$threads" \
    >"$out/log/$slug.blender.log" 2>&1
  rc=$?
  r=$(grep '^BAKE_RESULT ' "$out/log/$slug.blender.log" | tail -n 1 | cut -d' ' -f2-)
  if [ $rc -eq 124 ]; then
    emit "${common[@]}" tool=blender error=timeout wall_s:=$btimeout
  elif [ $rc -ne 0 ] || [ -z "$r" ] || [ ! -s "$o" ]; then
    emit "${common[@]}" tool=blender "error=exit status $rc"
  else
    emit "${common[@]}" tool=blender load_before:=$load \
      "bake_s:=$($py -c 'import json,sys; print(json.loads(sys.argv[1])["bake_s"])' "$r")" \
      "script_s:=$($py -c 'import json,sys; print(json.loads(sys.argv[1])["total_s"])' "$r")" \
      wall_s:=$(wall_of "$out/log/$slug.blender.time") rss_mb:=$(rss_of "$out/log/$slug.blender.time") \
      cpu_s:=$(cpu_of "$out/log/$slug.blender.time") \
      "blender:=$r" "map=$o"
  fi
}

# --- inputs
m=$data/meshes
# name|high source|low: a face count (the high decimated to it) or a mesh file (used as it is)
pairs=("bunny|$m/bunny/stanford-bunny.obj|${BUNNY_FACES:-7000}"
  "elephant|$m/elephant/refined_elephant.off|${ELEPHANT_FACES:-5600}")
# SHIPPED_LOWS=1: also the shared data's own low/high pairs (independently made lows, same frame)
[ "${SHIPPED_LOWS:-0}" = 1 ] && pairs+=("bunny-shipped|$m/bunny/stanford-bunny.obj|$m/bunny/bunny.off"
  "elephant-shipped|$m/elephant/refined_elephant.off|$m/elephant/elephant.off")
for p in "${pairs[@]}"; do
  IFS='|' read -r name src low <<<"$p"
  hi="$out/in/$name.high.obj" lo="$out/in/$name.low.obj"
  [ -s "$hi" ] || "$tf" convert "$src" -o "$hi" >"$out/log/$name.prep" 2>&1
  if [ ! -s "$lo" ]; then
    case $low in
      *[!0-9]*) "$tf" convert "$low" -o "$lo" >>"$out/log/$name.prep" 2>&1 ;;
      *) "$dec" "$hi" "$lo" "$low" >>"$out/log/$name.prep" 2>&1 ;;
    esac
  fi
  for res in $resolutions; do
    lr="$out/in/$name.low.r$res.obj"
    [ -s "$lr" ] || "$tf" unwrap "$lo" -o "$lr" --resolution "$res" >>"$out/log/$name.prep" 2>&1
    [ -s "$lr" ] || { echo "bake.sh: could not prepare $name (see $out/log/$name.prep)" >&2; exit 1; }
  done
done
if [ "$ogre" = 1 ]; then
  ho="$out/in/ogre_x16.high.obj" lo="$out/in/ogre.low.obj"
  [ -s "$out/in/ogre.high.obj" ] || "$tf" convert "$m/ogre/ogre.obj" -o "$out/in/ogre.high.obj" >"$out/log/ogre.prep" 2>&1
  [ -s "$lo" ] || "$dec" "$out/in/ogre.high.obj" "$lo" "${OGRE_FACES:-10000}" >>"$out/log/ogre.prep" 2>&1
  [ -s "$out/in/ogre.low.r2048.obj" ] || "$tf" unwrap "$lo" -o "$out/in/ogre.low.r2048.obj" --resolution 2048 >>"$out/log/ogre.prep" 2>&1
  if [ ! -s "$ho" ]; then
    $py bench/subdivide.py "$out/in/ogre.high.obj" "$out/in/ogre_x4.high.obj" >>"$out/log/ogre.prep" &&
      $py bench/subdivide.py "$out/in/ogre_x4.high.obj" "$ho" >>"$out/log/ogre.prep" || exit 1
    rm -f "$out/in/ogre_x4.high.obj"
  fi
fi
if [ "$scale" = 1 ]; then
  hs="$out/in/bunny_x16.high.obj"
  if [ ! -s "$hs" ]; then
    $py bench/subdivide.py "$out/in/bunny.high.obj" "$out/in/bunny_x4.high.obj" >"$out/log/bunny_x16.prep" &&
      $py bench/subdivide.py "$out/in/bunny_x4.high.obj" "$hs" >>"$out/log/bunny_x16.prep" || exit 1
    rm -f "$out/in/bunny_x4.high.obj"
  fi
fi

# --- bakes: name|high|low base|resolutions|tools
cases=()
for p in "${pairs[@]}"; do
  IFS='|' read -r name _ _ <<<"$p"
  cases+=("$name|$out/in/$name.high.obj|$out/in/$name.low|$resolutions|texforge blender")
done
if [ "$scale" = 1 ]; then
  tools=texforge
  [ "$scale_blender" = 1 ] && tools="texforge blender"
  cases+=("bunny x16|$out/in/bunny_x16.high.obj|$out/in/bunny.low|2048|$tools")
fi
[ "$ogre" = 1 ] && cases+=("ogre x16|$out/in/ogre_x16.high.obj|$out/in/ogre.low|2048|texforge blender")
for c in "${cases[@]}"; do
  IFS='|' read -r name high lowbase ress tools <<<"$c"
  for res in $ress; do
    low="$lowbase.r$res.obj"
    slug="${name// /_}.r$res"
    echo "== $name $res: $(tris_of "$high") -> $(tris_of "$low") triangles" >&2
    for tool in $tools; do
      case $tool in
        texforge)
          [ $have_tf_bake = 1 ] && tf_bake "$name" "$res" "$high" "$low" "$slug"
          [ -n "$tf_old" ] && tf_bake "$name" "$res" "$high" "$low" "$slug" "$tf_old" texforge-old
          ;;
        blender) blender_bake "$name" "$res" "$high" "$low" "$slug" ;;
      esac
    done
  done
done

# --- comparisons (after all timings) and the table
$py - "$results" "$out" "$frac" "$repo/bench/compare_normal_maps.py" "$(nproc)" "$threads" <<'PY'
import json, os, subprocess, sys
import numpy as np
res_path, out, frac, cmp_py, ncpu, threads = sys.argv[1:7]
sys.path.insert(0, os.path.dirname(cmp_py))
try:
    from PIL import Image
    read_png = lambda p: np.asarray(Image.open(p))
    write_png = lambda p, a: Image.fromarray(a).save(p)
except ImportError:  # numpy only (bench/png_fast.py)
    import png_fast
    read_png, write_png = png_fast.read_png, png_fast.write_png
rows = [json.loads(l) for l in open(res_path)]

def find(case, res, tool):
    return next((r for r in rows if r['case'] == case and r['res'] == res and r['tool'] == tool and 'map' in r), None)

def compare(a, b, mask):
    p = subprocess.run(['/usr/bin/python3', cmp_py, a, b, '--mask', mask], capture_output=True, text=True)
    return json.loads(p.stdout) if p.returncode == 0 else {'error': p.stderr[-300:]}

import uv_mask
for r in rows:
    if not r['tool'].startswith('texforge') or 'map' not in r:
        continue
    # texforge's coverage against an independent raster of the low mesh's UV triangles
    ref = uv_mask.rasterize(uv_mask.read_uv_triangles(r['low']), r['res'])
    cov = read_png(r['mask'])
    cov = (cov[..., 0] if cov.ndim == 3 else cov) > 0
    if cov.shape == ref.shape:
        r['coverage_vs_uv_raster'] = {'texforge': int(cov.sum()), 'raster': int(ref.sum()),
                                      'iou': float((cov & ref).sum() / max((cov | ref).sum(), 1))}
    # texels of texforge's coverage whose centres are inside a UV triangle: its conservative
    # border texels (centre outside, filled from the nearest point) are where the tools'
    # rules differ, so the comparison is also given without them
    inner = '%s/out/%s.r%d.%s.inner-mask.png' % (out, r['case'].replace(' ', '_'), r['res'], r['tool'])
    write_png(inner, ((cov & ref) * 255).astype(np.uint8))
    b = find(r['case'], r['res'], 'blender')
    if b:
        r['vs_blender'] = compare(r['map'], b['map'], r['mask'])
        r['vs_blender_centres_inside'] = compare(r['map'], b['map'], inner)
        b['vs_' + r['tool']] = r['vs_blender']
    old = find(r['case'], r['res'], 'texforge-old') if r['tool'] == 'texforge' else None
    if old:  # the new texforge against the old binary of the same run
        r['vs_texforge_old'] = compare(r['map'], old['map'], r['mask'])
    if r['case'].endswith(' x16'):  # same surface as the base case's high: compare with both 69k maps
        base = r['case'][:-4]
        for tool in ('texforge', 'blender'):
            o = find(base, r['res'], tool)
            if o:
                r['vs_%s_%s' % (base, tool)] = compare(r['map'], o['map'], r['mask'])
                r['vs_%s_%s_centres_inside' % (base, tool)] = compare(r['map'], o['map'], inner)
with open(res_path, 'w') as f:
    for r in rows:
        f.write(json.dumps(r) + '\n')

def tris(path):
    with open(path, 'rb') as fh:
        return sum(1 for l in fh if l.startswith(b'f '))

def fmt(x, spec):
    return '' if x is None else format(x, spec)

tri_cache = {}
def ntris(path):
    if path not in tri_cache:
        tri_cache[path] = tris(path)
    return tri_cache[path]

lines = ['| case | high tris | low tris | res | tool | bake s | script s | wall s | cpu s | peak MB | load | covered texels, missed (IoU with UV raster) '
         '| mean ° | median ° | p95 ° | > 5° | compared with |',
         '|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|']
for r in rows:
    ht, lt = ntris(r['high']), ntris(r['low'])
    head = f"| {r['case']} | {ht} | {lt} | {r['res']} | {r['tool']} "
    if 'error' in r:
        lines.append(head + f"| {r['error']} | | {fmt(r.get('wall_s'), '.0f')} | | | | | | | | | |")
        continue
    cmps = [(k, v) for k, v in r.items() if k.startswith('vs_') and 'mean_deg' in v]
    if r['tool'] == 'blender':
        cmps = []  # the texforge row has the comparison
    cov = ''
    if 'coverage_vs_uv_raster' in r:
        c = r['coverage_vs_uv_raster']
        cov = (f"{c['texforge']}, {100 * r['report'].get('miss_fraction', 0):.2f}% missed "
               f"(IoU {c['iou']:.4f})")
    first = True
    for k, v in cmps or [(None, None)]:
        cells = (f"| {fmt(r.get('bake_s'), '.2f')} | {fmt(r.get('script_s'), '.2f')} | {r['wall_s']:.2f} "
                 f"| {fmt(r.get('cpu_s'), '.2f')} | {r['rss_mb']:.0f} | {fmt(r.get('load_before'), '.1f')} | {cov} ") if first else '| | | | | | | '
        if v:
            cells += (f"| {v['mean_deg']:.2f} | {v['median_deg']:.2f} | {v['p95_deg']:.2f} "
                      f"| {100 * v['frac_over_5deg']:.1f}% | {k[3:].replace('_', ' ')} ({v['texels']} texels) |")
        else:
            cells += '| | | | | |'
        lines.append((head if first else '| | | | | ') + cells)
        first = False
    b = find(r['case'], r['res'], 'blender')
    if r['tool'].startswith('texforge') and b and b.get('cpu_s') is not None:
        lines.append(f"| | | | | {r['tool']}: Blender's time / its | | | **{b['wall_s'] / r['wall_s']:.1f}x** wall "
                     f"| {b['cpu_s'] / max(r['cpu_s'], 1e-9):.1f}x cpu | | | | | | | | |")
note = (f"\nBoth tools: tangent-space (MikkTSpace, +Y) normal map, 1 sample per texel, ray distance / cage "
        f"extrusion {frac} x the low mesh's bounding-box diagonal, 8-bit PNG; {ncpu} cores, threads "
        f"{'all' if threads == '0' else threads}. texforge: `bake --maps normal --samples 1 --ray-fraction {frac}`, "
        "bake s = the stage seconds of its report (setup + transfer + gutters; not reading meshes or writing PNGs), "
        "wall = whole process, median of its runs; cpu = its user + sys seconds. Blender 3.4.1 Cycles (CPU, selected-to-active, max ray distance "
        "0, margin 16): bake s = bpy.ops.object.bake, script s = imports + bake + save, wall = whole process with "
        "start-up. Peak MB = max RSS (/usr/bin/time -v); load = the 1-minute load average just before the run (the "
        "machine is shared). Covered texels: texforge's coverage mask, the fraction of its samples that found no "
        "high-poly surface, and its IoU with bench/uv_mask.py's raster of the low's UV triangles (texel centres "
        "inside). Angles: per-texel angle between the decoded normals (bench/compare_normal_maps.py) over "
        "texforge's coverage mask, and over its texels whose centres lie inside a UV triangle ('centres inside': "
        "without the conservative border texels texforge fills from the nearest point). 'bunny x16': the bunny "
        "high subdivided 1:4 twice (the same surface, new vertex normals), also compared with the 69k-triangle "
        "maps.\n")
md = '\n'.join(lines) + '\n' + note
open(out + '/bake.md', 'w').write(md)
json.dump(rows, open(out + '/bake.json', 'w'), indent=1)
print(md)
PY
