"""Crops the same box out of PNGs and puts them in one row with a 4-pixel white gap (docs pictures):
python3 crop_row.py OUT.png X0 Y0 W H A.png B.png ...  (8-bit RGB/RGBA inputs; alpha dropped)."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "e2e"))
from pngio import read_png, write_png  # noqa: E402

out, x0, y0, w, h, inputs = sys.argv[1], *map(int, sys.argv[2:6]), sys.argv[6:]
gap = 4
W = w * len(inputs) + gap * (len(inputs) - 1)
pix = bytearray([255] * (W * h * 3))
for k, path in enumerate(inputs):
    iw, ih, depth, ch, rows = read_png(path)
    assert depth == 8 and ch >= 3, path
    for y in range(h):
        row = rows[y0 + y]
        for x in range(w):
            o = (y * W + k * (w + gap) + x) * 3
            i = (x0 + x) * ch
            pix[o:o + 3] = row[i:i + 3]
write_png(out, W, h, 3, pix)
