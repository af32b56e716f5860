#!/usr/bin/env bash
# texforge batch on real-size captures (run by hand, not in CI): every scene of $CAPBENCH (made by
# bench/capture_scenes.sh / capture_dino.sh; 16 photos each) as one capture job of one manifest,
# default capture options (as bench/capture_real.sh), run twice into fresh folders:
#   --jobs 1 --threads-per-job $(nproc)   and   --jobs $(nproc) --threads-per-job 1,
# then once more into the second folder (every job skipped). Prints the summary tables and the
# median per-job seconds: the figure for a catalogue's scale-out.
#   bench/batch_capture.sh        env CAPBENCH (default /work/capbench), BENCH_OUT, TEXFORGE
set -euo pipefail
cd "$(dirname "$0")/.."
tf=$(realpath "${TEXFORGE:-build/texforge}")
cb="${CAPBENCH:-/work/capbench}"
out="${BENCH_OUT:-/tmp/texforge-batch-capture}"
py=/usr/bin/python3
rm -rf "$out" && mkdir -p "$out"
# The manifest beside the scenes' folder would need write access there: inputs are relative to the
# manifest's folder, so it goes into $out with a link to $CAPBENCH.
ln -s "$cb" "$out/scenes"
$py - "$cb" >"$out/jobs.jsonl" <<'PY'
import json, os, sys
cb = sys.argv[1]
for s in sorted(os.listdir(cb)):
    p = os.path.join(cb, s, "scene.json")
    if not os.path.isfile(p): continue
    m = json.load(open(p))
    print(json.dumps({"id": s, "command": "capture",
                      "inputs": {"cameras": os.path.join("scenes", s, m.get("cameras", "cameras.json")),
                                 "images": os.path.join("scenes", s, m.get("images", "images"))}}))
PY
echo "$(wc -l <"$out/jobs.jsonl") capture jobs, $(nproc) cores, load $(cut -d' ' -f1 /proc/loadavg)"
c=$(nproc)
for cfg in "1 $c" "$c 1"; do
  set -- $cfg
  echo "== --jobs $1 --threads-per-job $2"
  "$tf" batch "$out/jobs.jsonl" -o "$out/out_$1x$2" --jobs "$1" --threads-per-job "$2" -q --report "$out/r_$1x$2.json" || true
  $py -c "import json,statistics,sys; r=json.load(open(sys.argv[1])); s=[j['seconds'] for j in r['results'] if j['status']=='ok']; print(f'median ok job {statistics.median(s):.2f} s, wall {r[\"seconds\"][\"wall\"]:.1f} s')" "$out/r_$1x$2.json"
done
echo "== rerun (--jobs $c): every finished job skipped"
"$tf" batch "$out/jobs.jsonl" -o "$out/out_${c}x1" -q | tail -1 || true
