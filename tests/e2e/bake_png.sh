#!/usr/bin/env bash
# texforge's PNG writer (parallel deflate strips joined into one zlib stream) read back by an
# independent decoder: Python's zlib + tests/e2e/pngio.py. A 320^2 bake (two strips per map):
# every chunk CRC, the zlib stream (its Adler-32 is checked by zlib), the scanline count, the
# coverage mask's 255-texels against the report's covered_texels, and the 8-bit normal map
# against the 16-bit one of the same bake (within one 8-bit step); the report's read/write seconds.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
src="$TEXFORGE_SOURCE_DIR"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3
[ -x "$py" ] || py=python3
spot="$src/data/spot/spot.obj"
"$TEXFORGE" unwrap "$spot" -o "$tmp/low.obj" --resolution 320 -q || { echo "FAIL: unwrap"; exit 1; }
"$TEXFORGE" bake --high "$spot" --low "$tmp/low.obj" -o "$tmp/m8" --resolution 320 --maps normal --format png8 \
  --coverage "$tmp/cov.png" --report "$tmp/r.json" -q || { echo "FAIL: bake png8"; exit 1; }
"$TEXFORGE" bake --high "$spot" --low "$tmp/low.obj" -o "$tmp/m16" --resolution 320 --maps normal --format png16 -q \
  || { echo "FAIL: bake png16"; exit 1; }
"$py" - "$tmp" "$src/tests/e2e" <<'PY'
import json, struct, sys, zlib
tmp, here = sys.argv[1], sys.argv[2]
sys.path.insert(0, here)
import pngio
ok = True
def check(cond, what):
    global ok
    if not cond:
        print("FAIL:", what)
        ok = False
def structure(path, depth_want, ch_want):
    b = open(path, "rb").read()
    check(b[:8] == b"\x89PNG\r\n\x1a\n", f"{path}: signature")
    pos, idat, kinds = 8, b"", []
    while pos < len(b):
        n, kind = struct.unpack(">I4s", b[pos:pos + 8])
        data = b[pos + 8:pos + 8 + n]
        crc = struct.unpack(">I", b[pos + 8 + n:pos + 12 + n])[0]
        check(zlib.crc32(kind + data) & 0xffffffff == crc, f"{path}: {kind} CRC")
        kinds.append(kind)
        if kind == b"IDAT":
            idat += data
        pos += 12 + n
    check(kinds[0] == b"IHDR" and kinds[-1] == b"IEND", f"{path}: chunk order {kinds}")
    w, h, depth, ctype = struct.unpack(">IIBB", b[16:26])
    ch = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    check((w, h, depth, ch) == (320, 320, depth_want, ch_want), f"{path}: {w}x{h} {depth}-bit {ch} channels")
    raw = zlib.decompress(idat)  # raises on a bad stream or Adler-32
    check(len(raw) == h * (1 + w * ch * depth // 8), f"{path}: {len(raw)} bytes of scanlines")
structure(f"{tmp}/m8/normal.png", 8, 3)
structure(f"{tmp}/m16/normal.png", 16, 3)
structure(f"{tmp}/cov.png", 8, 1)
r = json.load(open(f"{tmp}/r.json"))
sec = r["seconds"]
check(all(isinstance(sec.get(k), (int, float)) and sec[k] >= 0 for k in ("read_meshes", "write_files", "total")),
      f"report seconds {sec}")
w, h, depth, ch, rows = pngio.read_png(f"{tmp}/cov.png")
values = set(v for row in rows for v in row)
covered = sum(row.count(255) for row in rows)
check(values <= {0, 255}, f"coverage values {sorted(values)[:5]}")
check(covered == r["covered_texels"] and covered > 10000, f"coverage mask has {covered} texels, report {r['covered_texels']}")
_, _, _, _, n8 = pngio.read_png(f"{tmp}/m8/normal.png")
_, _, _, _, n16 = pngio.read_png(f"{tmp}/m16/normal.png")
worst = 0
for y in range(0, 320, 3):
    for x in range(320):
        p8 = pngio.pixel(n8, 8, 3, x, y)
        p16 = pngio.pixel(n16, 16, 3, x, y)
        worst = max(worst, max(abs(a / 65535 * 255 - b) for a, b in zip(p16, p8)))
check(worst <= 0.5 + 1e-6, f"8-bit vs 16-bit normal map differ by {worst} steps")
print(f"bake_png: {covered} covered texels, 8-bit vs 16-bit within {worst:.3f} steps")
sys.exit(0 if ok else 1)
PY
