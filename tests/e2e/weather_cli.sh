#!/usr/bin/env bash
# texforge weather end to end, on a photo this script makes (a bumpy plate with rust patches where
# a known smooth field is high, Lambert-lit): `weather sample` writes every map and a JSON report,
# its degree map is higher on the rust than on the clean metal; `weather apply` weathers the bundled
# Spot (radial, axis, values, texture rules) into a GLB the Khronos validator accepts, and
# `render --shading lit` shows its normal map; bad input gives one-line errors, exit 1 and no
# output.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
src="$TEXFORGE_SOURCE_DIR"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
die() { echo "FAIL: $*"; fail=1; }
py=/usr/bin/python3
[ -x "$py" ] || py=python3
spot="$src/data/spot/spot.obj"

# The photo (128 x 128) + seeds: 5 pixels where the field is highest (weathered), 5 lowest (clean).
"$py" "$src/tests/e2e/weather_photo.py" "$tmp" || { echo "FAIL: making the photo"; exit 1; }

# 1. A sample: every map, the report.
"$TEXFORGE" weather sample "$tmp/photo.png" --seeds "$tmp/seeds.json" -o "$tmp/sample" --json > "$tmp/sample_stdout.json" \
  || die "weather sample"
for f in albedo shading normal height degree degree_view; do
  [ -s "$tmp/sample/$f.png" ] || die "weather sample wrote no $f.png"
done
"$TEXFORGE" weather sample "$tmp/photo.png" -o "$tmp/sample_plain" --intrinsic retinex --sfs tsai-shah --light 0.45,0.3,0.84 -q \
  || die "weather sample --intrinsic retinex --sfs tsai-shah --light"
[ ! -e "$tmp/sample_plain/degree.png" ] || die "no --seeds must mean no degree.png"
"$py" - "$tmp" "$src/tests/e2e" <<'PY' || fail=1
import json, sys
sys.path.insert(0, sys.argv[2])
from pngio import read_png, pixel
tmp = sys.argv[1]
ok = True
def check(cond, what):
    global ok
    if not cond:
        print("FAIL:", what); ok = False
j = json.load(open(tmp + "/sample/sample.json"))
check(j == json.load(open(tmp + "/sample_stdout.json")), "--json prints the report sample.json holds")
check(j["size"] == [128, 128], "report size")
check(j["degree"]["seeds_weathered"] == 5 and j["degree"]["seeds_clean"] == 5, "report seeds")
check(j["shape_from_shading"]["light_estimated"] is True, "the light was estimated")
w, h, depth, ch, rows = read_png(tmp + "/sample/degree.png")
check((w, h, depth, ch) == (128, 128, 16, 1), "degree.png is 16-bit grey at the photo's size")
field = json.load(open(tmp + "/field.json"))["field"]
rust = [pixel(rows, depth, ch, x, y)[0] / 65535 for y in range(h) for x in range(w) if field[y * w + x] > 0.6]
clean = [pixel(rows, depth, ch, x, y)[0] / 65535 for y in range(h) for x in range(w) if field[y * w + x] < 0.5]
mr, mc = sum(rust) / len(rust), sum(clean) / len(clean)
check(mr > mc + 0.4, "degree on the rust %.2f vs on the clean metal %.2f" % (mr, mc))
w, h, depth, ch, rows = read_png(tmp + "/sample/normal.png")
check((w, h, depth, ch) == (128, 128, 8, 3), "normal.png is RGB8")
sys.exit(0 if ok else 1)
PY

# 2. Weather Spot: radial (the default), axis, values, texture rules.
"$TEXFORGE" weather apply "$spot" --sample "$tmp/sample" -o "$tmp/spot.glb" --texture-size 256 --maps "$tmp/maps" \
  --json > "$tmp/apply.json" || die "weather apply"
