#!/usr/bin/env bash
# Render benchmark (run by hand): texforge render on the bundled Spot (5,856 faces, 1024^2 texture)
# at 1024x1024, every shading mode and sample count, 1 thread and all threads; then 24 turntable
# frames at 512x512 (what the capture sample uses).   bench/render.sh [RUNS]
# Reported: the library's render time (the JSON report's per-view "seconds": setup + raster +
# shading + resolve, no file I/O), min and median of RUNS (default 7) fresh processes.
set -eu
cd "$(dirname "$0")/.."
tf="${TEXFORGE:-build/texforge}"
runs="${1:-7}"
spot=data/spot/spot.obj
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
stats() { sort -n | awk '{ a[NR] = $1 } END { printf "min %7.2f ms  median %7.2f ms", a[1] * 1000, a[int((NR + 1) / 2)] * 1000 }'; }
seconds() { python3 -c 'import json,sys; print(json.load(sys.stdin)["per_view"][0]["seconds"])'; }
echo "texforge render, Spot, 1024x1024, $(nproc) cores, load $(cut -d' ' -f1 /proc/loadavg)"
for threads in 1 0; do
  for shading in textured shaded normals mask; do
    for samples in 1 4 16; do
      t=$(for i in $(seq "$runs"); do
        "$tf" render "$spot" -o "$out/x.png" --size 1024x1024 --view 30,20 --shading "$shading" --samples "$samples" \
          --threads "$threads" --json | seconds
      done | stats)
      printf "threads %-3s %-9s samples %-2s %s\n" "$([ "$threads" = 0 ] && echo all || echo 1)" "$shading" "$samples" "$t"
    done
  done
done
python3 - "$tf" "$spot" "$out" "$runs" <<'PY'
import json, subprocess, sys, time
tf, spot, out, runs = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
walls, renders = [], []
for _ in range(runs):
    t = time.perf_counter()
    r = json.loads(subprocess.run([tf, "render", spot, "--turntable", "24", "--frames", f"{out}/frames", "--size", "512x512",
                                   "--samples", "4", "--json"], check=True, capture_output=True, text=True).stdout)
    walls.append(time.perf_counter() - t)
    renders.append(r["seconds"]["render"])
walls.sort(); renders.sort()
print(f"turntable 24 frames 512x512 x4 (all threads): render min {renders[0]*1000:.1f} ms, median {renders[len(renders)//2]*1000:.1f} ms; "
      f"whole command incl. PNG + cameras.json min {walls[0]:.2f} s")
PY
