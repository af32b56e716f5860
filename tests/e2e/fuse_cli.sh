#!/usr/bin/env bash
# texforge fuse end to end: inputs made by texforge itself (the bundled Spot unwrapped, its colour
# and normal maps baked onto that atlas), every fusion mode and every decolorization, the saved
# relief fed back with --input relief, --top-opacity 0 returning the diffuse pixel for pixel, the
# JSON report; bad input (one-line errors, exit 1, no output left behind).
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
"$TEXFORGE" unwrap "$spot" -o "$tmp/low.obj" -q || { echo "FAIL: unwrap"; exit 1; }
"$TEXFORGE" bake --high "$spot" --low "$tmp/low.obj" -o "$tmp/maps" --resolution 128 --samples 4 --maps normal,color -q \
  || { echo "FAIL: bake"; exit 1; }
diffuse="$tmp/maps/color.png" normal="$tmp/maps/normal.png"

# A small PNG reader (8/16-bit grey, RGB, RGBA; no numpy needed) for the checks below.
cat > "$tmp/png.py" <<'PY'
import struct, zlib
def read_png(path):
    b = open(path, "rb").read()
    assert b[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat, hdr = 8, b"", None
    while pos < len(b):
        n, kind = struct.unpack(">I4s", b[pos:pos + 8])
        data = b[pos + 8:pos + 8 + n]
        if kind == b"IHDR": hdr = struct.unpack(">IIBBBBB", data)
        if kind == b"IDAT": idat += data
        pos += 12 + n
    w, h, depth, ctype = hdr[:4]
    ch = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    bpp = ch * depth // 8
    raw, rows, prev = zlib.decompress(idat), [], bytearray(w * bpp)
    stride = w * bpp
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1: line[i] = (line[i] + a) & 255
            elif f == 2: line[i] = (line[i] + prev[i]) & 255
            elif f == 3: line[i] = (line[i] + (a + prev[i]) // 2) & 255
            elif f == 4:
                p = a + prev[i] - c
                pa, pb, pc = abs(p - a), abs(p - prev[i]), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else prev[i] if pb <= pc else c)) & 255
        rows.append(bytes(line)); prev = line
    return w, h, depth, ch, rows
PY

# 1. Every mode and every decolorization, charts from the mesh; sizes and types.
for mode in overlay soft-light multiply pyramid; do
  "$TEXFORGE" fuse "$diffuse" "$normal" -o "$tmp/fused_$mode.png" --mode "$mode" --charts-from "$tmp/low.obj" -q \
    || die "fuse --mode $mode"
done
for d in luma opencv spectral relief; do
  "$TEXFORGE" fuse "$diffuse" "$normal" -o "$tmp/fused_$d.png" --decolor "$d" --contrast 0.8 --base-opacity 0.9 \
    --top-opacity 0.7 -q || die "fuse --decolor $d"
done
"$TEXFORGE" fuse "$diffuse" "$normal" -o "$tmp/fused_raking.png" --decolor raking --light 1,0,0 --contrast 0.8 \
  --base-opacity 0.9 --top-opacity 0.7 --charts-from "$tmp/low.obj" -q || die "fuse --decolor raking"
"$TEXFORGE" fuse "$diffuse" "$normal" -o "$tmp/fused.jpg" --save-relief "$tmp/relief.png" --charts-from "$tmp/low.obj" \
  --json > "$tmp/r.json" || die "fuse --json --save-relief"
"$TEXFORGE" fuse "$diffuse" "$tmp/relief.png" --input relief -o "$tmp/from_relief.png" -q || die "fuse --input relief"
"$TEXFORGE" fuse "$diffuse" "$normal" -o "$tmp/top0.png" --top-opacity 0 --mode pyramid -q || die "fuse --top-opacity 0"
"$py" - "$tmp" <<'PY' || fail=1
import json, sys
sys.path.insert(0, sys.argv[1])
from png import read_png
tmp = sys.argv[1]
ok = True
def check(cond, what):
    global ok
    if not cond:
        print("FAIL:", what); ok = False
dw, dh, _, dch, drows = read_png(f"{tmp}/maps/color.png")
names = ["overlay", "soft-light", "multiply", "pyramid", "luma", "opencv", "spectral", "relief", "raking"]
outs = {}
for n in names:
    w, h, depth, ch, rows = read_png(f"{tmp}/fused_{n}.png")
    check((w, h, depth, ch) == (dw, dh, 8, dch), f"fused_{n}.png is {w}x{h} {depth}-bit {ch} ch")
    outs[n] = rows
