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
import ctypes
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


class _MallInfo2(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks",
                                                "fsmblks", "uordblks", "fordblks", "keepcost")]


_libc = ctypes.CDLL(None)
_libc.mallinfo2.restype = _MallInfo2


def heap_in_use():
    """Bytes malloc has handed out and not had back (glibc mallinfo2: arenas + mmapped blocks);
    the C++ vectors and numpy's buffers both come from malloc."""
    mi = _libc.mallinfo2()
    return mi.uordblks + mi.hblkhd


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

    if args.runs == 0:  # --runs 0: only the 1M-vertex measurement below
        rows = {}
    med = {k: statistics.median(v) for k, v in rows.items()}
    print("median of %d:" % args.runs)
    for k, v in med.items():
        print(f"  {k:14s} {v:.3f} s")
    if med:
        report_ratios(rows, med)
    measure_1m()  # main's meshes stay alive meanwhile: nothing is freed during the measurement


def report_ratios(rows, med):
    print(f"  module_io / cli_process       = {med['module_io'] / med['cli_process']:.3f}"
          f" (median of per-run ratios {statistics.median(a / b for a, b in zip(rows['module_io'], rows['cli_process'])):.3f})")
    print(f"  module_unwrap / cli_unwrap    = {med['module_unwrap'] / med['cli_unwrap']:.3f}"
          f" (median of per-run ratios {statistics.median(a / b for a, b in zip(rows['module_unwrap'], rows['cli_unwrap'])):.3f};"
          " the module's time includes the mesh copy, option parsing, distortion measure and JSON -> dict;"
          " the CLI's is its unwrap stages only)")
    print(f"  load average after: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")


def measure_1m():
    """1M-vertex positions on the way in (a fresh function scope: nothing else is freed meanwhile)."""
    n = 1_000_000
    big = np.random.default_rng(1).random((n, 3), dtype=np.float32)
    tri = np.arange(3 * (n // 3), dtype=np.uint32).reshape(-1, 3)
    heap0, rss0 = heap_in_use(), rss_bytes()
    t0 = time.perf_counter()
    m = texforge.Mesh()
    m.positions = big
    t1 = time.perf_counter()
    heap1, rss1 = heap_in_use(), rss_bytes()
    m.triangles = tri
    heap2 = heap_in_use()
    v1 = m.positions
    v2 = m.positions
    heap3 = heap_in_use()
    ptr = lambda a: a.__array_interface__["data"][0]
    d = texforge.info(m)
    w = m.positions
    print(f"1M positions ({big.nbytes / 1e6:.1f} MB float32):")
    print(f"  Mesh.positions = array: heap +{(heap1 - heap0) / 1e6:.2f} MB, RSS +{(rss1 - rss0) / 1e6:.1f} MB, "
          f"{1e3 * (t1 - t0):.1f} ms; the Mesh's storage shares memory with the input array: {np.shares_memory(v1, big)}")
    print(f"  two reads of mesh.positions: heap +{(heap3 - heap2) / 1e6:.3f} MB, same data pointer: {ptr(v1) == ptr(v2)}, "
          f"base is the Mesh: {v1.base is m}")
    print(f"  info(mesh) ({d['vertices']} vertices): the storage pointer is the same after the call: {ptr(w) == ptr(v1)}")


if __name__ == "__main__":
    sys.exit(main())
