#!/usr/bin/python3
"""subdivide.py IN.obj OUT.obj: one 1:4 midpoint subdivision of a triangle mesh (OBJ 'v' and 'f';
polygons are fan-triangulated, UVs/normals dropped). Each triangle (a, b, c) becomes
(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca), where xy is the midpoint of edge x-y, shared
by both faces of the edge. Positions stay where they were, so the shape is unchanged: the result
has 4x the triangles and, for a closed mesh, V + E vertices. Used by bench/unwrap.sh for 'ogre x4'."""
import sys
import numpy as np


def read_obj(path):
    vs, fs = [], []
    with open(path, 'rb') as fh:
        for line in fh:
            if line.startswith(b'v '):
                vs.append([float(x) for x in line.split()[1:4]])
            elif line.startswith(b'f '):
                idx = [int(t.split(b'/')[0]) for t in line.split()[1:]]
                fs += [(idx[0], idx[j], idx[j + 1]) for j in range(1, len(idx) - 1)]
    V = np.array(vs, np.float64)
    F = np.array(fs, np.int64)
    F = np.where(F < 0, F + len(V) + 1, F) - 1
    return V, F


def subdivide(V, F):
    e = np.sort(np.stack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], 1).reshape(-1, 2), 1)
    uniq, inv = np.unique(e, axis=0, return_inverse=True)
    mid = len(V) + inv.reshape(-1, 3)  # vertex ids of midpoints ab, bc, ca per face
    V2 = np.vstack([V, 0.5 * (V[uniq[:, 0]] + V[uniq[:, 1]])])
    a, b, c = F[:, 0], F[:, 1], F[:, 2]
    ab, bc, ca = mid[:, 0], mid[:, 1], mid[:, 2]
    F2 = np.concatenate([np.stack(t, 1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    return V2, F2


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    V, F = read_obj(argv[0])
    V2, F2 = subdivide(V, F)
    with open(argv[1], 'w') as fh:
        fh.write(''.join('v %.9g %.9g %.9g\n' % tuple(p) for p in V2))
        fh.write(''.join('f %d %d %d\n' % tuple(f) for f in F2 + 1))
    print('%d -> %d triangles, %d -> %d vertices' % (len(F), len(F2), len(V), len(V2)))


if __name__ == '__main__':
    main(sys.argv[1:])
