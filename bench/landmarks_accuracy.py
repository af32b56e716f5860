#!/usr/bin/python3
"""Single-photo accuracy (bench/landmarks_accuracy.sh): parallel vs perspective landmark cameras.

The Max Planck bust (../shared/data/meshes/max-planck, 10,540 faces) gets a procedural colour
(vertex colours: a smooth colour field plus 3D stripes, a function of position only) and is
photographed by `texforge render` through a known frontal pinhole camera at a distance of
DIST x the head's height (chin to crown ~ 0.7 x the bust's). Landmarks: 3 (eyes, nose tip: the
paper's) or 6 (+ mouth corners, chin) vertices, projected by the true camera plus uniform
+-2 px click noise (TRIALS random trials). `texforge texture --image --landmarks` textures the mesh
with --landmark-model orthographic or perspective (perspective needs 6); the result and the truth
are rendered at held-out views (yaw +-15 and +-30 degrees around the head, same distance) and
compared the mvtex evaluator's way: pooled-MSE PSNR over the truth's object mask, composited over
black, restricted to the surface the photo saw ("seen": not magenta when the truth mesh is
textured through the true camera with --fill-color 255,0,255). Also: a reference through the true
camera, a decimated (coarse) head with and without --refine, and the grazing limit (--min-cos) and
unseen fill (--fill) measured over the whole object mask.

usage: landmarks_accuracy.py TEXFORGE DECIMATE MESH OUTDIR [TRIALS]
Prints markdown tables; writes OUTDIR/results.json.
"""
import json
import math
import os
import random
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "e2e"))
from pngio import read_png  # noqa: E402

TEXFORGE, DECIMATE, MESH, OUT = sys.argv[1:5]
TRIALS = int(sys.argv[5]) if len(sys.argv) > 5 else 3
SIZE = 384
os.makedirs(OUT, exist_ok=True)


class Failed(Exception):
    pass


def run(*args, may_fail=False):
    t0 = time.time()
    p = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    if p.returncode != 0:
        if may_fail:
            raise Failed(p.stderr.strip())
        raise SystemExit("FAILED (%d): %s\n%s" % (p.returncode, " ".join(map(str, args)), p.stderr))
    return p.stdout, time.time() - t0


def read_obj(path):
    V, F = [], []
    for line in open(path):
        if line.startswith("v "):
            V.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            idx = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
            F += [(idx[0], idx[j], idx[j + 1]) for j in range(1, len(idx) - 1)]
    return V, F


V, F = read_obj(MESH)
lo = [min(v[k] for v in V) for k in range(3)]
hi = [max(v[k] for v in V) for k in range(3)]
height = hi[1] - lo[1]          # the bust, neck included
head = 0.7 * height             # chin to crown
# The face looks towards +z (the nose tip is the vertex of largest z), y up.
nose = max(range(len(V)), key=lambda i: V[i][2])
centre = [(lo[0] + hi[0]) / 2, V[nose][1] + 0.1 * head, (lo[2] + hi[2]) / 2]


def colour(p):
    """Procedural sRGB colour in 0..255: a smooth field plus stripes ~ head / 14 apart."""
    x, y, z = ((p[k] - lo[k]) / height for k in range(3))
    s = 0.5 + 0.5 * math.sin(2 * math.pi * (10 * x + 6 * y + 3 * z))
    r = 0.25 + 0.55 * (0.5 + 0.5 * math.sin(5.1 * y + 1.3 * z)) * (0.6 + 0.4 * s)
    g = 0.2 + 0.6 * (0.5 + 0.5 * math.cos(4.3 * x - 2.1 * z)) * (1 - 0.5 * s)
    b = 0.2 + 0.6 * (0.5 + 0.5 * math.sin(3.7 * z + 2.9 * x + 1.0)) * (0.5 + 0.5 * s)
    return [int(round(255 * min(max(c, 0), 1))) for c in (r, g, b)]


