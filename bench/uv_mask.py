#!/usr/bin/python3
"""uv_mask.py LOW.obj RES OUT.png: the texels whose centres lie inside a UV triangle of an OBJ
('vt' + 'f v/vt'), as an 8-bit RES x RES mask (255 = covered). Texel (x, y) has its centre at
u = (x + 0.5) / RES, v = 1 - (y + 0.5) / RES (row 0 at the top, OBJ's v up), the convention of
DESIGN.md and of Blender's saved bakes. Edges are inclusive, so texels on a shared edge count.
An independent check of a baker's coverage: bench/bake.sh compares it with texforge's mask."""
import sys

import numpy as np


def read_uv_triangles(path):
    """(T, 3, 2) UVs of the triangles (polygons fan-split) of an OBJ's faces that have vt."""
    vt, tris = [], []
    with open(path, 'rb') as fh:
        for line in fh:
            if line.startswith(b'vt '):
                vt.append([float(x) for x in line.split()[1:3]])
            elif line.startswith(b'f '):
                c = [t.split(b'/') for t in line.split()[1:]]
                if len(c[0]) < 2 or not c[0][1]:
                    continue
                idx = [int(t[1]) for t in c]
                tris += [(idx[0], idx[j], idx[j + 1]) for j in range(1, len(idx) - 1)]
    uv = np.array(vt, np.float64)
    t = np.array(tris, np.int64)
    t = np.where(t < 0, t + len(uv) + 1, t) - 1
    return uv[t]


def rasterize(tri_uv, res):
    mask = np.zeros((res, res), bool)
    p = np.empty_like(tri_uv)
    p[..., 0] = tri_uv[..., 0] * res - 0.5  # texel-centre coordinates: centre of texel x is x
    p[..., 1] = (1.0 - tri_uv[..., 1]) * res - 0.5
    for a, b, c in p:
        x0, x1 = max(int(np.ceil(min(a[0], b[0], c[0]))), 0), min(int(np.floor(max(a[0], b[0], c[0]))), res - 1)
        y0, y1 = max(int(np.ceil(min(a[1], b[1], c[1]))), 0), min(int(np.floor(max(a[1], b[1], c[1]))), res - 1)
        if x0 > x1 or y0 > y1:
            continue
        X, Y = np.meshgrid(np.arange(x0, x1 + 1), np.arange(y0, y1 + 1))
        area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        if area == 0:
            continue
        s = np.sign(area)
        e0 = s * ((b[0] - a[0]) * (Y - a[1]) - (b[1] - a[1]) * (X - a[0]))
        e1 = s * ((c[0] - b[0]) * (Y - b[1]) - (c[1] - b[1]) * (X - b[0]))
        e2 = s * ((a[0] - c[0]) * (Y - c[1]) - (a[1] - c[1]) * (X - c[0]))
        mask[Y, X] |= (e0 >= 0) & (e1 >= 0) & (e2 >= 0)
    return mask


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__)
    mask = rasterize(read_uv_triangles(argv[0]), int(argv[1]))
    try:
        from PIL import Image
        Image.fromarray(mask.astype(np.uint8) * 255).save(argv[2])
    except ImportError:  # bench/png_fast.py (numpy only)
        sys.path.insert(0, __import__('os').path.dirname(__import__('os').path.abspath(__file__)))
        import png_fast
        png_fast.write_png(argv[2], mask)
    print('%d of %d texels covered (%.1f%%)' % (mask.sum(), mask.size, 100.0 * mask.mean()))


if __name__ == '__main__':
    main(sys.argv[1:])
