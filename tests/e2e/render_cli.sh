#!/usr/bin/env bash
# texforge render end to end on the bundled Spot: one orbit view (sizes, backgrounds, shading
# modes, JSON report), a turntable contact sheet, turntable frames (images + binary masks +
# cameras.json) and a re-render from those cameras that reproduces a frame byte for byte,
# thread-count independence, and bad input (one-line errors, exit 2 for usage / 1 otherwise, no
# output left behind). Needs no shared data.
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
r() { "$TEXFORGE" render "$spot" -q "$@"; }

# 1. Single views.
r -o "$tmp/default.png" --json > "$tmp/default.json" || die "default view"
r -o "$tmp/small.png" --size 200x100 --view 210,15,1.2 --samples 16 || die "--size/--view/--samples"
r -o "$tmp/alpha.png" --background transparent --size 96x96 || die "transparent"
r -o "$tmp/mask.png" --shading mask --background 0,0,0 --samples 1 --size 128x128 --json > "$tmp/mask.json" || die "mask"
r -o "$tmp/shaded.png" --shading shaded --size 64x64 || die "shaded"
r -o "$tmp/normals.png" --shading normals --size 64x64 || die "normals"
r -o "$tmp/one.png" --size 160x120 --threads 1 || die "--threads 1"
r -o "$tmp/all.png" --size 160x120 || die "all threads"
cmp -s "$tmp/one.png" "$tmp/all.png" || die "the image depends on the thread count"
# The same model as GLB (embedded texture, glTF's flipped v) renders identically.
"$TEXFORGE" convert "$spot" -o "$tmp/spot.glb" -q || die "convert to GLB"
"$TEXFORGE" render "$tmp/spot.glb" -q -o "$tmp/glb.png" --size 160x120 || die "render GLB"
cmp -s "$tmp/glb.png" "$tmp/all.png" || die "GLB and OBJ of Spot render differently"
# 2. Contact sheet: 6 cells of 64x48 in 3 columns x 2 rows.
r -o "$tmp/sheet.png" --turntable 6 --size 64x48 --elevation 30 || die "contact sheet"
r -o "$tmp/sheet2.png" --turntable 6 --size 64x48 --columns 6 || die "contact sheet --columns"
# 3. Frames, then the same pictures from the written cameras.
r --turntable 8 --frames "$tmp/frames" --size 160x120 --samples 1 --background 0,0,0 || die "frames"
r --cameras "$tmp/frames/cameras.json" --camera 3 -o "$tmp/cam3.png" --samples 1 --background 0,0,0 || die "--cameras --camera 3"
r --cameras "$tmp/frames/cameras.json" --camera 005.png -o "$tmp/cam5.png" --samples 1 --background 0,0,0 || die "--camera by name"
cmp -s "$tmp/cam3.png" "$tmp/frames/images/003.png" || die "re-render from cameras.json differs from frame 003"
cmp -s "$tmp/cam5.png" "$tmp/frames/images/005.png" || die "re-render of camera 005.png differs from its frame"
r --turntable 3 --elevation 0,50 --frames "$tmp/rings" --size 48x48 || die "two rings"
[ "$(ls "$tmp/rings/images" | wc -l)" = 6 ] && [ -s "$tmp/rings/masks/005.png" ] || die "two rings of 3 give 6 frames"
# The cameras file needs no images: without them it still renders.
mkdir -p "$tmp/noimg" && cp "$tmp/frames/cameras.json" "$tmp/noimg/"
r --cameras "$tmp/noimg/cameras.json" --camera 0 -o "$tmp/noimg.png" --samples 1 --background 0,0,0 || die "cameras without images"
cmp -s "$tmp/noimg.png" "$tmp/frames/images/000.png" || die "render from image-less cameras differs"

"$py" - "$tmp" <<'PY' || fail=1
import json, struct, sys, zlib
tmp = sys.argv[1]
ok = True
def check(cond, what):
    global ok
    if not cond:
        print("FAIL:", what); ok = False

