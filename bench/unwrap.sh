#!/usr/bin/env bash
# Unwrap benchmark: texforge unwrap vs Blender 3.4 (Smart UV Project; ABF on texforge's own charts),
# every output measured by the same tool, /work/shared/tools/uvmetrics.py (run by hand, not in CI).
#   bench/unwrap.sh [MESH...]
# 1. builds build-bench/ (Release, -DTEXFORGE_BENCH=ON: texforge + bench/decimate),
# 2. prepares OBJ inputs in $BENCH_OUT/in (default /tmp/texforge-unwrap-bench): every mesh converted
#    with `texforge convert`; 'ogre x4' = ogre midpoint-subdivided 1:4 (bench/subdivide.py); and
#    the issue's seed case, four meshes decimated to 4,500 faces (bench/decimate, meshopt_simplify),
# 3. per mesh runs, one after the other:
#      texforge unwrap IN -o OUT.obj --resolution $RES --padding $PAD   ($TF_RUNS times, median)
#      blender smart      (bench/blender_unwrap.py, island margin PAD/RES as a fraction)
#      blender abf_seams  (seams = texforge's chart boundaries, ANGLE_BASED + pack_islands)
#    each under /usr/bin/time -v (peak RSS) and `timeout $BLENDER_TIMEOUT` (600 s) -> 'timeout',
# 4. runs uvmetrics.py on every output and writes $BENCH_OUT/unwrap.md (Markdown table) and
#    $BENCH_OUT/unwrap.json. The xatlas rows are reference numbers quoted from the issue, not
#    measured here.
# Time: texforge = sum of the unwrap stages it prints ("wrote ...: N charts ..., T s"), plus the
# process wall time in its own column; Blender = the unwrap + pack operators only (no import or
# export), plus process wall (including Blender's start-up).
# With no MESH arguments the default set below is used; a MESH argument is a path (name = file name).
set -uo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
out="${BENCH_OUT:-/tmp/texforge-unwrap-bench}"
res="${RES:-1024}"
pad="${PAD:-2}"
tf_runs="${TF_RUNS:-3}"
btimeout="${BLENDER_TIMEOUT:-600}"
blender="${BLENDER:-/usr/bin/blender}"
py=/usr/bin/python3  # numpy + scipy
data="${TEXFORGE_SHARED_DATA:-../shared/data}"
[ -d "$data/meshes" ] || data=/work/shared/data
uvmetrics="${UVMETRICS:-$(dirname "$data")/tools/uvmetrics.py}"
[ -f "$uvmetrics" ] || uvmetrics=/work/shared/tools/uvmetrics.py
build=build-bench

if [ ! -f $build/build.ninja ]; then
  cmake -S . -B $build -G Ninja -DCMAKE_BUILD_TYPE=Release -DTEXFORGE_BENCH=ON -DTEXFORGE_TESTS=OFF \
    -DTEXFORGE_SHARED_DATA="$data" >/dev/null || exit 1
fi
cmake --build $build --target texforge decimate -- -j2 >/dev/null || { echo "unwrap.sh: build failed" >&2; exit 1; }
grep -q 'CMAKE_BUILD_TYPE:STRING=Release' $build/CMakeCache.txt || {
  echo "unwrap.sh: $build is not Release" >&2
  exit 1
}
tf=$repo/$build/texforge
dec=$repo/$build/bench/decimate

mkdir -p "$out/in" "$out/out" "$out/log"
results="$out/results.jsonl"
: >"$results"

# name|source path|kind (plain, x4 = subdivided 1:4, d4500 = decimated to 4,500 faces, blade =
# bench/blade.py's long thin part)
cases=()
if [ $# -gt 0 ]; then
  for f in "$@"; do cases+=("$(basename "${f%.*}")|$f|plain"); done
else
  m=$data/meshes
  cases=("spot|$m/spot/spot_triangulated.obj|plain" "fandisk|$m/fandisk/fandisk.obj|plain"
    "rocker-arm|$m/rocker-arm/rocker-arm.off|plain" "stanford-bunny|$m/bunny/stanford-bunny.obj|plain"
    "ogre|$m/ogre/ogre.obj|plain" "ogre x4|$m/ogre/ogre.obj|x4"
    "elephant|$m/elephant/refined_elephant.off|plain" "camelhead|$m/camelhead/camelhead.off|plain"
    "armadillo|$m/armadillo/armadillo.off|plain" "horse|$m/horse/horse.ply|plain"
    "max-planck|$m/max-planck/decimated-max.obj|plain" "camel|$m/camel/camel.off|plain"
    "teapot|$m/teapot/teapot.obj|plain"
    "stanford-bunny 4.5k|$m/bunny/stanford-bunny.obj|d4500" "armadillo 4.5k|$m/armadillo/armadillo.off|d4500"
    "horse 4.5k|$m/horse/horse.ply|d4500" "ogre 4.5k|$m/ogre/ogre.obj|d4500" "blade|bench/blade.py|blade")
fi

# wall seconds and peak RSS MB from a /usr/bin/time -v report
wall_of() {
  awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, a, ":"); s = 0
    for (i = 1; i <= n; i++) s = s * 60 + a[i]; print s}' "$1"
}
# emit KEY=STRING or KEY:=JSON ...: appends one JSON record (plus mesh name and triangles) to $results
emit() {
  $py -c 'import json, sys
r = {"mesh": sys.argv[1], "triangles": int(sys.argv[2])}
for a in sys.argv[3:]:
    k, v = a.split("=", 1)
    r[k.rstrip(":")] = json.loads(v) if k.endswith(":") else v
print(json.dumps(r))' "$name" "$tris" "$@" >>"$results"
}
rss_of() { awk -F': ' '/Maximum resident set size/ {printf "%.1f", $2 / 1024}' "$1"; }