truth = os.path.join(OUT, "truth.ply")
with open(truth, "w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face %d\n"
            "property list uchar int vertex_indices\nend_header\n" % (len(V), len(F)))
    for v in V:
        f.write("%.6f %.6f %.6f %d %d %d\n" % (*v, *colour(v)))
    for t in F:
        f.write("3 %d %d %d\n" % t)


def camera(dist_heads, yaw_deg, name):
    """Pinhole at dist_heads x head from the centre, yaw around +y (0 = frontal, on +z), head ~ 80% of the frame."""
    d = dist_heads * head
    a = math.radians(yaw_deg)
    eye = [centre[0] + d * math.sin(a), centre[1], centre[2] + d * math.cos(a)]
    fwd = [centre[k] - eye[k] for k in range(3)]
    n = math.sqrt(sum(c * c for c in fwd))
    zc = [c / n for c in fwd]
    yc = [0.0, -1.0, 0.0]  # image y down = world -y
    xc = [yc[1] * zc[2] - yc[2] * zc[1], yc[2] * zc[0] - yc[0] * zc[2], yc[0] * zc[1] - yc[1] * zc[0]]
    yc = [zc[1] * xc[2] - zc[2] * xc[1], zc[2] * xc[0] - zc[0] * xc[2], zc[0] * xc[1] - zc[1] * xc[0]]
    R = [xc, yc, zc]
    t = [-sum(R[r][k] * eye[k] for k in range(3)) for r in range(3)]
    fpx = 0.8 * SIZE * (d - 0.5 * (hi[2] - lo[2])) / (1.15 * head)
    return {"name": name, "image": name + ".png", "width": SIZE, "height": SIZE,
            "K": [[fpx, 0, SIZE / 2], [0, fpx, SIZE / 2], [0, 0, 1]], "R": R, "t": t}


def project(cam, X):
    c = [sum(cam["R"][r][k] * X[k] for k in range(3)) + cam["t"][r] for r in range(3)]
    K = cam["K"]
    return [K[0][0] * c[0] / c[2] + K[0][2], K[1][1] * c[1] / c[2] + K[1][2]]


def frontmost(x, y, r=4.0):
    """The vertex of largest z (facing the photo) within r of the line (x, y, *)."""
    best = None
    for i, v in enumerate(V):
        if (v[0] - x) ** 2 + (v[1] - y) ** 2 <= r * r and (best is None or v[2] > V[best][2]):
            best = i
    return best


nx, ny = V[nose][0], V[nose][1]
u = head / 230.0  # ~ mm per unit: eyes 64 mm apart, mouth 50 mm wide, chin 70 mm below the nose tip
LANDMARKS = {
    "eye_r": frontmost(nx - 32 * u, ny + 36 * u), "eye_l": frontmost(nx + 32 * u, ny + 36 * u), "nose": nose,
    "mouth_r": frontmost(nx - 25 * u, ny - 33 * u), "mouth_l": frontmost(nx + 25 * u, ny - 33 * u),
    "chin": frontmost(nx, ny - 72 * u),
}
SETS = {3: ["eye_r", "eye_l", "nose"], 6: ["eye_r", "eye_l", "nose", "mouth_r", "mouth_l", "chin"]}
YAWS = [-30, -15, 15, 30]


def read_rgb(path):
    w, h, depth, ch, rows = read_png(path)
    return w, h, ch, rows