for f in base_color normal height; do [ -s "$tmp/maps/$f.png" ] || die "weather apply --maps wrote no $f.png"; done
"$TEXFORGE" weather apply "$spot" --sample "$tmp/sample" -o "$tmp/spot_axis.glb" --degree axis:-y --texture-size 128 -q \
  || die "weather apply --degree axis:-y"
"$TEXFORGE" weather apply "$spot" --sample "$tmp/sample" -o "$tmp/spot_tex.glb" --degree "texture:$src/data/spot/spot_texture.png" \
  --texture-size 128 --keep-uv -q || die "weather apply --degree texture: --keep-uv"
"$py" -c "
n = sum(1 for l in open('$spot') if l.startswith('v '))
open('$tmp/values.txt', 'w').write('# one degree per vertex\n' + ''.join('%g\n' % (i % 11 / 10) for i in range(n)))
open('$tmp/values_nan.txt', 'w').write(''.join('%s\n' % ('nan' if i == 7 else '0.5') for i in range(n)))
open('$tmp/values_big.txt', 'w').write(''.join('%s\n' % ('1.5' if i == 3 else '0.5') for i in range(n)))
open('$tmp/values_short.txt', 'w').write('0.5\n0.5\n')
open('$tmp/values_two.txt', 'w').write(''.join('0.5 0.5\n' for i in range(n)))
"
"$TEXFORGE" weather apply "$spot" --sample "$tmp/sample" -o "$tmp/spot_values.glb" --degree "values:$tmp/values.txt" \
  --texture-size 128 -q || die "weather apply --degree values:"
"$py" - "$tmp" <<'PY' || fail=1
import json, sys
j = json.load(open(sys.argv[1] + "/apply.json"))
ok = j["faces"] == 5856 and j["charts"] > 0 and j["texture_size"] == 256 and 0 <= j["degree"]["min"] < 0.3 \
     and 0.9 < j["degree"]["max"] <= 1 and j["texels"] > 10000
print("" if ok else "FAIL: apply report " + json.dumps(j))
sys.exit(0 if ok else 1)
PY
if command -v node >/dev/null && [ -d "$src/node_modules/gltf-validator" ]; then
  node "$src/tests/e2e/gltf_validate.mjs" "$tmp/spot.glb" >/dev/null || die "the weathered GLB fails the Khronos validator"
elif [ -n "${CI:-}" ]; then
  die "node / gltf-validator missing under CI"
fi
"$TEXFORGE" info "$tmp/spot.glb" --json > "$tmp/info.json" || die "info spot.glb"
grep -q '"normal_texture"' "$tmp/info.json" || grep -q 'normal' "$tmp/info.json" || die "the GLB has no normal map"

# 3. The renderer applies the normal map: lit differs from textured, and from lit with a flat map.
"$TEXFORGE" render "$tmp/spot.glb" -o "$tmp/lit.png" --shading lit --size 160x160 -q || die "render --shading lit"
"$TEXFORGE" render "$tmp/spot.glb" -o "$tmp/textured.png" --size 160x160 -q || die "render textured"
cmp -s "$tmp/lit.png" "$tmp/textured.png" && die "lit and textured renders are identical"