margin=$($py -c "print($pad / $res)")
for c in "${cases[@]}"; do
  IFS='|' read -r name src kind <<<"$c"
  slug=${name// /_}
  in="$out/in/$slug.obj"
  case "$kind" in
    plain) "$tf" convert "$src" -o "$in" >/dev/null 2>"$out/log/$slug.prep" ;;
    x4) "$tf" convert "$src" -o "$out/in/$slug.base.obj" 2>"$out/log/$slug.prep" &&
      $py bench/subdivide.py "$out/in/$slug.base.obj" "$in" >>"$out/log/$slug.prep" ;;
    d4500) "$dec" "$src" "$in" 4500 >"$out/log/$slug.prep" 2>&1 ;;
    blade) $py bench/blade.py "$in" >"$out/log/$slug.prep" 2>&1 ;;  # two 10:1 charts
  esac
  [ -s "$in" ] || { echo "unwrap.sh: could not prepare $name ($src)" >&2; continue; }
  tris=$(grep -c '^f ' "$in")
  echo "== $name: $tris triangles" >&2

  # texforge: TF_RUNS runs, the median stage time is reported (with that run's wall and RSS)
  stage_list=()
  for ((i = 1; i <= tf_runs; i++)); do
    /usr/bin/time -v -o "$out/log/$slug.tf.time$i" timeout "$btimeout" \
      "$tf" unwrap "$in" -o "$out/out/$slug.texforge.obj" --resolution "$res" --padding "$pad" \
      >/dev/null 2>"$out/log/$slug.tf.log$i"
    rc=$?
    line=$(grep -o 'wrote .*: [0-9]* charts in [0-9]* atlas(es), [0-9.]* s' "$out/log/$slug.tf.log$i" | tail -n 1)
    stages=$(grep -o 'atlas(es), [0-9.]* s (.*)' "$out/log/$slug.tf.log$i" | tail -n 1 | sed 's/.*(\(.*\))/\1/')
    [ $rc -eq 0 ] && [ -n "$line" ] || { stage_list=(); break; }
    t="$out/log/$slug.tf.time$i"
    stage_list+=("$(sed 's/.* \([0-9.]*\) s$/\1/' <<<"$line") $(wall_of "$t") $(rss_of "$t") $stages")
  done
  if [ ${#stage_list[@]} -gt 0 ]; then
    read -r s w r st <<<"$(printf '%s\n' "${stage_list[@]}" | sort -n | sed -n "$(((${#stage_list[@]} + 1) / 2))p")"
    emit tool=texforge unwrap_s:=$s wall_s:=$w rss_mb:=$r "stages=$st" runs:=${#stage_list[@]} \
      "out=$out/out/$slug.texforge.obj"
  else
    emit tool=texforge "error=exit status $rc"
  fi

  for mode in smart abf_seams; do
    bin="$in"
    if [ $mode = abf_seams ]; then
      bin="$out/out/$slug.texforge.obj"
      [ -s "$bin" ] || { emit tool=blender-$mode "error=no texforge charts"; continue; }
    fi
    o="$out/out/$slug.blender-$mode.obj"
    rm -f "$o"
    /usr/bin/time -v -o "$out/log/$slug.$mode.time" timeout "$btimeout" "$blender" -b --factory-startup \
      --python bench/blender_unwrap.py -- $mode "$bin" "$o" "$margin" >"$out/log/$slug.$mode.log" 2>&1
    rc=$?
    r=$(grep '^BLENDER_RESULT ' "$out/log/$slug.$mode.log" | tail -n 1 | cut -d' ' -f2-)
    if [ $rc -eq 124 ]; then
      emit tool=blender-$mode error=timeout wall_s:=$btimeout
    elif [ $rc -ne 0 ] || [ -z "$r" ] || [ ! -s "$o" ]; then
      emit tool=blender-$mode "error=exit status $rc"
    else
      emit tool=blender-$mode "unwrap_s:=$($py -c 'import json,sys; print(json.loads(sys.argv[1])["unwrap_s"])' "$r")" \
        wall_s:=$(wall_of "$out/log/$slug.$mode.time") rss_mb:=$(rss_of "$out/log/$slug.$mode.time") \
        "blender:=$r" "out=$o"
    fi
  done
done

# uvmetrics on every output, after all timings (it is slow and would disturb them)
echo "== uvmetrics" >&2
$py - "$results" "$uvmetrics" <<'PY'
import json, subprocess, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
for r in rows:
    if 'out' in r and 'metrics' not in r:
        p = subprocess.run(['/usr/bin/python3', sys.argv[2], r['out']], capture_output=True, text=True)
        r['metrics'] = json.loads(p.stdout) if p.returncode == 0 else {'error': p.stderr[-300:]}
        print(r['mesh'], r['tool'], 'measured', file=sys.stderr)
with open(sys.argv[1], 'w') as f:
    for r in rows:
        f.write(json.dumps(r) + '\n')
PY

$py - "$results" "$out" "$res" "$pad" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
out, res, pad = sys.argv[2], sys.argv[3], sys.argv[4]
# Reference numbers quoted from the issue's table (xatlas), NOT measured by this script:
# ms per 1k triangles, charts, angle RMS deg, L2 stretch, utilization.
XATLAS = {'spot': (45, 39, 3.32, 1.006, 0.66), 'fandisk': (14, 15, 0.79, 1.001, 0.64),
          'rocker-arm': (204, 43, 1.18, 1.003, 0.59), 'stanford-bunny': (283, 1062, 4.43, 1.027, 0.57),
          'ogre': (47, 722, 2.08, 1.027, 0.63), 'ogre x4': (65, 1743, 2.19, 1.022, 0.65)}
def f(x, fmt):
    return '' if x is None else format(x, fmt)
lines = ['| mesh | triangles | tool | ms / 1k tri | process wall s | charts | angle RMS deg | angle max deg | L2 | Linf '
         '| area dist | flips | overlap | utilization | seam ratio | peak MB |',
         '|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|']
meshes = list(dict.fromkeys(r['mesh'] for r in rows))
for m in meshes:
    for r in [r for r in rows if r['mesh'] == m]:
        tool, n = r['tool'], r['triangles']
        if 'error' in r:
            lines.append(f"| {m} | {n} | {tool} | {r['error']} | {f(r.get('wall_s'), '.0f')} | | | | | | | | | | | |")
            continue
        d = r['metrics']
        if 'error' in d:
            lines.append(f"| {m} | {n} | {tool} | {1e6 * r['unwrap_s'] / n:.1f} | {r['wall_s']:.2f} | uvmetrics failed | | | | | | | | | | |")
            continue
        lines.append(
            f"| {m} | {n} | {tool} | {1e6 * r['unwrap_s'] / n:.1f} | {r['wall_s']:.2f} | {d['charts']} "
            f"| {d['angle_rms_deg']:.2f} | {d['angle_max_deg']:.1f} | {f(d['l2_stretch'], '.3f')} | {f(d['linf_stretch'], '.2f')} "
            f"| {f(d['area_distortion'], '.3f')} | {d['flipped']} | {d['overlap_fraction']:.4f} | {100 * d['utilization']:.1f}% "
            f"| {d['seam_ratio']:.3f} | {r['rss_mb']:.0f} |")
    if m in XATLAS:
        ms, ch, rms, l2, ut = XATLAS[m]
        lines.append(f"| {m} | | *xatlas (issue, quoted)* | *{ms}* | | *{ch}* | *{rms:.2f}* | | *{l2:.3f}* | | | | | *{100 * ut:.0f}%* | | |")
note = (f"\ntexforge: `unwrap --resolution {res} --padding {pad}`, ms = sum of its printed unwrap stages (median of "
        f"its runs); Blender: unwrap + pack operators only, island margin {pad}/{res} of the UV square; process wall = whole "
        "process (Blender's start-up included); peak MB = max RSS of the process (/usr/bin/time -v). Metrics: "
        "uvmetrics.py at 2048^2. *Italic rows: xatlas reference numbers quoted from the issue, not measured here.*\n")
md = '\n'.join(lines) + '\n' + note
open(out + '/unwrap.md', 'w').write(md)
json.dump(rows, open(out + '/unwrap.json', 'w'), indent=1)
print(md)
PY
