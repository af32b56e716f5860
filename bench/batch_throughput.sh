#!/usr/bin/env bash
# texforge batch throughput (run by hand, not in CI):
#   bench/batch_throughput.sh [N] [WORKERS]       (defaults: 100 jobs, nproc workers)
# N small unwrap jobs (data/spot, 5,856 triangles, --resolution 256, each with its own id) run
#   1. by `texforge batch MANIFEST -o OUT --jobs WORKERS --threads-per-job 1` (in-process pool),
#   2. as N `texforge unwrap` processes from a shell loop, WORKERS at a time (xargs -P, --threads 1,
#      --report per job: batch always asks the command for its report, which for unwrap includes the
#      distortion measurement, ~25% of a spot unwrap),
#   3. both again with one worker (--jobs 1 / xargs -P 1): per-job overhead of a process vs in-process,
#   4. by texforge-dask on a LocalCluster of WORKERS processes (when the Python module was built),
# each mode $RUNS times (default 3), the median wall time reported. Prints jobs/s, jobs/s per core
# and the per-job time, and the difference per job between the process loop and the pool.
# Env: TEXFORGE (default build/texforge), BENCH_OUT (default /tmp/texforge-batch-bench), RUNS,
#      MESH=tiny (an 8-triangle octahedron instead of spot: the per-job overhead alone).
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-100}
W=${2:-$(nproc)}
RUNS=${RUNS:-3}
tf=$(realpath "${TEXFORGE:-build/texforge}")
out=${BENCH_OUT:-/tmp/texforge-batch-bench}
rm -rf "$out" && mkdir -p "$out/in"
if [ "${MESH:-spot}" = tiny ]; then
  # An octahedron (8 triangles): a job of a few milliseconds, so the per-job overhead shows.
  printf 'v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\nf 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n' >"$out/in/spot.obj"
else
  grep -v "^mtllib" data/spot/spot.obj >"$out/in/spot.obj"  # geometry + UVs only: no MTL, no texture to re-encode
fi
for i in $(seq -w 1 "$N"); do
  echo "{\"id\": \"u$i\", \"command\": \"unwrap\", \"inputs\": {\"input\": \"spot.obj\"}, \"options\": {\"resolution\": 256}}"
done >"$out/in/jobs.jsonl"

median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
# timed FILE CMD... -> FILE holds "wall cpu" (cpu = user + sys of the command and its children)
timed() { local f=$1; shift; /usr/bin/time -f "%e %U %S" -o "$f.t" "$@"; awk '{printf "%s %.2f\n", $1, $2 + $3}' "$f.t" >"$f"; }

pool() {  # WORKERS
  rm -rf "$out/pool"
  timed "$out/t" "$tf" batch "$out/in/jobs.jsonl" -o "$out/pool" --jobs "$1" --threads-per-job 1 -q --report "$out/pool.json" >/dev/null || true
}
dask() {  # WORKERS: texforge-dask on a LocalCluster of WORKERS processes (cluster start included)
  rm -rf "$out/dask"
  timed "$out/t" "$(dirname "$tf")/texforge-dask" "$out/in/jobs.jsonl" -o "$out/dask" --local "$1" -q >/dev/null || true
}
loop() {  # WORKERS
  rm -rf "$out/loop" && mkdir -p "$out/loop"
  timed "$out/t" xargs -P "$1" -I{} "$tf" unwrap "$out/in/spot.obj" -o "$out/loop/u{}.glb" --report "$out/loop/u{}.json" --resolution 256 --threads 1 -q < <(seq -w 1 "$N")
}

echo "texforge batch throughput: $N unwrap jobs (${MESH:-spot}, --resolution 256), $(nproc) cores, load $(cut -d' ' -f1 /proc/loadavg)"
declare -A wall cpu
modes=("pool $W" "loop $W" "pool 1" "loop 1")
[ -x "$(dirname "$tf")/texforge-dask" ] && modes+=("dask $W")  # the Python module was built
for mode in "${modes[@]}"; do
  set -- $mode
  walls=() cpus=()
  for _ in $(seq "$RUNS"); do
    $1 "$2"
    read -r w c <"$out/t"
    walls+=("$w") cpus+=("$c")
  done
  wall[$1$2]=$(median "${walls[@]}")
  cpu[$1$2]=$(median "${cpus[@]}")
  printf '%-5s workers %-3s wall %7.2f s (runs: %s)  %7.2f jobs/s  %6.1f ms wall per job x worker  cpu %7.2f s  %6.1f ms cpu per job\n' \
    "$1" "$2" "${wall[$1$2]}" "${walls[*]}" "$(echo "$N / ${wall[$1$2]}" | bc -l)" \
    "$(echo "1000 * ${wall[$1$2]} * $2 / $N" | bc -l)" "${cpu[$1$2]}" "$(echo "1000 * ${cpu[$1$2]} / $N" | bc -l)"
done
first=$(seq -w 1 "$N" | head -1)
cmp -s "$out/loop/u$first.glb" "$out/pool/u$first/model.glb" && echo "outputs: pool and loop GLBs identical" || echo "outputs: pool and loop GLBs DIFFER"
[ -d "$out/dask" ] && { cmp -s "$out/dask/u$first/model.glb" "$out/pool/u$first/model.glb" && echo "outputs: dask and pool GLBs identical" || echo "outputs: dask and pool GLBs DIFFER"; }
echo "per-job overhead of a process over in-process: wall $(echo "1000 * (${wall[loop1]} - ${wall[pool1]}) / $N" | bc -l | cut -c1-6) ms (1 worker)," \
  "cpu $(echo "1000 * (${cpu[loop1]} - ${cpu[pool1]}) / $N" | bc -l | cut -c1-6) ms"
echo "job time inside the pool (median of the jobs' own seconds, 1 worker):" \
  "$(/usr/bin/python3 -c "import json,statistics,sys; r=json.load(open(sys.argv[1])); print(round(1000*statistics.median(j['seconds'] for j in r['results']),1), 'ms')" "$out/pool.json")"
