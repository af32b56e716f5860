#!/usr/bin/python3
"""Compare `texforge stats --json` with uvmetrics.py (the reference definitions) metric by metric.

texforge stores positions and UVs as float32; uvmetrics parses the file's decimals as float64. On
slivers that difference alone moves Sander stretch by ~1e-4 and a few texel centres across chart
borders, so the strict comparison (1e-6 relative, texel counts exact) runs on a float32-exact copy
of each input: every v/vt coordinate is rounded to float32 and written as the shortest decimal of
that value, which both programs then read to the same binary number. The original files are also
compared, at 1e-3 relative with texel counts within 1e-5 of the covered texels, to show float32
rounding is the only difference. mirrored_faces (not in uvmetrics) is recomputed here from
uvmetrics' own charts_of() and signed UV areas.

Cases: spot and camel_b as shipped; camel_b with its UVs scaled into [0,1]^2 (the shipped UVs lie
far outside, so nothing is rasterized); spot folded at u = 0.5 (flips, mirrored charts, same-chart
and cross-chart overlaps); a jittered grid whose UVs fold over their neighbours.
usage: stats_uvmetrics.py UVMETRICS_PY   (env TEXFORGE, TEXFORGE_SHARED_DATA)
"""
import json
import os
import random
import struct
import subprocess
import sys
import tempfile

KEYS = ["faces", "charts", "angle_rms_deg", "angle_max_deg", "l2_stretch", "linf_stretch", "area_distortion",
        "flipped", "mirrored_faces", "degenerate_uv", "seam_ratio", "utilization", "overlap_texels", "overlap_fraction",
        "uv_in_unit_square"]
TEXEL_KEYS = {"utilization", "overlap_texels", "overlap_fraction"}


def f32(x):
    return struct.unpack("f", struct.pack("f", float(x)))[0]


def rewrite_obj(src, dst, uv_map=None):
    """Copy an OBJ with v/vt rounded to float32 (written exactly); uv_map(u, v) -> (u, v) first."""
    out = []
    with open(src) as fh:
        for line in fh:
            t = line.split()
            if t and t[0] == "v":
                out.append("v " + " ".join(repr(f32(x)) for x in t[1:4]) + "\n")
            elif t and t[0] == "vt":
                u, v = float(t[1]), float(t[2])
                if uv_map:
                    u, v = uv_map(u, v)
                out.append("vt %r %r\n" % (f32(u), f32(v)))
            else:
                out.append(line)
    with open(dst, "w") as fh:
        fh.write("".join(out))


def uv_bbox(path):
    us, vs = [], []
    with open(path) as fh:
        for line in fh:
            if line.startswith("vt "):
                t = line.split()
                us.append(float(t[1]))
                vs.append(float(t[2]))
    return min(us), min(vs), max(us), max(vs)


def jittered_grid(dst, n=120, seed=3):
    rnd = random.Random(seed)
    lines = []
    for y in range(n + 1):
        for x in range(n + 1):
            lines.append("v %r %r %r\n" % (f32(x + rnd.uniform(-0.3, 0.3)), f32(y + rnd.uniform(-0.3, 0.3)),
                                           f32(rnd.uniform(-0.3, 0.3))))
    for y in range(n + 1):
        for x in range(n + 1):
            lines.append("vt %r %r\n" % (f32((x + rnd.uniform(-0.6, 0.6)) / (n + 2) + 0.01),
                                         f32((y + rnd.uniform(-0.6, 0.6)) / (n + 2) + 0.01)))
    for y in range(n):
        for x in range(n):
            i = y * (n + 1) + x + 1
            for a, b, c in ((i, i + 1, i + n + 2), (i, i + n + 2, i + n + 1)):
                lines.append("f %d/%d %d/%d %d/%d\n" % (a, a, b, b, c, c))
    with open(dst, "w") as fh:
        fh.write("".join(lines))


