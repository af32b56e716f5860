#!/usr/bin/env python3
"""A long thin CAD-like part for the unwrap benchmark: a twisted, cambered, tapered blade (span 10 x
chord 1), open at both ends, so region growing gives two 10:1 charts (pressure and suction side).
The same surface as tests/unit/unwrap_pack_test.cpp's blade(); written as OBJ.
   bench/blade.py OUT.obj [SPAN_STEPS [CHORD_STEPS]]
"""
import math
import sys


def blade(span_steps=120, chord_steps=16, span=10.0, twist_deg=40.0):
    ring = []  # (u, side): upper side u 0 -> 1, then lower side back, sharing the two edge points
    for i in range(chord_steps + 1):
        ring.append((i / chord_steps, 1))
    for i in range(chord_steps - 1, 0, -1):
        ring.append((i / chord_steps, -1))
    verts, faces = [], []
    for j in range(span_steps + 1):
        z = span * j / span_steps
        a = math.radians(twist_deg) * j / span_steps
        chord = 1.0 - 0.3 * j / span_steps
        for u, side in ring:
            camber = 0.08 * 4 * u * (1 - u)
            thick = 0.06 * 4 * u * (1 - u)
            x, y = (u - 0.5) * chord, (camber + side * thick / 2) * chord
            verts.append((x * math.cos(a) - y * math.sin(a), x * math.sin(a) + y * math.cos(a), z))
    n = len(ring)
    for j in range(span_steps):
        for i in range(n):
            a, b = j * n + i, j * n + (i + 1) % n
            c, d = a + n, b + n
            faces.append((a, d, b))  # outward normals (the ring runs clockwise seen from +z)
            faces.append((a, c, d))
    return verts, faces


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    args = [int(a) for a in sys.argv[2:4]]
    verts, faces = blade(*args)
    with open(sys.argv[1], 'w') as f:
        f.write('# texforge bench/blade.py: twisted cambered blade, span 10, chord 1\n')
        for v in verts:
            f.write('v %.6f %.6f %.6f\n' % v)
        for t in faces:
            f.write('f %d %d %d\n' % (t[0] + 1, t[1] + 1, t[2] + 1))
    print('wrote %s: %d vertices, %d triangles' % (sys.argv[1], len(verts), len(faces)))


if __name__ == '__main__':
    main()