def scene(dist):
    """Photo, held-out cameras, truth renders, object and seen masks at one distance."""
    d = os.path.join(OUT, "d%g" % dist)
    os.makedirs(d, exist_ok=True)
    cams = [camera(dist, 0, "photo")] + [camera(dist, y, "yaw%+d" % y) for y in YAWS]
    js = os.path.join(d, "cameras.json")
    json.dump({"images": cams}, open(js, "w"))
    json.dump({"images": cams[:1]}, open(os.path.join(d, "photo_camera.json"), "w"))
    for c in cams:
        run(TEXFORGE, "render", truth, "--cameras", js, "--camera", c["name"], "--shading", "textured",
            "--background", "0,0,0", "--samples", "16", "-o", os.path.join(d, c["name"] + ".png"), "-q")
        if c["name"] != "photo":
            run(TEXFORGE, "render", truth, "--cameras", js, "--camera", c["name"], "--shading", "mask",
                "--samples", "1", "-o", os.path.join(d, c["name"] + "_mask.png"), "-q")
    # Seen: the truth textured through the true camera with a magenta fill.
    seen_glb = os.path.join(d, "seen.glb")
    run(TEXFORGE, "texture", MESH, "--cameras", os.path.join(d, "photo_camera.json"), "--images", d,
        "--fill-color", "255,0,255", "--min-cos", "0.1", "--resolution", "1024", "-o", seen_glb, "-q")
    views = []
    for y in YAWS:
        name = "yaw%+d" % y
        run(TEXFORGE, "render", seen_glb, "--cameras", js, "--camera", name, "--shading", "textured",
            "--background", "0,0,0", "--samples", "1", "-o", os.path.join(d, name + "_seen.png"), "-q")
        w, h, ch, gt = read_rgb(os.path.join(d, name + ".png"))
        _, _, mch, mk = read_rgb(os.path.join(d, name + "_mask.png"))
        _, _, sch, sn = read_rgb(os.path.join(d, name + "_seen.png"))
        obj, seen = bytearray(w * h), bytearray(w * h)
        for yy in range(h):
            for xx in range(w):
                i = yy * w + xx
                if mk[yy][xx * mch] < 128:
                    continue
                obj[i] = 1
                p = sn[yy][xx * sch:xx * sch + 3]
                magenta = abs(p[0] - 255) <= 12 and p[1] <= 12 and abs(p[2] - 255) <= 12
                seen[i] = 0 if magenta or max(p) <= 10 else 1
        views.append({"name": name, "gt": (w, h, ch, gt), "obj": obj, "seen": seen})
    truth_lm = {k: project(cams[0], V[v]) for k, v in LANDMARKS.items()}
    return {"dir": d, "cams": js, "photo": os.path.join(d, "photo.png"), "views": views, "truth_lm": truth_lm,
            "photo_camera": os.path.join(d, "photo_camera.json")}


def score(sc, glb, tag):
    """PSNR (dB) of pooled MSE over seen pixels and over the whole object mask, all held-out views."""
    sse_seen = n_seen = sse_all = n_all = 0
    for v in sc["views"]:
        out = os.path.join(sc["dir"], tag + "_" + v["name"] + ".png")
        run(TEXFORGE, "render", glb, "--cameras", sc["cams"], "--camera", v["name"], "--shading", "textured",
            "--background", "0,0,0", "--samples", "16", "-o", out, "-q")
        w, h, ch, gt = v["gt"]
        _, _, rch, rs = read_rgb(out)
        obj, seen = v["obj"], v["seen"]
        for yy in range(h):
            g, r = gt[yy], rs[yy]
            for xx in range(w):
                i = yy * w + xx
                if not obj[i]:
                    continue
                e = sum((g[xx * ch + c] - r[xx * rch + c]) ** 2 for c in range(3))
                sse_all += e
                n_all += 3
                if seen[i]:
                    sse_seen += e
                    n_seen += 3
    psnr = lambda s, n: 10 * math.log10(255.0 ** 2 / max(s / max(n, 1), 1e-12))
    return psnr(sse_seen, n_seen), psnr(sse_all, n_all), n_seen / max(n_all, 1)


