#!/usr/bin/env bash
# Read-speed benchmark: texforge vs tinyobjloader and assimp (run by hand, not in CI).
#   bench/io_read.sh [EXTRA_MESH_FILES...]
# 1. builds build-bench/ (Release, -DTEXFORGE_BENCH=ON) unless it exists,
# 2. generates a UV sphere of >= 1M triangles as OBJ (v/vt/vn), binary PLY, binary STL and ASCII
#    OFF into $BENCH_WORK (default /tmp/texforge-bench; reused when present),
# 3. reads each file RUNS times (default 5) with every library that supports the format, each
#    read in a fresh process, and prints a Markdown table: median ms, max peak-RSS growth, and the
#    ratio texforge vs the faster peer. A library that fails shows "error" instead of a number.
# Libraries/flags: see bench/io_read_bench.cpp (assimp: Triangulate, + JoinIdenticalVertices for
# OBJ, + DropNormals | JoinIdenticalVertices for STL; "assimp-nojoin" = Triangulate only, shown
# for OBJ/STL for reference, not used in the ratio).
set -uo pipefail
cd "$(dirname "$0")/.."
runs="${RUNS:-5}"
work="${BENCH_WORK:-/tmp/texforge-bench}"
triangles="${BENCH_TRIANGLES:-1000000}"
build=build-bench

if [ ! -x $build/bench/io_read_bench ]; then
  [ -f $build/build.ninja ] || cmake -S . -B $build -G Ninja -DCMAKE_BUILD_TYPE=Release -DTEXFORGE_BENCH=ON \
    -DTEXFORGE_TESTS=OFF >/dev/null || exit 1
fi
cmake --build $build --target io_read_bench >/dev/null || { echo "io_read.sh: build failed" >&2; exit 1; }
bench=$build/bench/io_read_bench

mkdir -p "$work"
if [ ! -f "$work/sphere.off" ] || [ "$(cat "$work/.triangles" 2>/dev/null)" != "$triangles" ]; then
  echo "generating test meshes in $work ..." >&2
  "$bench" --generate "$work" "$triangles" >&2 || exit 1
  echo "$triangles" >"$work/.triangles"
fi

libs_for() {
  case "${1##*.}" in
    obj) echo "texforge tinyobjloader assimp assimp-nojoin" ;;
    stl) echo "texforge assimp assimp-nojoin" ;;
    ply|off|gltf|glb) echo "texforge assimp" ;;  # assimp-nojoin would be the same call
    wrl) echo "texforge" ;;  # assimp 5.2 reads VRML 1/2 only through its X3D importer (not built)
    *) echo "texforge" ;;
  esac
}

results="$work/results.jsonl"
: >"$results"
files=("$work/sphere.obj" "$work/sphere.ply" "$work/sphere.stl" "$work/sphere.off" "$@")
for f in "${files[@]}"; do
  for lib in $(libs_for "$f"); do
    for ((i = 1; i <= runs; i++)); do
      # A crash or hang must not stop the benchmark: record it as an error.
      out=$(timeout 300 "$bench" "$lib" "$f" 2>/dev/null | tail -n 1)
      rc=$?
      if [ -z "$out" ] || ! grep -q '^{' <<<"$out"; then
        out="{\"lib\": \"$lib\", \"file\": \"$f\", \"error\": \"exit status $rc\"}"
      fi
      echo "$out" >>"$results"
      grep -q '"error"' <<<"$out" && break  # a reader that fails fails every time
    done
  done
done

python3 - "$results" <<'PY'
import json, os, statistics, sys
rows = {}
for line in open(sys.argv[1]):
    r = json.loads(line)
    rows.setdefault((r["file"], r["lib"]), []).append(r)
files = list(dict.fromkeys(f for f, _ in rows))
def summary(runs):
    ok = [r for r in runs if "error" not in r]
    if not ok:
        return None, runs[0]["error"]
    return {"ms": statistics.median(r["ms"] for r in ok), "rss": max(r["peak_rss_mb"] for r in ok),
            "base": max(r["baseline_rss_mb"] for r in ok), "v": ok[0]["vertices"], "t": ok[0]["triangles"],
            "n": len(ok)}, None
print("| file | library | median ms | peak RSS MB (+ baseline) | vertices | triangles | texforge speed-up | texforge RSS ratio |")
print("|---|---|---:|---:|---:|---:|---:|---:|")
for f in files:
    libs = [l for (ff, l) in rows if ff == f]
    s = {l: summary(rows[(f, l)]) for l in libs}
    peers = [l for l in libs if l in ("tinyobjloader", "assimp") and s[l][0]]
    best = min(peers, key=lambda l: s[l][0]["ms"]) if peers else None
    tf = s.get("texforge", (None, None))[0]
    for l in libs:
        d, err = s[l]
        name = os.path.basename(f)
        if d is None:
            msg = err.replace("|", "/")[:60]
            print(f"| {name} | {l} | error | error | | | | |")
            print(f"|  | | *{msg}* | | | | | |")
            continue
        ratio = rss_ratio = ""
        if l == "texforge" and best and tf:
            ratio = f"{s[best][0]['ms'] / tf['ms']:.2f}x vs {best}"
            rss_ratio = f"{tf['rss'] / s[best][0]['rss']:.2f}" if s[best][0]["rss"] > 0 else ""
        elif l == "texforge":
            ratio = "error" if not tf else "no peer"
        print(f"| {name} | {l} | {d['ms']:.1f} | {d['rss']:.1f} (+{d['base']:.0f}) | {d['v']} | {d['t']} | {ratio} | {rss_ratio} |")
print(f"\nspeed-up = median ms of the faster of tinyobjloader/assimp divided by texforge's (goal >= 2); "
      f"RSS ratio = texforge's peak-RSS growth / that peer's. {max(len(v) for v in rows.values())} runs each.")
PY