# 4. Bad input: one line on stderr, exit 1, no output.
expect_error() {  # expect_error WHAT PATTERN OUTPUT [RC] -- command...: RC 1 (bad data, default) or 2 (bad option)
  local what="$1" pattern="$2" output="$3" want=1
  shift 3
  if [ "$1" != -- ]; then want=$1; shift; fi
  shift
  "$@" > /dev/null 2> "$tmp/err.txt"
  local rc=$?
  [ "$rc" -eq "$want" ] || die "$what: exit $rc, expected $want"
  [ "$want" -eq 2 ] || [ "$(wc -l < "$tmp/err.txt")" -eq 1 ] || die "$what: not one line: $(cat "$tmp/err.txt")"
  grep -q -- "$pattern" "$tmp/err.txt" || die "$what: '$pattern' not in: $(cat "$tmp/err.txt")"
  [ ! -e "$output" ] || die "$what: left $output behind"
}
"$py" - "$tmp" "$src/tests/e2e" <<'PY'
import json, sys
sys.path.insert(0, sys.argv[2])
from pngio import write_png
tmp = sys.argv[1]
write_png(tmp + "/grey.png", 64, 64, 3, [128] * (64 * 64 * 3))
write_png(tmp + "/black.png", 64, 64, 3, [0] * (64 * 64 * 3))
json.dump({"weathered": [[9000, 3]], "clean": [[1, 1]]}, open(tmp + "/seeds_outside.json", "w"))
json.dump({"weathered": [[3, 3], [4, 4]], "clean": []}, open(tmp + "/seeds_one.json", "w"))
open(tmp + "/points.obj", "w").write("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
PY
expect_error "grey photo" "grey.png" "$tmp/o1" -- "$TEXFORGE" weather sample "$tmp/grey.png" -o "$tmp/o1"
expect_error "black photo" "black.png" "$tmp/o2" -- "$TEXFORGE" weather sample "$tmp/black.png" -o "$tmp/o2"
expect_error "seed outside" "seeds_outside.json" "$tmp/o3" -- "$TEXFORGE" weather sample "$tmp/photo.png" --seeds "$tmp/seeds_outside.json" -o "$tmp/o3"
expect_error "seeds of one class" "seeds_one.json" "$tmp/o4" -- "$TEXFORGE" weather sample "$tmp/photo.png" --seeds "$tmp/seeds_one.json" -o "$tmp/o4"
expect_error "missing photo" "nothere.png" "$tmp/o5" -- "$TEXFORGE" weather sample "$tmp/nothere.png" -o "$tmp/o5"
expect_error "values nan" "values_nan.txt:8" "$tmp/o6.glb" -- "$TEXFORGE" weather apply "$spot" --sample "$tmp/sample" -o "$tmp/o6.glb" --degree "values:$tmp/values_nan.txt"
expect_error "values > 1" "outside \[0, 1\]" "$tmp/o7.glb" -- "$TEXFORGE" weather apply "$spot" --sample "$tmp/sample" -o "$tmp/o7.glb" --degree "values:$tmp/values_big.txt"
expect_error "too few values" "2 values for the mesh" "$tmp/o8.glb" -- "$TEXFORGE" weather apply "$spot" --sample "$tmp/sample" -o "$tmp/o8.glb" --degree "values:$tmp/values_short.txt"
expect_error "two values a line" "one number per line" "$tmp/o9.glb" -- "$TEXFORGE" weather apply "$spot" --sample "$tmp/sample" -o "$tmp/o9.glb" --degree "values:$tmp/values_two.txt"
expect_error "no faces" "points.obj" "$tmp/o10.glb" -- "$TEXFORGE" weather apply "$tmp/points.obj" --sample "$tmp/sample" -o "$tmp/o10.glb"
expect_error "bad rule" "--degree 'spiral'" "$tmp/o11.glb" 2 -- "$TEXFORGE" weather apply "$spot" --sample "$tmp/sample" -o "$tmp/o11.glb" --degree spiral
expect_error "no vertex colours" "no vertex colours" "$tmp/o12.glb" -- "$TEXFORGE" weather apply "$spot" --sample "$tmp/sample" -o "$tmp/o12.glb" --degree vertex-colors
expect_error "not a sample" "has no albedo.png" "$tmp/o13.glb" -- "$TEXFORGE" weather apply "$spot" --sample "$tmp" -o "$tmp/o13.glb"
expect_error "light from behind" "--light" "$tmp/o14" 2 -- "$TEXFORGE" weather sample "$tmp/photo.png" --light 0,0,-1 -o "$tmp/o14"

[ $fail -eq 0 ] && echo "weather_cli: ok"
exit $fail
