#!/usr/bin/env bash
# Unwrap speed on big meshes, old build against new (issue 17; run by hand, not in CI):
#   bench/unwrap_big.sh OUT_DIR OLD_TEXFORGE NEW_TEXFORGE [RUNS]
# Meshes: ogre (124k), elephant (89k), horse (97k), ogre x4 (496k), bunny x16 (1.1M), scan5m
# (4.9M, non-manifold; from bench/scale_inputs.py, written to OUT_DIR). MESHES="ogre horse" picks
# some; RUNS (default 3) runs per mesh and build, old and new interleaved; scan5m and bunny_x16
# run min(RUNS, BIG_RUNS=1) times. Per run: user, sys, wall s and peak RSS (/usr/bin/time), the
# unwrap stages texforge prints; per mesh and build, uvmetrics.py on the last output (2048^2,
# 4096^2 for the two largest) and mirrored faces from `texforge stats` (NEW build). Results: OUT_DIR/runs.tsv and OUT_DIR/metrics.tsv.
set -euo pipefail
cd "$(dirname "$0")/.."
out="$1" old="$2" new="$3" runs="${4:-3}"
data="${TEXFORGE_SHARED_DATA:-../shared/data}"
[ -d "$data/meshes" ] || data=/work/shared/data
m="$data/meshes"
uvm="$(dirname "$data")/tools/uvmetrics.py"
mkdir -p "$out"
meshes="${MESHES:-ogre elephant horse ogre_x4 bunny_x16 scan5m}"
for x in $meshes; do
  case "$x" in
    ogre) [ -f "$out/ogre.obj" ] || cp "$m/ogre/ogre.obj" "$out/ogre.obj" ;;
    elephant) [ -f "$out/elephant.obj" ] || "$new" convert "$m/elephant/refined_elephant.off" -o "$out/elephant.obj" ;;
    horse) [ -f "$out/horse.obj" ] || "$new" convert "$m/horse/horse.ply" -o "$out/horse.obj" ;;
    ogre_x4|bunny_x16|scan5m) [ -f "$out/$x.obj" ] || /usr/bin/python3 bench/scale_inputs.py "$m" "$out" ;;
  esac
done
runs_tsv="$out/runs.tsv" metrics_tsv="$out/metrics.tsv"
[ -f "$runs_tsv" ] || printf 'mesh\tbuild\trun\tuser_s\tsys_s\twall_s\trss_mb\tstages\tload1\n' >"$runs_tsv"
[ -f "$metrics_tsv" ] || printf 'mesh\tbuild\tfaces\tcharts\tflipped\tmirrored\toverlap_texels\tangle_rms_deg\tl2_stretch\tutilization\n' >"$metrics_tsv"
for x in $meshes; do
  n="$runs"
  case "$x" in bunny_x16|scan5m) n=$((runs < ${BIG_RUNS:-1} ? runs : ${BIG_RUNS:-1})) ;; esac
  for r in $(seq 1 "$n"); do
    for b in old new; do
      bin="$old"; [ "$b" = new ] && bin="$new"
      load=$(cut -d' ' -f1 /proc/loadavg)
      /usr/bin/time -f 'TIME %U %S %e %M' "$bin" unwrap "$out/$x.obj" -o "$out/$x.$b.obj" 2>"$out/$x.$b.err" >"$out/$x.$b.log" || { cat "$out/$x.$b.err"; exit 1; }
      read -r _ u s w rss < <(grep '^TIME' "$out/$x.$b.err")
      stages=$(grep -ho '(charts[^)]*)' "$out/$x.$b.log" "$out/$x.$b.err" | tr -d '()' | head -1 || true)
      printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$x" "$b" "$r" "$u" "$s" "$w" "$((rss / 1024))" "$stages" "$load" | tee -a "$runs_tsv"
    done
  done
  for b in old new; do
    res=2048; case "$x" in bunny_x16|scan5m) res=4096 ;; esac
    /usr/bin/python3 "$uvm" "$out/$x.$b.obj" --res "$res" -o "$out/$x.$b.metrics.json" >/dev/null
    "$new" stats "$out/$x.$b.obj" --json -q >"$out/$x.$b.stats.json"
    /usr/bin/python3 - "$out/$x.$b.metrics.json" "$out/$x.$b.stats.json" "$x" "$b" >>"$metrics_tsv" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
d['mirrored_faces'] = json.load(open(sys.argv[2]))['mirrored_faces']  # texforge stats
print('\t'.join([sys.argv[3], sys.argv[4]] + [str(d[k]) for k in ('faces', 'charts', 'flipped', 'mirrored_faces', 'overlap_texels')]
                + ['%.3f' % d['angle_rms_deg'], '%.4f' % d['l2_stretch'], '%.3f' % d['utilization']]))
EOF
    tail -1 "$metrics_tsv"
  done
done
