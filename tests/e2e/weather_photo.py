"""A synthetic photo of a weathered plate for the weather e2e tests (no licence questions: made here).

python3 weather_photo.py OUT_DIR [SIZE]: OUT_DIR/photo.png (SIZE x SIZE, default 128): a bumpy plate
(three domes, ripples), rust where a known smooth field is > 0.55, clean metal elsewhere, Lambert-lit
from (0.45, 0.3, 0.84) with 10% ambient; OUT_DIR/seeds.json: the 5 pixels of highest field
(weathered) and of lowest (clean); OUT_DIR/field.json: the field per pixel, row-major.
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pngio import write_png  # noqa: E402

tmp, N = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 128
field = lambda x, y: 0.5 + 0.25 * math.sin(x * 0.07 + 0.4) * math.cos(y * 0.05) + 0.25 * math.sin((x + y) * 0.03)
def height(x, y):
    h = 1.5 * math.sin(x * 0.5) * math.sin(y * 0.45) + 0.8 * math.sin(x * 1.3 + y * 0.7)
    for cx, cy in ((30, 40), (90, 80), (64, 110)):
        h += 12 * math.exp(-((x - cx) ** 2 + (y - cy) ** 2) / 120.0)
    return h
L = (0.45, 0.3, 0.84)
enc = lambda c: round(255 * (12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055))
pix, fields = [], []
for y in range(N):
    for x in range(N):
        f = field(x, y)
        fields.append((f, x, y))
        rust = f > 0.55
        a = (0.5, 0.22, 0.08) if rust else (0.55, 0.57, 0.6)
        # normal of the height field (y up = towards row 0)
        hx = (height(x + 1, y) - height(x - 1, y)) / 2
        hy = -(height(x, y + 1) - height(x, y - 1)) / 2
        n = (-hx, -hy, 1.0)
        s = max(0.0, (n[0] * L[0] + n[1] * L[1] + n[2] * L[2]) / math.sqrt(n[0] ** 2 + n[1] ** 2 + 1)) * 0.9 + 0.1
        pix += [min(255, enc(min(1.0, c * s))) for c in a]
write_png(tmp + "/photo.png", N, N, 3, pix)
fields.sort()
json.dump({"weathered": [[x, y] for _, x, y in fields[-5:]], "clean": [[x, y] for _, x, y in fields[:5]]},
          open(tmp + "/seeds.json", "w"))
json.dump({"field": [f for f, _, _ in sorted(fields, key=lambda t: (t[2], t[1]))]}, open(tmp + "/field.json", "w"))
