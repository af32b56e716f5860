#!/usr/bin/python3
"""Python module overhead (issue 15): texforge.unwrap through the module vs the texforge CLI on a
~94k-face mesh (data/spot subdivided twice, midpoint), and whether a 1M-vertex positions array is
copied on the way in. Run by hand from the repository root after a Release build:

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py [--runs 3] [--texforge build/texforge]

Timings, median of --runs, each run interleaved (CLI, module):
  cli_process   `texforge unwrap IN -o OUT -q --report R` wall time: process start, read, unwrap,
                write (the report asks for the distortion measurement too, in both)
  module_io     read_mesh + unwrap(report=...) + write_mesh in this process (the same work, no process start)
  cli_unwrap    the CLI report's seconds.total (unwrap stages only, inside the CLI)
  module_unwrap texforge.unwrap(...) wall time alone (copy of the input mesh, option parsing,
                unwrap, distortion, JSON -> dict)
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import texforge


def subdivide(positions, triangles):
    """Midpoint subdivision: every triangle into 4 (shared edge midpoints)."""
    edges = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    uniq, inverse = np.unique(edges, axis=0, return_inverse=True)
    inverse = inverse.reshape(3, -1).T
    mid = (positions[uniq[:, 0]] + positions[uniq[:, 1]]) * 0.5
    m = inverse + len(positions)
    a, b, c = triangles.T
    ab, bc, ca = m.T
    tris = np.concatenate([np.stack([a, ab, ca], 1), np.stack([ab, b, bc], 1), np.stack([ca, bc, c], 1),
                           np.stack([ab, bc, ca], 1)])
    return np.concatenate([positions, mid]).astype(np.float32), tris.astype(np.uint32)


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--texforge", default="build/texforge")
    ap.add_argument("--mesh", default="data/spot/spot.obj")
    ap.add_argument("--levels", type=int, default=2, help="midpoint subdivisions of --mesh")
    args = ap.parse_args()

    spot = texforge.read_mesh(args.mesh)
    p, t = spot.positions.copy(), spot.triangles.copy()
    for _ in range(args.levels):
        p, t = subdivide(p, t)
    tmp = tempfile.mkdtemp(prefix="texforge-bench-")
    src = os.path.join(tmp, "in.ply")
    texforge.write_mesh(texforge.mesh(p, t), src)
    print(f"mesh: {len(p)} vertices, {len(t)} triangles ({src})")

    rows = {"cli_process": [], "module_io": [], "cli_unwrap": [], "module_unwrap": []}
    for r in range(args.runs):
        rep = os.path.join(tmp, "cli.json")
        t0 = time.perf_counter()
        subprocess.run([args.texforge, "unwrap", src, "-o", os.path.join(tmp, "cli.ply"), "-q", "--report", rep],
                       check=True)
        rows["cli_process"].append(time.perf_counter() - t0)
        with open(rep) as f:
            rows["cli_unwrap"].append(json.load(f)["seconds"]["total"])

        t0 = time.perf_counter()
        m = texforge.read_mesh(src)
        t1 = time.perf_counter()
        out, report = texforge.unwrap(m, report=os.path.join(tmp, "py.json"))
        t2 = time.perf_counter()
        texforge.write_mesh(out, os.path.join(tmp, "py.ply"))
        t3 = time.perf_counter()
        rows["module_io"].append(t3 - t0)
        rows["module_unwrap"].append(t2 - t1)
        print(f"run {r + 1}: " + ", ".join(f"{k} {v[-1]:.3f} s" for k, v in rows.items()), flush=True)

    med = {k: statistics.median(v) for k, v in rows.items()}
    print("median of %d:" % args.runs)
    for k, v in med.items():
        print(f"  {k:14s} {v:.3f} s")
    print(f"  module_io / cli_process       = {med['module_io'] / med['cli_process']:.3f}")
    print(f"  module_unwrap / cli_unwrap    = {med['module_unwrap'] / med['cli_unwrap']:.3f}"
          " (module includes the mesh copy, parse, distortion measure and JSON; the CLI number is its stages only)")

    # 1M-vertex positions on the way in.
    n = 1_000_000
    big = np.random.default_rng(1).random((n, 3), dtype=np.float32)
    tri = np.arange(3 * (n // 3), dtype=np.uint32).reshape(-1, 3)
    before = rss_bytes()
    t0 = time.perf_counter()
    m = texforge.Mesh()
    m.positions = big
    t1 = time.perf_counter()
    after_in = rss_bytes()
    m.triangles = tri
    v1 = m.positions
    v2 = m.positions
    after_view = rss_bytes()
    ptr = lambda a: a.__array_interface__["data"][0]
    d = texforge.info(m)
    after_info = rss_bytes()
    print(f"1M positions ({big.nbytes / 1e6:.1f} MB float32):")
    print(f"  Mesh.positions = array: RSS +{(after_in - before) / 1e6:.1f} MB, {1e3 * (t1 - t0):.1f} ms "
          f"(shares memory with the input: {np.shares_memory(v1, big)})")
    print(f"  two reads of mesh.positions: RSS +{(after_view - after_in) / 1e6:.1f} MB, same pointer: "
          f"{ptr(v1) == ptr(v2)}, shares memory: {np.shares_memory(v1, v2)}")
    print(f"  info(mesh) on it ({d['vertices']} vertices): pointer unchanged after the call: {ptr(m.positions) == ptr(v1)}"
          f", RSS +{(after_info - after_view) / 1e6:.1f} MB (topology it builds)")
    print(f"  peak RSS of this process: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3:.0f} MB")


if __name__ == "__main__":
    sys.exit(main())
