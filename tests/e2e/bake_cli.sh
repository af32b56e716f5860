#!/usr/bin/env bash
# texforge bake end to end: the bundled Spot (its texture, normals, AO, height) onto a fresh atlas,
# written as a map folder, a GLB and an OBJ; the JSON report; bad input (clear one-line errors,
# exit 1, no output left behind); with ../shared, the Stanford bunny baked onto itself.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
src="$TEXFORGE_SOURCE_DIR"
shared="${TEXFORGE_SHARED_DATA:-$src/../shared/data}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
die() { echo "FAIL: $*"; fail=1; }
py=/usr/bin/python3
[ -x "$py" ] || py=python3

spot="$src/data/spot/spot.obj"
"$TEXFORGE" unwrap "$spot" -o "$tmp/low.obj" -q || { echo "FAIL: unwrap"; exit 1; }

# 1. Folder output, every map, report.
"$TEXFORGE" bake --high "$spot" --low "$tmp/low.obj" -o "$tmp/maps" --resolution 128 --samples 4 --ao-rays 16 \
  --maps normal,object-normal,ao,height,position,curvature,thickness,color --report "$tmp/r.json" \
  --coverage "$tmp/cov.png" -q || die "bake to a folder"
for m in normal object-normal ao height position curvature thickness color; do
  [ -s "$tmp/maps/$m.png" ] || die "map $m.png missing"
done
[ -s "$tmp/cov.png" ] || die "coverage mask missing"
"$py" - "$tmp" <<'PY' || fail=1
import json, struct, sys, zlib
tmp = sys.argv[1]
r = json.load(open(f"{tmp}/r.json"))
ok = True
def check(cond, what):
    global ok
    if not cond:
        print("FAIL:", what); ok = False
check(r["resolution"] == 128 and r["samples"] == 4, "report options")
check(r["covered_texels"] > 3000, f"covered texels {r['covered_texels']}")
check(r["miss_fraction"] < 0.01, f"spot onto itself misses {r['miss_fraction']}")
check(len(r["maps"]) == 8, "8 maps reported")
def png_info(path):
    b = open(path, "rb").read()
    assert b[:8] == b"\x89PNG\r\n\x1a\n", path
    w, h, depth, ctype = struct.unpack(">IIBB", b[16:26])
    return w, h, depth, ctype
for m in r["maps"]:
    w, h, depth, ctype = png_info(m["file"])
    check((w, h) == (128, 128), f"{m['map']} size {w}x{h}")
    want_depth = 16 if m["map"] in ("height", "position", "thickness") else 8
    check(depth == want_depth, f"{m['map']} bit depth {depth}")
hm = [m for m in r["maps"] if m["map"] == "height"][0]
check(abs(hm["value_min"]) < 1e-3 and abs(hm["value_max"]) < 1e-3, f"height of Spot onto itself {hm['value_min']}..{hm['value_max']}")
sys.exit(0 if ok else 1)
PY

# Float maps as OpenEXR.
"$TEXFORGE" bake --high "$spot" --low "$tmp/low.obj" -o "$tmp/exr" --resolution 64 --maps height,position --format exr -q \
  || die "bake to exr"
for m in height position; do
  [ "$(head -c 4 "$tmp/exr/$m.exr" | od -An -tx1 | tr -d ' ')" = "762f3101" ] || die "$m.exr is not an OpenEXR file"
done

# 2. GLB and OBJ with the maps attached.
"$TEXFORGE" bake --high "$spot" --low "$tmp/low.obj" -o "$tmp/baked.glb" --resolution 128 --maps normal,ao,color --ao-rays 8 -q \
  || die "bake to glb"
