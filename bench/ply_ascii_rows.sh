#!/usr/bin/env bash
# Cost of reading ascii PLY record by record (issue 17: a row is one line, checked for too few /
# too many values) against a build without the check: a 1001x1001-vertex grid, 2M triangles,
# 72 MB of ascii PLY, read and written as binary STL; median of RUNS wall times per binary.
# bench/ply_ascii_rows.sh NEW_TEXFORGE OLD_TEXFORGE [RUNS]
set -eu
new=$1 old=$2 runs=${3:-5}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
/usr/bin/python3 - "$tmp/grid.ply" <<'PY'
import sys
n = 1000
with open(sys.argv[1], "w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
            "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % ((n + 1) ** 2, 2 * n * n))
    f.write("".join("%.6f %.6f %.6f\n" % (i / n, j / n, ((i * 7 + j * 13) % 17) / 170.0) for j in range(n + 1) for i in range(n + 1)))
    rows = []
    for j in range(n):
        for i in range(n):
            a = j * (n + 1) + i
            rows.append("3 %d %d %d\n3 %d %d %d\n" % (a, a + 1, a + n + 2, a, a + n + 2, a + n + 1))
    f.write("".join(rows))
PY
for r in $(seq "$runs"); do  # interleaved, so load from other processes hits both alike
  for b in "$new" "$old"; do
    /usr/bin/time -f "%e" "$b" convert "$tmp/grid.ply" -o "$tmp/o.stl" -q 2>>"$tmp/$(basename "$(dirname "$(dirname "$b")")").t"
  done
done
for f in "$tmp"/*.t; do
  printf '%s: median %s s of %s runs\n' "$(basename "$f" .t)" "$(sort -n "$f" | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')" "$runs"
done
