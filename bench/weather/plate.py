"""The weathered-surface paper's test object: a round plate (a shallow dish with a rolled rim).

python3 plate.py OUT.obj [RINGS] [SEGMENTS]: radius 1 in the x-z plane (y up), the floor flat out to
r = 0.7, then rising to a rim at r = 1 (height 0.12) and a rounded lip; one-sided surface (the top),
triangulated rings around a centre vertex. Weathering the paper's way: `--degree radial` (0 at the
centre growing to 1 at the rim).
"""
import math
import sys

out = sys.argv[1]
rings = int(sys.argv[2]) if len(sys.argv) > 2 else 48
segs = int(sys.argv[3]) if len(sys.argv) > 3 else 128


def profile(t):  # t in [0, 1] along the radius -> (r, y)
    r = t
    y = 0.0 if r < 0.7 else 0.12 * ((r - 0.7) / 0.3) ** 2
    return r, y


v = [(0.0, 0.0, 0.0)]
for i in range(1, rings + 1):
    r, y = profile(i / rings)
    for j in range(segs):
        a = 2 * math.pi * j / segs
        v.append((r * math.cos(a), y, -r * math.sin(a)))
f = []
for j in range(segs):  # centre fan (counter-clockwise seen from +y)
    f.append((0, 1 + j, 1 + (j + 1) % segs))
for i in range(1, rings):
    a0, b0 = 1 + (i - 1) * segs, 1 + i * segs
    for j in range(segs):
        j1 = (j + 1) % segs
        f.append((a0 + j, b0 + j, b0 + j1))
        f.append((a0 + j, b0 + j1, a0 + j1))
with open(out, "w") as o:
    o.write("# texforge bench/weather/plate.py: the weathered-surface paper's plate\n")
    for p in v:
        o.write("v %.6f %.6f %.6f\n" % p)
    for t in f:
        o.write("f %d %d %d\n" % (t[0] + 1, t[1] + 1, t[2] + 1))
