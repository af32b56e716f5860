#!/usr/bin/env bash
# texforge optimize: a small textured mesh (the bundled Spot, 1024^2 PNG) -> web GLB: smaller,
# valid (Khronos gltf-validator), a sane JSON size report, --web on convert; bad input is one
# clear error with no output left behind. Validation skips (not fails) without gltf-validator.
. "${TEXFORGE_SOURCE_DIR:?}/tests/e2e/lib/common.sh"
need_validator note

"$TEXFORGE" convert "$src/data/spot/spot.obj" -o "$tmp/spot.glb" -q || { echo "FAIL: convert spot"; exit 1; }
# 1. GLB in, web preset, JSON report on stdout.
if ! "$TEXFORGE" optimize "$tmp/spot.glb" -o "$tmp/web.glb" --json >"$tmp/report.json" 2>"$tmp/log"; then
  echo "FAIL: optimize: $(cat "$tmp/log")"; exit 1
fi
check_valid "$tmp/web.glb"
python3 - "$tmp/report.json" "$tmp/spot.glb" "$tmp/web.glb" <<'PY' || fail=1
import json, os, sys
r = json.load(open(sys.argv[1]))
before, after = os.path.getsize(sys.argv[2]), os.path.getsize(sys.argv[3])
errs = []
if r["bytes_before"] != before: errs.append("bytes_before %d != file %d" % (r["bytes_before"], before))
if r["bytes_after"] != after: errs.append("bytes_after %d != file %d" % (r["bytes_after"], after))
if not after < before * 0.6: errs.append("web GLB %d not well below %d" % (after, before))
parts = {p["kind"]: p for p in r["parts"]}
g, img = parts.get("geometry"), parts.get("image")
if not g or not g["bytes_after"] < g["bytes_before"] / 2: errs.append("geometry not halved: %s" % g)
if not img or img["after"]["mime"] != "image/webp" or img["before"]["width"] != 1024: errs.append("image part: %s" % img)
if img and img["after"]["width"] > img["before"]["width"]: errs.append("texture upscaled")
for e in ("KHR_mesh_quantization", "EXT_meshopt_compression", "EXT_texture_webp"):
    if e not in r["extensions_used"]: errs.append("missing " + e)
if r["primitives_optimized"] < 1: errs.append("no primitive optimized")
for e in errs: print("FAIL: report:", e)
sys.exit(1 if errs else 0)
PY
# 2. OBJ in (read_mesh path), JPEG textures, archive preset, report file; text report on stderr.
"$TEXFORGE" optimize "$src/data/spot/spot.obj" -o "$tmp/jpeg.glb" --texture-format jpeg --texture-quality 80 \
  --report "$tmp/jpeg.json" 2>"$tmp/log" || { echo "FAIL: optimize obj: $(cat "$tmp/log")"; fail=1; }
grep -q "geometry" "$tmp/log" || { echo "FAIL: no text report: $(cat "$tmp/log")"; fail=1; }
grep -q '"image/jpeg"' "$tmp/jpeg.json" || { echo "FAIL: jpeg report: $(head -c 400 "$tmp/jpeg.json")"; fail=1; }
check_valid "$tmp/jpeg.glb"
"$TEXFORGE" optimize "$tmp/spot.glb" -o "$tmp/archive.glb" --preset archive -q || { echo "FAIL: archive preset"; fail=1; }
check_valid "$tmp/archive.glb"
"$TEXFORGE" optimize "$tmp/spot.glb" -o "$tmp/fallback.glb" --webp-fallback -q || { echo "FAIL: --webp-fallback"; fail=1; }
check_valid "$tmp/fallback.glb"
# 3. --web on a command that writes a GLB.
"$TEXFORGE" convert "$src/data/spot/spot.obj" -o "$tmp/convert_web.glb" --web -q || { echo "FAIL: convert --web"; fail=1; }
check_valid "$tmp/convert_web.glb"
"$TEXFORGE" info "$tmp/convert_web.glb" >/dev/null 2>"$tmp/log" || { echo "FAIL: info does not read the --web GLB: $(cat "$tmp/log")"; fail=1; }
# 4. Bad input: one line, non-zero, no output.
expect_error() {  # expected-substring, args...
  local want="$1"; shift
  rm -f "$tmp/bad.glb"
  "$TEXFORGE" optimize "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  if [ $rc -eq 0 ]; then echo "FAIL: optimize $* succeeded"; fail=1; return; fi
  head -n 1 "$tmp/err" | grep -q -- "$want" || { echo "FAIL: optimize $*: expected '$want', got: $(cat "$tmp/err")"; fail=1; }
  # One error line; a usage error (exit 2) may add the usage hint.
  [ "$(wc -l <"$tmp/err")" -le 1 ] || { [ $rc -eq 2 ] && [ "$(grep -c '^texforge: error' "$tmp/err")" -eq 1 ]; } ||
    { echo "FAIL: optimize $*: more than one line: $(cat "$tmp/err")"; fail=1; }
  [ ! -e "$tmp/bad.glb" ] || { echo "FAIL: optimize $* left $tmp/bad.glb"; fail=1; }
}
head -c 100 "$tmp/spot.glb" >"$tmp/truncated.glb"
expect_error "truncated.glb" "$tmp/truncated.glb" -o "$tmp/bad.glb"
expect_error "EXT_meshopt_compression" "$tmp/web.glb" -o "$tmp/bad.glb"  # optimize takes uncompressed input
expect_error "missing.obj" "$tmp/missing.obj" -o "$tmp/bad.glb"
expect_error "must end in .glb" "$tmp/spot.glb" -o "$tmp/bad.obj"
expect_error "--preset" "$tmp/spot.glb" -o "$tmp/bad.glb" --preset fast
expect_error "--texture-quality" "$tmp/spot.glb" -o "$tmp/bad.glb" --texture-quality 0
expect_error "--geometry: unknown value 'fast'" "$tmp/spot.glb" -o "$tmp/bad.glb" --geometry fast
if "$TEXFORGE" convert "$src/data/spot/spot.obj" -o "$tmp/bad.obj" --web -q 2>"$tmp/err"; then echo "FAIL: convert --web to .obj"; fail=1; fi
[ $fail = 0 ] && echo "PASS: optimize"
exit $fail