def png(path):
    """(width, height, channels, rows of bytes) for an 8-bit non-interlaced PNG."""
    b = open(path, "rb").read()
    assert b[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat, hdr = 8, b"", None
    while pos < len(b):
        n, kind = struct.unpack(">I4s", b[pos:pos + 8])
        data = b[pos + 8:pos + 8 + n]
        if kind == b"IHDR": hdr = struct.unpack(">IIBBBBB", data)
        if kind == b"IDAT": idat += data
        pos += 12 + n
    w, h, depth, ctype, _, _, interlace = hdr
    assert depth == 8 and interlace == 0, path
    ch = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    raw, stride, rows, prev = zlib.decompress(idat), w * ch, [], bytearray(w * ch)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - ch] if i >= ch else 0
            c = prev[i - ch] if i >= ch else 0
            up = prev[i]
            if f == 1: line[i] = (line[i] + a) & 255
            elif f == 2: line[i] = (line[i] + up) & 255
            elif f == 3: line[i] = (line[i] + (a + up) // 2) & 255
            elif f == 4:
                p = a + up - c; pa, pb, pc = abs(p - a), abs(p - up), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else up if pb <= pc else c)) & 255
        rows.append(bytes(line)); prev = line
    return w, h, ch, rows

j = json.load(open(f"{tmp}/default.json"))
check(j["width"] == 512 and j["height"] == 512 and j["views"] == 1 and j["samples"] == 4, "default report")
check(j["textured"] is True and j["faces"] == 5856, "spot is textured")
check(0.05 < j["coverage_fraction"] < 0.9, f"coverage {j['coverage_fraction']}")
check(all(k in j["seconds"] for k in ("load", "render", "write")), "timings")
w, h, ch, rows = png(f"{tmp}/default.png")
check((w, h, ch) == (512, 512, 3), f"default.png {w}x{h}x{ch}")
check(rows[0][:3] == b"\xff\xff\xff", "white background")
check((png(f"{tmp}/small.png")[:3]) == (200, 100, 3), "small.png size")
w, h, ch, rows = png(f"{tmp}/alpha.png")
check(ch == 4 and rows[0][3] == 0 and max(rows[48][3::4]) == 255, "transparent PNG has alpha 0 outside, 255 on the object")
w, h, ch, rows = png(f"{tmp}/mask.png")
mj = json.load(open(f"{tmp}/mask.json"))
white = sum(1 for row in rows for v in row[0::3] if v == 255)
values = set(v for row in rows for v in row)
check(values <= {0, 255}, f"1-sample mask is binary, got {sorted(values)[:8]}")
check(white == mj["pixels_covered"] and white > 500, f"mask pixels {white} vs reported {mj['pixels_covered']}")
for name in ("shaded", "normals"):
    w, h, ch, rows = png(f"{tmp}/{name}.png")
    check(len(set(rows[32])) > 10, f"{name}.png has shading variation")
check(png(f"{tmp}/sheet.png")[:2] == (192, 96), f"sheet size {png(f'{tmp}/sheet.png')[:2]}")
check(png(f"{tmp}/sheet2.png")[:2] == (384, 48), "sheet with 6 columns")

cams = json.load(open(f"{tmp}/frames/cameras.json"))
check(len(cams["images"]) == 8, "8 cameras")
check([c["image"] for c in cams["images"]] == [f"images/{i:03d}.png" for i in range(8)], "image references")
c0 = cams["images"][0]
check(c0["width"] == 160 and c0["height"] == 120 and abs(c0["K"][0][2] - 80) < 1e-9, "camera intrinsics")
for i in range(8):
    wi, hi, ci, img = png(f"{tmp}/frames/images/{i:03d}.png")
    wm, hm, cm, mask = png(f"{tmp}/frames/masks/{i:03d}.png")
    check((wi, hi, ci, wm, hm, cm) == (160, 120, 3, 160, 120, 1), f"frame {i} sizes")
    bad = 0
    for y in range(hi):
        for x in range(wi):
            m = mask[y][x]
            if m not in (0, 255): bad += 1
            if m == 0 and img[y][3 * x:3 * x + 3] != b"\0\0\0": bad += 1
    covered = sum(1 for row in mask for v in row if v == 255)
    check(bad == 0 and covered > 300, f"frame {i}: {bad} pixels disagree with the mask, {covered} covered")
