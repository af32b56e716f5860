#!/usr/bin/env bash
# texforge batch throughput (run by hand, not in CI):
#   bench/batch_throughput.sh [N] [WORKERS]       (defaults: 100 jobs, nproc workers)
# N small unwrap jobs (data/spot, 5,856 triangles, --resolution 256, each with its own id) run
#   1. by `texforge batch MANIFEST -o OUT --jobs WORKERS --threads-per-job 1` (in-process pool),
#   2. as N `texforge unwrap` processes from a shell loop, WORKERS at a time (xargs -P, --threads 1),
#   3. both again with one worker (--jobs 1 / xargs -P 1): per-job overhead of a process vs in-process,
# each mode $RUNS times (default 3), the median wall time reported. Prints jobs/s, jobs/s per core
# and the per-job time, and the difference per job between the process loop and the pool.
# Env: TEXFORGE (default build/texforge), BENCH_OUT (default /tmp/texforge-batch-bench), RUNS.
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-100}
W=${2:-$(nproc)}
RUNS=${RUNS:-3}
tf=$(realpath "${TEXFORGE:-build/texforge}")
out=${BENCH_OUT:-/tmp/texforge-batch-bench}
rm -rf "$out" && mkdir -p "$out/in"
cp data/spot/spot.obj "$out/in/spot.obj"
for i in $(seq -w 1 "$N"); do
  echo "{\"id\": \"u$i\", \"command\": \"unwrap\", \"inputs\": {\"input\": \"spot.obj\"}, \"options\": {\"resolution\": 256}}"
done >"$out/in/jobs.jsonl"

now() { date +%s.%N; }
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

pool() {  # WORKERS -> wall seconds
  rm -rf "$out/pool"
  local t0; t0=$(now)
  "$tf" batch "$out/in/jobs.jsonl" -o "$out/pool" --jobs "$1" --threads-per-job 1 -q --report "$out/pool.json" >/dev/null
  echo "$(now) - $t0" | bc
}
loop() {  # WORKERS -> wall seconds
  rm -rf "$out/loop" && mkdir -p "$out/loop"
  local t0; t0=$(now)
  seq -w 1 "$N" | xargs -P "$1" -I{} "$tf" unwrap "$out/in/spot.obj" -o "$out/loop/u{}.glb" --resolution 256 --threads 1 -q
  echo "$(now) - $t0" | bc
}

echo "texforge batch throughput: $N unwrap jobs (spot, --resolution 256), $(nproc) cores, load $(cut -d' ' -f1 /proc/loadavg)"
declare -A wall
for mode in "pool $W" "loop $W" "pool 1" "loop 1"; do
  set -- $mode
  times=()
  for _ in $(seq "$RUNS"); do times+=("$($1 "$2")"); done
  wall[$1$2]=$(median "${times[@]}")
  jobs_s=$(echo "scale=3; $N / ${wall[$1$2]}" | bc)
  per_core=$(echo "scale=3; $N / ${wall[$1$2]} / $2" | bc)
  per_job=$(echo "scale=1; 1000 * ${wall[$1$2]} * $2 / $N" | bc)
  printf '%-5s workers %-3s wall %7.2f s (runs: %s)  %6s jobs/s  %6s jobs/s/worker  %6s ms per job per worker\n' \
    "$1" "$2" "${wall[$1$2]}" "${times[*]}" "$jobs_s" "$per_core" "$per_job"
done
# The same outputs: the loop's GLBs and the pool's model.glb byte for byte (first job).
cmp -s "$out/loop/u$(seq -w 1 "$N" | head -1).glb" "$out/pool/u$(seq -w 1 "$N" | head -1)/model.glb" \
  && echo "outputs: pool and loop GLBs identical" || echo "outputs: pool and loop GLBs DIFFER"
echo "per-job overhead of a process over in-process (1 worker): $(echo "scale=1; 1000 * (${wall[loop1]} - ${wall[pool1]}) / $N" | bc) ms"
echo "job time inside the pool (median of the jobs' own seconds, 1 worker):" \
  "$(/usr/bin/python3 -c "import json,statistics,sys; r=json.load(open(sys.argv[1])); print(round(1000*statistics.median(j['seconds'] for j in r['results']),1), 'ms')" "$out/pool.json")"
