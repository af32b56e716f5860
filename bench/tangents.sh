#!/usr/bin/env bash
# compute_tangents vs Blender 3.4's MikkTSpace (Mesh.calc_tangents), run by hand (not in CI).
#   bench/tangents.sh [OBJ...]
# 1. builds texforge_core in build/ (Release) and bench/tangents_compare.cpp against it,
# 2. per mesh: bench/blender_tangents.py dumps Blender's corners (positions, uvs, its smooth loop
#    normals, tangents, signs); with the 'mirror' variant the x < 0 half's uvs are reflected first,
# 3. tangents_compare runs compute_tangents on the same corner values and prints per-corner angle
#    and sign agreement (exit 1 on any corner > 1 degree off or any sign mismatch),
# 4. times compute_tangents / compute_normals on $COPIES (15) copies of the last mesh side by side.
# Meshes without uvs get Blender's Smart UV Project. Default: spot (its own atlas), bunny, camel,
# max-planck from ../shared/data.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${BENCH_OUT:-/tmp/texforge-tangents-bench}"
blender="${BLENDER:-/usr/bin/blender}"
copies="${COPIES:-15}"
data="${TEXFORGE_SHARED_DATA:-../shared/data}/meshes"
[ -d "$data" ] || data=/work/shared/data/meshes
meshes=("$@")
if [ ${#meshes[@]} -eq 0 ]; then
  meshes=("$data/spot/spot_triangulated.obj" "$data/camel/camel_b.obj" "$data/max-planck/decimated-max.obj"
          "$data/bunny/stanford-bunny.obj")
fi
mkdir -p "$out"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build --target texforge_core -j2 > /dev/null
c++ -std=c++20 -O2 -Isrc bench/tangents_compare.cpp build/src/core/libtexforge_core.a -o "$out/tangents_compare"
status=0
last=
for m in "${meshes[@]}"; do
  name=$(basename "$m" .obj)
  for variant in plain mirror; do
    dump="$out/$name-$variant.txt"
    "$blender" -b --factory-startup --python bench/blender_tangents.py -- "$m" "$dump" \
      $([ $variant = mirror ] && echo mirror) > "$out/$name-$variant.log" 2>&1
    "$out/tangents_compare" "$dump" || status=1
    last=$dump
  done
done
"$out/tangents_compare" "$last" "$copies" | tail -1
exit $status
