#!/usr/bin/env bash
# texforge reads its own compressed GLBs back (issue 14): the bundled Spot -> optimize (web preset,
# meshopt + KHR_mesh_quantization + WebP, with --lods 1; and --geometry draco) -> info (the LOD
# has about half the triangles): same triangle count,
# bounding box within the quantization step, material and texture present; `render` of each
# within a PSNR floor of the uncompressed GLB's render (8 turntable views, 128x128; the numbers
# are printed); `view --export --embed` writes its poster; corrupt WebP in a GLB is one line
# naming the file, exit 1 (info, render). Outputs pass the Khronos validator (skipped when it is not installed).
. "${TEXFORGE_SOURCE_DIR:?}/tests/e2e/lib/common.sh"
need_validator note

"$TEXFORGE" convert "$src/data/spot/spot.obj" -o "$tmp/spot.glb" -q || { echo "FAIL: convert spot"; exit 1; }
"$TEXFORGE" optimize "$tmp/spot.glb" -o "$tmp/meshopt.glb" --max-texture-size 256 --lods 1 -q || { echo "FAIL: optimize meshopt"; exit 1; }
"$TEXFORGE" optimize "$tmp/spot.glb" -o "$tmp/draco.glb" --max-texture-size 256 --geometry draco --json >"$tmp/draco.json" 2>"$tmp/log" ||
  { echo "FAIL: optimize --geometry draco: $(cat "$tmp/log")"; exit 1; }
grep -q '"KHR_draco_mesh_compression"' "$tmp/draco.json" || { echo "FAIL: draco report: $(head -c 600 "$tmp/draco.json")"; fail=1; }
check_valid "$tmp/meshopt.glb"
check_valid "$tmp/draco.glb"
check_valid "$tmp/meshopt.lod1.glb"

# info --json: counts, bounding box within 14-bit quantization, materials and textures.
for v in spot meshopt draco meshopt.lod1; do
  "$TEXFORGE" info "$tmp/$v.glb" --json >"$tmp/$v.info" 2>"$tmp/log" || { echo "FAIL: info $v.glb: $(cat "$tmp/log")"; fail=1; }
done
"$py" - "$tmp" <<'PY' || fail=1
import json, sys
t = sys.argv[1]
ref = json.load(open(t + "/spot.info"))
errs = []
lo, hi = ref["bounding_box"]["min"], ref["bounding_box"]["max"]
step = max(h - l for l, h in zip(lo, hi)) / (2 ** 14 - 1)
for v in ("meshopt", "draco"):
    j = json.load(open("%s/%s.info" % (t, v)))
    if j["triangles"] != ref["triangles"]: errs.append("%s: %d triangles, want %d" % (v, j["triangles"], ref["triangles"]))
    for k in ("min", "max"):
        d = max(abs(a - b) for a, b in zip(j["bounding_box"][k], ref["bounding_box"][k]))
        if d > step: errs.append("%s: bounding box %s off by %g (step %g)" % (v, k, d, step))
    if not j["attributes"]["uv"] or not j["attributes"]["normals"]: errs.append("%s: attributes %s" % (v, j["attributes"]))
    if len(j["materials"]) != len(ref["materials"]) or len(j["textures"]) != len(ref["textures"]) or not j["textures"]:
        errs.append("%s: %d materials / %d textures, want %d / %d" % (v, len(j["materials"]), len(j["textures"]), len(ref["materials"]), len(ref["textures"])))
    for w in j["warnings"]:
        if "extension" in w: errs.append("%s: warning %s" % (v, w))
lod = json.load(open(t + "/meshopt.lod1.info"))
if not 0.3 * ref["triangles"] <= lod["triangles"] <= 0.6 * ref["triangles"] or not lod["textures"]:
    errs.append("LOD 1: %d triangles of %d, %d textures" % (lod["triangles"], ref["triangles"], len(lod["textures"])))
for e in errs: print("FAIL: info:", e)
sys.exit(1 if errs else 0)
PY

# render: 8 turntable views of each; PSNR against the uncompressed GLB's views.
for v in spot meshopt draco; do
  "$TEXFORGE" render "$tmp/$v.glb" --turntable 8 --elevation 20 --size 128x128 --frames "$tmp/r_$v" -q >/dev/null 2>"$tmp/log" ||
    { echo "FAIL: render $v.glb: $(cat "$tmp/log")"; fail=1; }