# The turntable keeps one distance: every camera centre is equally far from the first's axis point.
import math
def centre(c):
    R, t = c["R"], c["t"]
    return [-sum(R[k][i] * t[k] for k in range(3)) for i in range(3)]
ys = [centre(c)[1] for c in cams["images"]]
check(max(ys) - min(ys) < 1e-9, "one elevation")
sys.exit(0 if ok else 1)
PY

# 4. Bad input: usage errors exit 2, others 1; one line on stderr; no output file.
expect() {  # expect CODE NAME ARGS...: exit code, a single stderr line, no $tmp/bad.png
  local code=$1 name=$2; shift 2
  "$TEXFORGE" render "$@" >/dev/null 2>"$tmp/err"; local rc=$?
  [ "$rc" = "$code" ] || die "$name: exit $rc, want $code"
  head -1 "$tmp/err" | grep -q "^texforge: error: " || die "$name: no error line: $(head -c 200 "$tmp/err")"
  [ "$(grep -c '^texforge: error' "$tmp/err")" = 1 ] || die "$name: several error lines"
  [ -e "$tmp/bad.png" ] && { die "$name: left $tmp/bad.png"; rm -f "$tmp/bad.png"; }
}
expect 1 "missing model" "$tmp/nope.obj" -o "$tmp/bad.png"
printf 'v 0 0 0\nv 1 0 0\nf 1 2 9\n' > "$tmp/broken.obj"
expect 1 "broken model" "$tmp/broken.obj" -o "$tmp/bad.png"
expect 2 "bad --view" "$spot" -o "$tmp/bad.png" --view 10
expect 2 "bad --view distance" "$spot" -o "$tmp/bad.png" --view 10,20,-1
expect 2 "bad --size" "$spot" -o "$tmp/bad.png" --size 100
expect 2 "bad --background" "$spot" -o "$tmp/bad.png" --background 1,2,300
expect 2 "bad --samples" "$spot" -o "$tmp/bad.png" --samples 8
expect 2 "bad --shading" "$spot" -o "$tmp/bad.png" --shading wire
expect 2 "no output" "$spot"
expect 2 "--frames without --turntable" "$spot" --frames "$tmp/f2"
expect 2 "--camera without --cameras" "$spot" -o "$tmp/bad.png" --camera 1
expect 2 "--elevation without --turntable" "$spot" -o "$tmp/bad.png" --elevation 10
expect 2 "--cameras with --view" "$spot" -o "$tmp/bad.png" --cameras "$tmp/frames/cameras.json" --view 1,2
expect 1 "missing cameras" "$spot" -o "$tmp/bad.png" --cameras "$tmp/nope.json"
expect 1 "camera index out of range" "$spot" -o "$tmp/bad.png" --cameras "$tmp/frames/cameras.json" --camera 8
expect 1 "unknown camera name" "$spot" -o "$tmp/bad.png" --cameras "$tmp/frames/cameras.json" --camera side
expect 2 "unsupported output" "$spot" -o "$tmp/bad.obj"
expect 2 "transparent JPEG" "$spot" -o "$tmp/bad.jpg" --background transparent
[ -e "$tmp/bad.obj" ] || [ -e "$tmp/bad.jpg" ] && die "left a partial output"
expect 1 "unwritable output" "$spot" -o "$tmp/no/such/dir/bad.png"
"$TEXFORGE" render --help | grep -q -- "--turntable" || die "render --help"
out=$("$TEXFORGE" render "$spot" -o "$tmp/q.png" --size 32x32 -q 2>&1)
[ -z "$out" ] || die "--quiet printed: $out"

[ "$fail" = 0 ] && echo "render_cli: OK"
exit "$fail"