def texture(mesh, sc, tag, model=None, n=None, rng=None, extra=(), noise=2.0):
    glb = os.path.join(sc["dir"], tag + ".glb")
    rep = os.path.join(sc["dir"], tag + ".json")
    if model is None:  # the true camera
        args = ["--cameras", sc["photo_camera"], "--images", sc["dir"]]
    else:
        lm = []
        for k in SETS[n]:
            p = sc["truth_lm"][k]
            # A point (the fine mesh's vertex): on the coarse head it snaps to the nearest vertex's normal.
            lm.append({"point": V[LANDMARKS[k]], "pixel": [p[0] + rng.uniform(-noise, noise), p[1] + rng.uniform(-noise, noise)]})
        lj = os.path.join(sc["dir"], tag + "_landmarks.json")
        json.dump({"landmarks": lm}, open(lj, "w"))
        args = ["--image", sc["photo"], "--landmarks", lj, "--landmark-model", model]
    try:
        _, secs = run(TEXFORGE, "texture", mesh, *args, "--resolution", "1024", "-o", glb, "--report", rep, "-q", *extra,
                      may_fail=model is not None)
    except Failed as e:  # a noisy fit texforge refuses (mirrored, behind): counted, not scored
        return {"tag": tag, "error": str(e)}
    r = json.load(open(rep))
    ps, pa, cov = score(sc, glb, tag)
    return {"tag": tag, "psnr_seen": ps, "psnr_all": pa, "seen_fraction": cov, "seconds": secs,
            "loo_rms_px": r.get("landmark_loo_rms_px"), "rms_px": r.get("landmark_rms_px"),
            "faces": r.get("faces"), "area_unseen_fraction": r.get("area_unseen_fraction"),
            "refine": r.get("refine")}


def mean(xs):
    return sum(xs) / len(xs) if xs else float("nan")


results = {"landmark_vertices": LANDMARKS, "head_units": head, "trials": TRIALS, "size": SIZE, "runs": []}
CONFIGS = [("orthographic", 3), ("orthographic", 6), ("perspective", 6)]
DISTS = [float(x) for x in os.environ.get("DISTS", "2,4,10").split(",")]
print("## Held-out PSNR (dB, seen surface), Max Planck bust 10,540 faces, %d trials of +-2 px noise" % TRIALS)
print()
print("| distance (head heights) | true camera | " + " | ".join("%s %d pts" % c for c in CONFIGS) + " |")
print("|---|---|" + "---|" * len(CONFIGS))
scenes = {}
ONLY = os.environ.get("ONLY", "")
for dist in DISTS:
    sc = scenes[dist] = scene(dist)
    if ONLY:
        continue
    ref = texture(MESH, sc, "true")
    ref["dist"] = dist
    results["runs"].append(ref)
    row = ["%g" % dist, "%.2f" % ref["psnr_seen"]]
    for model, n in CONFIGS:
        rng = random.Random(1000 * n + int(10 * dist))
        rs, failed = [], 0
        for trial in range(TRIALS):
            r = texture(MESH, sc, "%s%d_t%d" % (model[:5], n, trial), model, n, rng)
            r.update(dist=dist, model=model, points=n, trial=trial)
            results["runs"].append(r)
            if "error" in r:
                failed += 1
            else:
                rs.append(r["psnr_seen"])
        row.append(("%.2f (%.2f-%.2f)" % (mean(rs), min(rs), max(rs)) if rs else "-") +
                   (", %d refused" % failed if failed else ""))
    print("| " + " | ".join(row) + " |", flush=True)
json.dump(results, open(os.path.join(OUT, "results.json"), "w"), indent=1)