done
PYTHONPATH="$src/tests/e2e" "$py" - "$tmp" <<'PY' || fail=1
import glob, math, os, sys
from pngio import read_png
t = sys.argv[1]
def psnr(a, b):
    wa, ha, _, ca, ra = read_png(a)
    wb, hb, _, cb, rb = read_png(b)
    assert (wa, ha, ca) == (wb, hb, cb), (a, b)
    se = n = 0
    for x, y in zip(ra, rb):
        for p, q in zip(x, y):
            se += (p - q) ** 2
            n += 1
    return 99.0 if se == 0 else 10 * math.log10(255.0 ** 2 * n / se)
errs = []
frames = sorted(glob.glob(t + "/r_spot/images/*.png"))
if len(frames) != 8: errs.append("%d reference frames" % len(frames))
res = {}
for v in ("meshopt", "draco"):
    vals = [psnr(f, f.replace("/r_spot/", "/r_%s/" % v)) for f in frames]
    res[v] = sum(vals) / max(len(vals), 1)
    print("render PSNR vs uncompressed, %s: mean %.1f dB, min %.1f dB" % (v, res[v], min(vals or [0])))
    # Measured 2026-12-21 with the texture capped at 256² (to keep the test fast): meshopt 43.4 dB
    # mean (38.7 min), draco 43.3 (38.6); 56.6 / 55.8 dB with the full 1024² texture. 32 dB is a
    # floor that a wrong UV transform (17.6 dB before the reader applied it), a lost texture or
    # misplaced geometry cannot reach.
    if min(vals or [0]) < 32: errs.append("%s: a view below 32 dB" % v)
if abs(res.get("meshopt", 0) - res.get("draco", 0)) > 1.0: errs.append("meshopt and draco differ by more than 1 dB")
for e in errs: print("FAIL: render:", e)
sys.exit(1 if errs else 0)
PY

# view --export --embed on an optimized GLB: the poster is rendered from it.
"$TEXFORGE" view "$tmp/meshopt.glb" --export "$tmp/embed" --embed --embed-size 160x120 -q >/dev/null 2>"$tmp/log" ||
  { echo "FAIL: view --export --embed: $(cat "$tmp/log")"; fail=1; }
[ -s "$tmp/embed/poster.png" ] || { echo "FAIL: no poster.png: $(ls "$tmp/embed" 2>&1)"; fail=1; }

# Corrupt WebP inside the GLB (the header intact, the data garbage): info and render fail cleanly.
"$py" - "$tmp/meshopt.glb" "$tmp/badwebp.glb" <<'PY' || fail=1
import json, struct, sys
b = bytearray(open(sys.argv[1], "rb").read())
jl = struct.unpack_from("<I", b, 12)[0]
j = json.loads(b[20:20 + jl])
bin0 = 20 + jl + 8
v = j["bufferViews"][j["images"][0]["bufferView"]]
at = bin0 + v.get("byteOffset", 0)
for i in range(30, v["byteLength"]):
    b[at + i] = (i * 91) & 255
open(sys.argv[2], "wb").write(b)
PY
for cmd in info render; do
  rm -f "$tmp/bad.png"
  if [ $cmd = info ]; then args=("$tmp/badwebp.glb"); else args=("$tmp/badwebp.glb" -o "$tmp/bad.png" -q); fi
  "$TEXFORGE" $cmd "${args[@]}" >"$tmp/out" 2>"$tmp/err"
  rc=$?
  [ $rc = 1 ] || { echo "FAIL: $cmd of a corrupt WebP: exit $rc (want 1)"; fail=1; }
  [ "$(wc -l <"$tmp/err")" = 1 ] || { echo "FAIL: $cmd corrupt WebP: not one line: $(cat "$tmp/err")"; fail=1; }
  grep -q "badwebp.glb: image 0: cannot decode image: corrupt WebP" "$tmp/err" || { echo "FAIL: $cmd corrupt WebP message: $(cat "$tmp/err")"; fail=1; }
  [ ! -e "$tmp/bad.png" ] || { echo "FAIL: $cmd left bad.png"; fail=1; }
done
[ $fail = 0 ] && echo "PASS: optimize round trip"
exit $fail
