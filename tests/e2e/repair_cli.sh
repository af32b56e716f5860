#!/usr/bin/env bash
# texforge repair end to end: a broken OBJ written here (a hole, a flipped face, a duplicate, a
# degenerate face, an isolated vertex, a speck pinched onto a corner) -> a closed two-manifold
# cube (checked by `texforge info --json`), the JSON report's counts, the summary, and bad input
# (one-line errors, exit 1, nothing written).
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
die() { echo "FAIL: $*"; fail=1; }
py=/usr/bin/python3
[ -x "$py" ] || py=python3

# A unit cube (12 triangles) with: face 0 1 5 missing (a 3-edge hole), face 2 3 7 flipped,
# face 0 2 1 repeated, a face with a repeated vertex, vertex 9 unused, and a far triangle on
# vertices 1 9 10 (0-based: a bowtie at corner 1 and a one-face component).
cat > "$tmp/broken.obj" <<'OBJ'
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
v 5 5 5
v 3 0 0
v 3 1 0
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 6 5
f 2 3 7
f 2 7 6
f 3 8 4
f 3 8 7
f 4 1 5
f 4 5 8
f 1 2 3
f 1 1 2
f 2 10 11
OBJ
"$TEXFORGE" repair "$tmp/broken.obj" -o "$tmp/fixed.ply" --min-component-faces 2 --report "$tmp/r.json" > "$tmp/out" 2> "$tmp/err" \
  || die "repair: $(cat "$tmp/err")"
grep -q "holes filled flat" "$tmp/out" || die "summary lacks the hole: $(cat "$tmp/out")"
grep -q "closed two-manifold" "$tmp/out" || die "summary lacks the result: $(cat "$tmp/out")"
"$TEXFORGE" info "$tmp/fixed.ply" --json > "$tmp/info.json" || die "info on the result"
"$py" - "$tmp/r.json" "$tmp/info.json" <<'PY' || fail=1
import json, sys
r, i = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
ok = True
def check(cond, what):
    global ok
    if not cond:
        print("FAIL:", what); ok = False
want = {"degenerate_faces": 1, "duplicate_faces": 1, "unreferenced_vertices": 1, "nonmanifold_vertices": 1,
        "nonmanifold_edges": 0, "flipped_faces": 1, "components_removed": 1, "faces_removed_in_components": 1,
        "faces_added": 1, "closed_manifold": True, "manifold": True, "boundary_loops": 0}
for k, v in want.items():
    check(r.get(k) == v, f"report {k} = {r.get(k)} (want {v})")
check(r["holes"]["found"] == 1 and r["holes"]["filled_flat"] == 1 and r["holes"]["left_open"] == 0, f"holes {r['holes']}")
check(r["faces"] == {"before": 14, "after": 12} and r["vertices"] == {"before": 11, "after": 8}, f"sizes {r['faces']} {r['vertices']}")
check(r["seconds"]["total"] >= 0 and "holes" in r["seconds"], "seconds")
for k in ("boundary_edges", "non_manifold_edges", "non_manifold_vertices", "misoriented_edges", "degenerate_faces",
          "duplicate_faces", "unreferenced_vertices"):
    check(i[k] == 0, f"info {k} = {i[k]}")
check(i["triangles"] == 12 and i["components"] == 1 and i["genus"] == [0], f"info {i['triangles']} {i['components']} {i['genus']}")
sys.exit(0 if ok else 1)
PY
# --json prints the report only; --quiet prints nothing; --no-orient keeps the flipped face.
"$TEXFORGE" repair "$tmp/broken.obj" -o "$tmp/j.obj" --json > "$tmp/j.json" 2>/dev/null || die "repair --json"
"$py" -c "import json,sys; d=json.load(open(sys.argv[1])); sys.exit(0 if d['holes']['found'] >= 1 else 1)" "$tmp/j.json" \
  || die "--json output is not the report: $(head -c 300 "$tmp/j.json")"
"$TEXFORGE" repair "$tmp/broken.obj" -o "$tmp/q.obj" --quiet > "$tmp/q.out" 2>/dev/null || die "repair --quiet"
[ ! -s "$tmp/q.out" ] || die "--quiet printed: $(cat "$tmp/q.out")"
"$TEXFORGE" repair "$tmp/broken.obj" -o "$tmp/n.obj" --no-orient --max-hole-edges 0 --json > "$tmp/n.json" 2>"$tmp/n.err" || die "--no-orient"
"$py" -c "import json,sys; d=json.load(open(sys.argv[1])); sys.exit(0 if d['flipped_faces'] == 0 and d['holes']['left_open'] >= 1 else 1)" \
  "$tmp/n.json" || die "--no-orient / --max-hole-edges 0: $(cat "$tmp/n.json")"
grep -q "holes left open" "$tmp/n.err" || die "no warning for holes left open: $(cat "$tmp/n.err")"
# Corner attributes are dropped with a warning.
"$TEXFORGE" repair "$TEXFORGE_SOURCE_DIR/data/spot/spot.obj" -o "$tmp/spot.obj" -q 2> "$tmp/spot.err" || die "repair spot"
grep -q "dropped per-corner attributes.*uv" "$tmp/spot.err" || die "no warning for dropped UVs: $(cat "$tmp/spot.err")"

# Bad input: one line naming the problem, exit 1, nothing on stdout, no output file.
expect_error() {  # expect_error PATTERN INPUT OUTPUT [RC]: RC 1 (bad data, default) or 2 (bad option)
  local want=${4:-1}
  "$TEXFORGE" repair "$2" -o "$3" > "$tmp/stdout" 2> "$tmp/stderr"
  local rc=$?
  [ $rc -eq "$want" ] || die "repair $2 exited $rc (expected $want)"
  head -n 1 "$tmp/stderr" | grep -q "$1" || die "repair $2: error should mention '$1': $(cat "$tmp/stderr")"
  [ "$want" -eq 2 ] || [ "$(wc -l < "$tmp/stderr")" -eq 1 ] || die "repair $2: expected a one-line error: $(cat "$tmp/stderr")"
  [ ! -s "$tmp/stdout" ] || die "repair $2: printed to stdout: $(cat "$tmp/stdout")"
  [ ! -e "$3" ] || die "repair $2: left output $3 behind"
}
expect_error "missing.obj" "$tmp/missing.obj" "$tmp/e1.obj"
printf 'v 0 0 0\nf 1 2 3\n' > "$tmp/parse.obj"
expect_error "parse.obj" "$tmp/parse.obj" "$tmp/e2.obj"
: > "$tmp/empty.obj"
expect_error "empty" "$tmp/empty.obj" "$tmp/e3.obj"
printf 'ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n' > "$tmp/zero.ply"
expect_error "empty mesh" "$tmp/zero.ply" "$tmp/e3b.obj"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\n' > "$tmp/cloud.obj"
expect_error "no faces" "$tmp/cloud.obj" "$tmp/e4.obj"
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n' > "$tmp/flat.obj"
expect_error "no faces left after repair" "$tmp/flat.obj" "$tmp/e5.obj"
expect_error "unknown output extension" "$tmp/broken.obj" "$tmp/e6.xyz" 2
exit $fail
