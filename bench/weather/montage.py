"""Side-by-side picture of PNGs for the docs (no PIL needed): python3 montage.py OUT.png CELL A.png B.png ...

Each input is scaled (nearest) to CELL x CELL (aspect kept, centred on white) and the cells are
placed in one row; grey and RGBA inputs become RGB (alpha over white); 16-bit inputs keep their
high byte.
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "e2e"))
from pngio import read_png, write_png  # noqa: E402

out, cell, inputs = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
W, H = cell * len(inputs), cell
pix = bytearray([255] * (W * H * 3))
for k, path in enumerate(inputs):
    w, h, depth, ch, rows = read_png(path)
    s = min(cell / w, cell / h)
    dw, dh = int(w * s), int(h * s)
    ox, oy = k * cell + (cell - dw) // 2, (cell - dh) // 2
    bpc = 2 if depth == 16 else 1
    for y in range(dh):
        row = rows[min(h - 1, int(y / s))]
        for x in range(dw):
            i = min(w - 1, int(x / s)) * ch * bpc
            c = [row[i + j * bpc] for j in range(ch)]
            if ch == 1:
                rgb, a = [c[0]] * 3, 255
            elif ch == 2:
                rgb, a = [c[0]] * 3, c[1]
            else:
                rgb, a = c[:3], c[3] if ch == 4 else 255
            o = ((oy + y) * W + ox + x) * 3
            for j in range(3):
                pix[o + j] = (rgb[j] * a + 255 * (255 - a)) // 255
write_png(out, W, H, 3, pix)