def mirrored_faces(tool, path):
    """uvmetrics has no mirrored count: faces of charts (its charts_of) with more CW than CCW faces."""
    sys.path.insert(0, os.path.dirname(tool))
    import numpy as np
    import uvmetrics
    V, T, F, FT, _ = uvmetrics.prepare(path)
    n, label = uvmetrics.charts_of(FT, len(F))
    uv = T[FT]
    d1, d2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    area = 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    ok = np.abs(area) > 1e-12 * max(np.abs(area).sum(), 1e-300)
    pos = np.bincount(label, (area > 0) & ok, n)
    neg = np.bincount(label, (area < 0) & ok, n)
    return int((neg > pos)[label].sum())


def run_both(tool, texforge, path, res):
    ref = json.loads(subprocess.run(["/usr/bin/python3", tool, path, "--res", str(res)], check=True,
                                    capture_output=True, text=True).stdout)
    ref["mirrored_faces"] = mirrored_faces(tool, path)
    ours = json.loads(subprocess.run([texforge, "stats", "--json", "--resolution", str(res), path], check=True,
                                     capture_output=True, text=True).stdout)
    return ours, ref


def compare(name, ours, ref, rel, texel_slack=0):
    ok = True
    print("%s:" % name)
    for k in KEYS:
        a, b = ours[k], ref[k]
        if isinstance(b, bool) or isinstance(a, bool):
            good = a == b
        elif k in TEXEL_KEYS and texel_slack:
            scale = {"utilization": ref["raster_res"] ** 2, "overlap_texels": 1,
                     "overlap_fraction": max(ref["utilization"] * ref["raster_res"] ** 2, 1)}[k]
            good = abs(a - b) * scale <= texel_slack
        elif isinstance(b, int) and k != "utilization" and k != "overlap_fraction":
            good = a == b
        else:
            good = abs(a - b) <= rel * max(abs(a), abs(b)) or abs(a - b) <= 1e-12
        ok &= good
        print("  %-18s texforge %-22r uvmetrics %-22r %s" % (k, a, b, "ok" if good else "MISMATCH"))
    return ok


def main():
    tool = sys.argv[1]
    texforge = os.environ["TEXFORGE"]
    meshes = os.path.join(os.environ["TEXFORGE_SHARED_DATA"], "meshes")
    spot = os.path.join(meshes, "spot", "spot_triangulated.obj")
    camel = os.path.join(meshes, "camel", "camel_b.obj")
    tmp = tempfile.mkdtemp(prefix="stats_uvmetrics.")
    ok = True
    cases = []
    for src in (spot, camel):
        dst = os.path.join(tmp, os.path.basename(src).replace(".obj", "_f32.obj"))
        rewrite_obj(src, dst)
        cases.append((dst, 2048))
    u0, v0, u1, v1 = uv_bbox(camel)
    side = max(u1 - u0, v1 - v0)
    dst = os.path.join(tmp, "camel_b_unit_f32.obj")
    rewrite_obj(camel, dst, lambda u, v: ((u - u0) / side * 0.98 + 0.01, (v - v0) / side * 0.98 + 0.01))
    cases.append((dst, 2048))
    dst = os.path.join(tmp, "spot_folded_f32.obj")
    rewrite_obj(spot, dst, lambda u, v: (abs(u - 0.5) + 0.05, v))
    cases.append((dst, 1024))
    dst = os.path.join(tmp, "grid_folds_f32.obj")
    jittered_grid(dst)
    cases.append((dst, 1024))
    for path, res in cases:
        ours, ref = run_both(tool, texforge, path, res)
        ok &= compare("%s @%d (float32-exact copy)" % (os.path.basename(path), res), ours, ref, 1e-6)
    for src in (spot, camel):
        ours, ref = run_both(tool, texforge, src, 2048)
        slack = max(1.0, 1e-5 * ref["utilization"] * 2048 ** 2)
        ok &= compare("%s @2048 (original decimals)" % os.path.basename(src), ours, ref, 1e-3, slack)
    print("stats_uvmetrics:", "OK" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
