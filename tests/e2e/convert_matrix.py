#!/usr/bin/env python3
"""Every format to every format: the bundled Spot (OBJ + MTL + PNG, with UV seams) is converted
to each format, and each result to every other format. Vertex and triangle counts must survive
every hop, UVs must survive every hop between formats that can hold seams, the geometry must stay
within float precision (bounding box), and a format that cannot hold an attribute must say so in
a warning. Also runs the issue's OBJ -> PLY -> glTF -> OBJ chain on real shared meshes.
"""
import json
import os
import subprocess
import sys
import tempfile

texforge = os.environ["TEXFORGE"]
src = os.path.join(os.environ["TEXFORGE_SOURCE_DIR"], "data", "spot", "spot.obj")
shared = os.environ.get("TEXFORGE_SHARED_DATA", "")
formats = ["obj", "ply", "off", "stl", "wrl", "gltf", "glb"]
holds_seams = {"obj", "ply", "wrl", "gltf", "glb"}  # OFF: per-vertex only; STL: no uv at all
failures = 0


def info(path):
    r = subprocess.run([texforge, "info", "--json", path], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise RuntimeError(f"info {path}: {r.stderr.strip()}")
    return json.loads(r.stdout)


def convert(a, b):
    r = subprocess.run([texforge, "convert", "--quiet", a, "-o", b], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise RuntimeError(f"convert {a} -> {b}: {r.stderr.strip()}")
    return r.stderr


def fail(msg):
    global failures
    failures += 1
    print("FAIL", msg)


def same_box(a, b, tol=1e-6):
    return all(abs(x - y) <= tol * max(1.0, abs(x)) for k in ("min", "max") for x, y in zip(a["bounding_box"][k], b["bounding_box"][k]))


def obj_geometry(path):
    """Positions and triangles (as position triples, rotated to start at the smallest) of an OBJ,
    parsed here independently, so vertex order changes between formats do not matter."""
    pos, tris = [], []
    for line in open(path):
        t = line.split()
        if not t:
            continue
        if t[0] == "v":
            pos.append(tuple(float(x) for x in t[1:4]))
        elif t[0] == "f":
            idx = [int(c.split("/")[0]) for c in t[1:]]
            idx = [i - 1 if i > 0 else len(pos) + i for i in idx]
            for k in range(1, len(idx) - 1):
                tri = [pos[idx[0]], pos[idx[k]], pos[idx[k + 1]]]
                m = tri.index(min(tri))
                tris.append(tuple(tri[m:] + tri[:m]))
    return sorted(set(pos) & {p for t in tris for p in t}), sorted(tris)


def close(a, b):
    return all(abs(x - y) <= 1e-6 * max(1.0, abs(x)) for x, y in zip(a, b))


def compare(ref, got, label, uv_expected):
    for key in ("vertices", "triangles", "components", "boundary_edges", "genus"):
        if got[key] != ref[key]:
            fail(f"{label}: {key} {got[key]} != {ref[key]}")
    if not same_box(ref, got):
        fail(f"{label}: bounding box {got['bounding_box']} != {ref['bounding_box']}")
    if uv_expected:
        if not got["attributes"]["uv"]:
            fail(f"{label}: uv lost")
        elif got["uv_charts"] != ref["uv_charts"]:
            fail(f"{label}: uv charts {got['uv_charts']} != {ref['uv_charts']}")


with tempfile.TemporaryDirectory() as tmp:
    ref = info(src)
    hops = 0
    for a in formats:
        pa = os.path.join(tmp, f"first.{a}")
        try:
            warn = convert(src, pa)
            compare(ref, info(pa), f"obj->{a}", a in holds_seams)
            if a not in holds_seams and "warning" not in warn:
                fail(f"obj->{a}: dropped UVs without a warning")
            for b in formats:
                pb = os.path.join(tmp, f"second_{a}.{b}")
                convert(pa, pb)
                compare(ref, info(pb), f"obj->{a}->{b}", a in holds_seams and b in holds_seams)
                hops += 1
        except RuntimeError as e:
            fail(str(e))
    print(f"{hops} second hops checked")

    if shared and os.path.isdir(os.path.join(shared, "meshes")):
        for rel in ["meshes/spot/spot_triangulated.obj", "meshes/camel/camel_b.obj", "meshes/fandisk/fandisk.obj",
                    "meshes/teapot/teapot.obj", "meshes/max-planck/decimated-max.obj"]:
            p = os.path.join(shared, rel)
            try:
                r0 = info(p)
                chain = [p]
                for ext in ("ply", "gltf", "obj"):
                    chain.append(os.path.join(tmp, f"chain_{os.path.basename(p)}.{ext}"))
                    convert(chain[-2], chain[-1])
                compare(r0, info(chain[-1]), f"{rel} obj->ply->gltf->obj", r0["attributes"]["uv"])
                (p0, t0), (p1, t1) = obj_geometry(p), obj_geometry(chain[-1])
                if len(p0) != len(p1) or not all(close(a, b) for a, b in zip(p0, p1)):
                    fail(f"{rel}: positions changed beyond float precision")
                if len(t0) != len(t1) or not all(close(sum(a, ()), sum(b, ())) for a, b in zip(t0, t1)):
                    fail(f"{rel}: triangles changed (winding or connectivity)")
                print(f"ok   {rel}: obj->ply->gltf->obj keeps {r0['vertices']} v, {r0['triangles']} t")
            except RuntimeError as e:
                fail(str(e))
    else:
        print("shared data absent: real-mesh chain skipped")

print(f"convert matrix: {failures} failures")
sys.exit(1 if failures else 0)