"$TEXFORGE" info "$tmp/baked.glb" > "$tmp/info.txt" || die "info baked.glb"
grep -q "tangents" "$tmp/info.txt" || die "baked.glb has no tangents"
[ "$(grep -c "texture (embedded" "$tmp/info.txt")" -eq 3 ] || die "baked.glb should embed 3 textures: $(cat "$tmp/info.txt")"
"$TEXFORGE" bake --high "$spot" --low "$tmp/low.obj" -o "$tmp/obj/baked.obj" --resolution 64 --maps normal,ao,color,height --ao-rays 4 -q \
  || die "bake to obj"
for k in "norm baked_normal.png" "map_ao baked_ao.png" "map_Kd baked_color.png"; do
  grep -q "^$k" "$tmp/obj/baked.mtl" || die "baked.mtl lacks '$k'"
done
[ -s "$tmp/obj/baked_height.png" ] || die "height map beside the OBJ missing"
# A low-poly without UVs is unwrapped on the fly.
"$TEXFORGE" convert "$spot" -o "$tmp/nouv.off" -q
"$TEXFORGE" bake --high "$spot" --low "$tmp/nouv.off" -o "$tmp/nouv.glb" --resolution 64 --json > "$tmp/nouv.json" || die "bake a low without UVs"
grep -q '"low_unwrapped": true' "$tmp/nouv.json" || die "low without UVs not reported as unwrapped"
# ... and with a folder output the unwrapped low mesh the maps belong to is written beside them
# (said on stderr and in the report), with an MTL that uses the maps.
"$TEXFORGE" bake --high "$spot" --low "$tmp/nouv.off" -o "$tmp/nouvdir" --resolution 64 --maps normal,ao --ao-rays 4 \
  --report "$tmp/nouvdir.json" 2> "$tmp/nouvdir.err" || die "bake a low without UVs to a folder"
grep -q "nouvdir/nouv_unwrapped.obj: the unwrapped low-poly mesh" "$tmp/nouvdir.err" || die "unwrapped low not announced: $(cat "$tmp/nouvdir.err")"
grep -q '"unwrapped_low_mesh": ".*nouvdir/nouv_unwrapped.obj"' "$tmp/nouvdir.json" || die "unwrapped low not in the report"
grep -q "^norm normal.png" "$tmp/nouvdir/nouv_unwrapped.mtl" && grep -q "^map_ao ao.png" "$tmp/nouvdir/nouv_unwrapped.mtl" \
  || die "nouv_unwrapped.mtl does not use the maps: $(cat "$tmp/nouvdir/nouv_unwrapped.mtl")"
"$TEXFORGE" stats "$tmp/nouvdir/nouv_unwrapped.obj" --json > "$tmp/nouvdir_stats.json" || die "the unwrapped low has no UVs"

# 3. Bad input: one line naming the problem, nothing written; exit 1 for bad data, 2 for bad
# options (refused before any input is read: a usage hint may follow the error line).
expect_error() {  # expect_error RC PATTERN OUTPUT ARGS...
  local want=$1 pattern=$2 out=$3; shift 3
  "$TEXFORGE" bake "$@" -o "$out" -q > "$tmp/stdout" 2> "$tmp/stderr"
  local rc=$?
  [ $rc -eq "$want" ] || die "bake $* exited $rc (expected $want)"
  head -n 1 "$tmp/stderr" | grep -q "^texforge: error: .*$pattern" || die "bake $*: error should mention '$pattern': $(cat "$tmp/stderr")"
  [ "$(grep -c 'texforge: error' "$tmp/stderr")" -eq 1 ] || die "bake $*: expected one error line: $(cat "$tmp/stderr")"
  [ "$want" -eq 2 ] || [ "$(wc -l < "$tmp/stderr")" -eq 1 ] || die "bake $*: expected a one-line error: $(cat "$tmp/stderr")"
  [ ! -e "$out" ] || die "bake $*: left output $out behind"
}
expect_error 1 "missing.obj" "$tmp/e1.glb" --high "$tmp/missing.obj" --low "$tmp/low.obj"
printf 'v 0 0 0\nf 1 2 3\n' > "$tmp/broken.obj"
expect_error 1 "broken.obj" "$tmp/e2.glb" --high "$tmp/broken.obj" --low "$tmp/low.obj"
expect_error 2 "unknown map 'shiny'" "$tmp/e3" --high "$spot" --low "$tmp/low.obj" --maps normal,shiny
expect_error 2 "square number" "$tmp/e4" --high "$spot" --low "$tmp/low.obj" --samples 3
expect_error 1 "cage" "$tmp/e5.glb" --high "$spot" --low "$tmp/low.obj" --cage "$src/tests/data/two_shapes.wrl"
expect_error 2 "\.glb, \.gltf or \.obj" "$tmp/e6.stl" --high "$spot" --low "$tmp/low.obj"

# 4. Real data: the bunny baked onto an unwrapped copy of itself (flat normal map, no misses).
bunny="$shared/meshes/bunny/stanford-bunny.obj"
if [ -f "$bunny" ]; then
  "$TEXFORGE" bake --high "$bunny" --low "$bunny" -o "$tmp/bunny" --resolution 512 --report "$tmp/b.json" -q || die "bunny"
  "$py" -c "import json,sys; r=json.load(open('$tmp/b.json')); sys.exit(0 if r['miss_fraction'] < 0.001 and r['low_unwrapped'] else 1)" \
    || die "bunny onto itself: $(cat "$tmp/b.json")"
else
  echo "note: $bunny absent; real-data case skipped"
fi
exit $fail
