#!/usr/bin/python3
"""Segment labels for texforge unwrap --labels (one integer per triangle, texforge's triangle order:
polygons fan-triangulated).
  segment_labels.py MESH(.obj|.off) N [--axis x|y|z]   N slabs of equal face count along an axis
                                                       (default: the bounding box's longest)
  segment_labels.py MESH --components                  one label per edge-connected component
  --smooth: slab labels get a majority filter (a face takes the label that 2 or 3 of its edge
  neighbours share) until nothing changes, so the slab borders are not single-triangle teeth
"""
import sys


def read_mesh(path):
    v, f = [], []
    if path.endswith(".off"):
        tok = open(path).read().split()
        assert tok[0] == "OFF"
        nv, nf = int(tok[1]), int(tok[2])
        p = 4
        for _ in range(nv):
            v.append([float(x) for x in tok[p:p + 3]]); p += 3
        for _ in range(nf):
            k = int(tok[p]); ids = [int(x) for x in tok[p + 1:p + 1 + k]]; p += 1 + k
            for j in range(1, k - 1): f.append([ids[0], ids[j], ids[j + 1]])
    else:
        for line in open(path):
            if line.startswith("v "): v.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                ids = [int(t.split("/")[0]) for t in line.split()[1:]]
                ids = [i - 1 if i > 0 else len(v) + i for i in ids]
                for j in range(1, len(ids) - 1): f.append([ids[0], ids[j], ids[j + 1]])
    return v, f


def main():
    path = sys.argv[1]
    v, f = read_mesh(path)
    if "--components" in sys.argv:
        parent = list(range(len(v)))
        def find(x):
            while parent[x] != x:
                parent[x] = parent[parent[x]]; x = parent[x]
            return x
        for t in f:
            for a, b in ((t[0], t[1]), (t[1], t[2])):
                ra, rb = find(a), find(b)
                if ra != rb: parent[ra] = rb
        ids = {}
        labels = [ids.setdefault(find(t[0]), len(ids)) for t in f]
    else:
        n = int(sys.argv[2])
        if "--axis" in sys.argv:
            axis = "xyz".index(sys.argv[sys.argv.index("--axis") + 1])
        else:
            ext = [max(p[k] for p in v) - min(p[k] for p in v) for k in range(3)]
            axis = ext.index(max(ext))
        c = [sum(v[i][axis] for i in t) / 3 for t in f]
        order = sorted(range(len(f)), key=lambda i: c[i])
        labels = [0] * len(f)
        for rank, i in enumerate(order): labels[i] = rank * n // len(f)
        if "--smooth" in sys.argv:
            edge = {}
            for fi, t in enumerate(f):
                for k in range(3): edge.setdefault(tuple(sorted((t[k], t[(k + 1) % 3]))), []).append(fi)
            nb = [[] for _ in f]
            for fs in edge.values():
                if len(fs) == 2: nb[fs[0]].append(fs[1]); nb[fs[1]].append(fs[0])
            for _ in range(100):
                changed = False
                for fi in range(len(f)):
                    ls = [labels[g] for g in nb[fi]]
                    for l in set(ls):
                        if l != labels[fi] and ls.count(l) >= 2: labels[fi] = l; changed = True; break
                if not changed: break
    sys.stdout.write("".join("%d\n" % l for l in labels))


main()
