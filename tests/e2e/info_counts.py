#!/usr/bin/env python3
"""Independent check of `texforge info --json` on every mesh in ../shared/data/meshes.

Counts are recomputed here from the files with a separate, deliberately simple parser (OBJ, OFF,
PLY ascii/binary): vertices, triangles after fan triangulation (n-2 per polygon), faces by arity,
and, from the triangles, edges, boundary edges, non-manifold edges, unreferenced vertices and
vertex-connected components. Any disagreement fails the test. Exit 77 (skip) without shared data.
"""
import json
import os
import struct
import subprocess
import sys
from collections import Counter

texforge = os.environ["TEXFORGE"]
shared = os.environ.get("TEXFORGE_SHARED_DATA", "")
root = os.path.join(shared, "meshes")
if not shared or not os.path.isdir(root):
    print("skip: no ../shared/data/meshes")
    sys.exit(77)


def read_obj(path):
    nv, faces = 0, []
    with open(path, "rb") as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == b"v":
                nv += 1
            elif t[0] == b"f":
                idx = []
                for c in t[1:]:
                    i = int(c.split(b"/")[0])
                    idx.append(i - 1 if i > 0 else nv + i)
                faces.append(idx)
    return nv, faces


def read_off(path):
    with open(path, "rb") as f:
        words = []
        for line in f:
            words += line.split(b"#")[0].split()
    assert words[0].endswith(b"OFF"), path
    nv, nf = int(words[1]), int(words[2])
    pos = 4 + 3 * nv
    faces = []
    for _ in range(nf):
        n = int(words[pos])
        faces.append([int(x) for x in words[pos + 1 : pos + 1 + n]])
        pos += 1 + n
    return nv, faces


PLY_TYPES = {"char": "b", "uchar": "B", "short": "h", "ushort": "H", "int": "i", "uint": "I",
             "float": "f", "double": "d", "int8": "b", "uint8": "B", "int16": "h", "uint16": "H",
             "int32": "i", "uint32": "I", "float32": "f", "float64": "d"}


def read_ply(path):
    data = open(path, "rb").read()
    end = data.index(b"end_header") + len(b"end_header")
    end = data.index(b"\n", end) + 1
    header = data[:end].decode("ascii").splitlines()
    fmt = header[1].split()[1]
    elements = []
    for line in header:
        t = line.split()
        if t[0] == "element":
            elements.append((t[1], int(t[2]), []))
        elif t[0] == "property":
            elements[-1][2].append(t[1:])
    body = data[end:]
    nv, faces = 0, []
    if fmt == "ascii":
        words = body.split()
        pos = 0
        for name, count, props in elements:
            for _ in range(count):
                row = []
                for p in props:
                    if p[0] == "list":
                        n = int(words[pos]); pos += 1
                        row.append([int(float(w)) for w in words[pos : pos + n]]); pos += n
                    else:
                        pos += 1
                if name == "face":
                    faces.append(row[0])
            if name == "vertex":
                nv = count
        return nv, faces
    end_char = "<" if fmt == "binary_little_endian" else ">"
    pos = 0
    for name, count, props in elements:
        for _ in range(count):
            row = []
            for p in props:
                if p[0] == "list":
                    ct, it = PLY_TYPES[p[1]], PLY_TYPES[p[2]]
                    (n,) = struct.unpack_from(end_char + ct, body, pos); pos += struct.calcsize(ct)
                    row.append(list(struct.unpack_from(end_char + it * n, body, pos))); pos += n * struct.calcsize(it)
                else:
                    pos += struct.calcsize(PLY_TYPES[p[0]])
            if name == "face":
                faces.append(row[0])
        if name == "vertex":
            nv = count
    return nv, faces


def expected(nv, faces):
    tris = [(f[0], f[i], f[i + 1]) for f in faces for i in range(1, len(f) - 1)]
    edge_use = Counter()
    for t in tris:
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            if a != b:
                edge_use[(min(a, b), max(a, b))] += 1
    parent = list(range(nv))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    used = set()
    for t in tris:
        used.update(t)
        for v in t[1:]:
            ra, rb = find(t[0]), find(v)
            if ra != rb:
                parent[ra] = rb
    return {
        "vertices": nv,
        "triangles": len(tris),
        "faces_by_arity": {str(k): v for k, v in sorted(Counter(len(f) for f in faces).items())},
        "edges": len(edge_use),
        "boundary_edges": sum(1 for c in edge_use.values() if c == 1),
        "non_manifold_edges": sum(1 for c in edge_use.values() if c > 2),
        "unreferenced_vertices": nv - len(used),
        "components": len({find(v) for v in used}),
    }


readers = {".obj": read_obj, ".off": read_off, ".ply": read_ply}
failures = checked = 0
for folder in sorted(os.listdir(root)):
    d = os.path.join(root, folder)
    if not os.path.isdir(d):
        continue
    for name in sorted(os.listdir(d)):
        ext = os.path.splitext(name)[1].lower()
        if ext not in readers:
            continue
        path = os.path.join(d, name)
        want = expected(*readers[ext](path))
        run = subprocess.run([texforge, "info", "--json", path], capture_output=True, text=True, timeout=120)
        if run.returncode != 0:
            print(f"FAIL {path}: exit {run.returncode}: {run.stderr.strip()}")
            failures += 1
            continue
        got = json.loads(run.stdout)
        bad = {k: (got.get(k), v) for k, v in want.items() if got.get(k) != v}
        checked += 1
        if bad:
            failures += 1
            print(f"FAIL {path}: " + ", ".join(f"{k}: texforge {g} != independent {w}" for k, (g, w) in bad.items()))
        else:
            print(f"ok   {path}: {want['vertices']} v, {want['triangles']} t, {want['components']} comp, "
                  f"{want['boundary_edges']} boundary edges")
print(f"{checked} meshes checked, {failures} failures")
sys.exit(1 if failures or checked == 0 else 0)