check(outs["overlay"] != drows, "overlay left the diffuse unchanged")
check(outs["overlay"] != outs["soft-light"] and outs["overlay"] != outs["pyramid"], "modes give the same image")
check(len({bytes(b"".join(outs[n])) for n in ["luma", "opencv", "spectral", "relief", "raking"]}) == 5, "decolor methods agree")
w, h, depth, ch, _ = read_png(f"{tmp}/relief.png")
check((w, h, depth, ch) == (dw, dh, 16, 1), f"relief.png is {w}x{h} {depth}-bit {ch} ch")
w, h, depth, ch, _ = read_png(f"{tmp}/from_relief.png")
check((w, h) == (dw, dh), "from_relief size")
_, _, _, _, top0 = read_png(f"{tmp}/top0.png")
check(top0 == drows, "--top-opacity 0 does not return the diffuse")
r = json.load(open(f"{tmp}/r.json"))
check(r["width"] == dw and r["mode"] == "soft-light" and r["decolor"] == "raking" and 0 < r["delta_e2000"] < 20, f"report {r}")
check(r["charts"] > 1, f"charts from the mesh: {r['charts']}")
check(all(k in r["seconds"] for k in ("decolor", "contrast", "fuse", "total")), "report seconds")
sys.exit(0 if ok else 1)
PY
[ -s "$tmp/fused.jpg" ] || die "fused.jpg missing"

# 2. Bad input: one line naming the problem, nothing written; exit 1 for bad data, 2 for bad
# options (then a usage hint may follow the error line).
expect_error() {  # expect_error [-2] PATTERN OUTPUT ARGS...
  local want=1
  if [ "$1" = -2 ]; then want=2; shift; fi
  local pattern=$1 out=$2; shift 2
  "$TEXFORGE" fuse "$@" -o "$out" -q > "$tmp/stdout" 2> "$tmp/stderr"
  local rc=$?
  [ $rc -eq $want ] || die "fuse $* exited $rc (expected $want)"
  head -n 1 "$tmp/stderr" | grep -q -- "$pattern" || die "fuse $*: error should mention '$pattern': $(cat "$tmp/stderr")"
  [ $want -eq 2 ] || [ "$(wc -l < "$tmp/stderr")" -eq 1 ] || die "fuse $*: expected a one-line error: $(cat "$tmp/stderr")"
  [ ! -e "$out" ] || die "fuse $*: left output $out behind"
}
"$TEXFORGE" bake --high "$spot" --low "$tmp/low.obj" -o "$tmp/small" --resolution 64 --maps normal -q || die "bake 64"
"$TEXFORGE" convert "$spot" -o "$tmp/nouv.off" -q 2> /dev/null || die "convert to off"
expect_error "missing.png" "$tmp/e1.png" "$tmp/missing.png" "$normal"
expect_error "differs from the diffuse" "$tmp/e2.png" "$diffuse" "$tmp/small/normal.png"
expect_error "must be RGB" "$tmp/e3.png" "$diffuse" "$tmp/relief.png"
expect_error -2 "unknown --mode 'screen'" "$tmp/e4.png" "$diffuse" "$normal" --mode screen
expect_error -2 "unknown --decolor 'grey'" "$tmp/e5.png" "$diffuse" "$normal" --decolor grey
expect_error -2 "opacity" "$tmp/e6.png" "$diffuse" "$normal" --base-opacity 2
expect_error -2 "contrast" "$tmp/e7.png" "$diffuse" "$normal" --contrast -0.5
expect_error "no UVs" "$tmp/e8.png" "$diffuse" "$normal" --charts-from "$tmp/nouv.off"
expect_error -2 "8-bit sRGB" "$tmp/e9.exr" "$diffuse" "$normal"
expect_error -2 "--input" "$tmp/e10.png" "$diffuse" "$normal" --input height
expect_error "missing.obj" "$tmp/e11.png" "$diffuse" "$normal" --charts-from "$tmp/missing.obj"
expect_error -2 "raking needs --charts-from" "$tmp/e12.png" "$diffuse" "$normal" --decolor raking
expect_error -2 "light" "$tmp/e13.png" "$diffuse" "$normal" --decolor raking --light 0,0,0 --charts-from "$tmp/low.obj"
exit $fail