# Coarse head: decimated, with and without --refine, at the first distance.
faces = int(os.environ.get("COARSE_FACES", "1000"))
coarse = os.path.join(OUT, "coarse.obj")
run(DECIMATE, MESH, coarse, faces)
sc = scenes[DISTS[0]]
# Exact (noise-free) 6-point perspective landmarks: what --refine and --vertex-colors do when the
# camera is right, on the coarse head and (for reference) the full one.
print()
print("## Exact landmarks (6, perspective), distance %g: held-out PSNR (dB, seen surface)" % DISTS[0])
print()
print("| mesh | options | faces textured | PSNR | seconds |")
print("|---|---|---|---|---|")
for name, m in (("coarse %d" % faces, coarse), ("full 10,540", MESH)):
    for opts in ((), ("--refine",), ("--refine", "--refine-pixels", "8"), ("--vertex-colors",),
                 ("--vertex-colors", "--refine", "--refine-pixels", "8"), ("--vertex-colors", "--refine", "--refine-pixels", "2")):
        if m == MESH and "--vertex-colors" not in opts and opts:
            continue
        tag = "exact_%s_%s" % ("c" if m == coarse else "f", "_".join(o.strip("-") for o in opts) or "plain")
        r = texture(m, sc, tag, "perspective", 6, random.Random(0), opts, noise=0.0)
        r.update(dist=DISTS[0], exact=True, mesh=name, options=list(opts))
        results["runs"].append(r)
        print("| %s | %s | %s | %s | %.1f |" % (name, " ".join(opts) or "(none)", r.get("faces", "-"),
              "%.2f" % r["psnr_seen"] if "psnr_seen" in r else r.get("error"), r.get("seconds", 0)), flush=True)
if ONLY:
    sys.exit(0)
print()
print("## Coarse head (%d faces), distance %g: held-out PSNR (dB, seen surface), mean of %d trials" % (faces, DISTS[0], min(TRIALS, 3)))
print()
print("| landmarks | plain | --refine | faces after refine | seconds plain / refine |")
print("|---|---|---|---|---|")
for model, n in CONFIGS:
    cols = {}
    for refine in (False, True):
        rng = random.Random(77 + n)  # the same noisy clicks with and without --refine
        rs = []
        for trial in range(min(TRIALS, 3)):
            extra = ("--refine",) if refine else ()
            r = texture(coarse, sc, "coarse_%s%d_%s_t%d" % (model[:5], n, "r" if refine else "p", trial), model, n, rng, extra)
            r.update(dist=DISTS[0], model=model, points=n, trial=trial, coarse=faces, refined=refine)
            results["runs"].append(r)
            if "error" not in r:
                rs.append(r)
        cols[refine] = rs
    p, q = cols[False], cols[True]
    if not p or not q:
        print("| %s %d pts | %d of %d refused | %d refused | | |" % (model, n, 3 - len(p), 3, 3 - len(q)))
        continue
    print("| %s %d pts | %.2f | %.2f | %s | %.1f / %.1f |" % (
        model, n, mean([r["psnr_seen"] for r in p]), mean([r["psnr_seen"] for r in q]),
        q[0]["refine"]["faces_after"] if q[0]["refine"] else "-", mean([r["seconds"] for r in p]),
        mean([r["seconds"] for r in q])), flush=True)
json.dump(results, open(os.path.join(OUT, "results.json"), "w"), indent=1)

# Grazing limit and unseen fill, through the true camera, whole object mask (seen + unseen).
print()
print("## Grazing limit and unseen fill (true camera, distance %g): held-out PSNR over the whole object (dB)" % DISTS[0])
print()
print("| --min-cos | --fill nearest | --fill atlas | unseen area |")
print("|---|---|---|---|")
for mc in (0.1, 0.2, 0.3, 0.4, 0.5):
    row = []
    for fill in ("nearest", "atlas"):
        r = texture(MESH, sc, "graze%g_%s" % (mc, fill), extra=("--min-cos", str(mc), "--fill", fill))
        r.update(dist=DISTS[0], min_cos=mc, fill=fill)
        results["runs"].append(r)
        row.append(r)
    print("| %g | %.2f | %.2f | %.1f%% |" % (mc, row[0]["psnr_all"], row[1]["psnr_all"], 100 * row[0]["area_unseen_fraction"]),
          flush=True)
json.dump(results, open(os.path.join(OUT, "results.json"), "w"), indent=1)
