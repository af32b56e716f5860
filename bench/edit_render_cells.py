#!/usr/bin/python3
"""Checker cells measured on rendered views of an edited model (texforge edit benchmark, issue 16).

  /usr/bin/python3 bench/edit_render_cells.py TEXFORGE OUT_DIR [SEGMENT ...]

Reads what bench/edit_checker.sh left in OUT_DIR: edit_<tag>_<space>.obj / .glb for tag = the
segment name without spaces ("label 1" -> label1) and space = surface (texforge's way) and uv
(the naive way), and the pattern colours of its 2 x 2 checker (blue 30,30,90 x2, red 230,60,40,
white 250,250,250). Independently of edit's own report:

1. Views: a face-id mesh (every triangle its own flat colour, id + 1 in 24 bits) is written as a
   PLY from the OBJ; 26 candidate directions around the segment are rendered small by
   `texforge render --cameras` (own look-at cameras in texforge's JSON camera format), each scored
   by the segment pixels seen within 35 degrees of head-on; the best 4, at least 35 degrees
   apart, are kept. The same cameras are used for both spaces.
2. For each view: the face-id render (1 sample per pixel, so ids never blend) and the textured
   render of the edited GLB (1 sample) from the same camera. Every pixel on a face is un-projected
   exactly: the ray through the pixel centre meets its face's plane (the barycentrics of the hit
   are checked: it must lie in that face). Segment pixels = pixels whose face is in the segment.
3. Cells: segment pixels classified by the nearest pattern colour (within 45 RGB units), each
   class split into 4-connected components (on the class mask eroded by one pixel, so diagonal
   cells do not merge, then grown back). A component is dropped when it comes within 3 pixels of
   the image border, a pixel off the segment (another segment or the background), or an
   occlusion edge (neighbouring pixels whose 3D points are over 4 pixel footprints apart), or has
   under 40 pixels.
4. Per cell: its 3D points projected on the local tangent plane (the mean of its pixels' face
   normals), weighted by each pixel's area on the surface; the 2 x 2 covariance's eigenvalues
   l1 >= l2 give the aspect sqrt(l1 / l2) (1 = square; a rectangle a x b gives a / b, a rhombus
   its diagonals' ratio) and the extents sqrt(12 l); the area is the sum of the pixels' surface
   areas (area CV is given over all cells and within each colour, each cell over its colour's
   median: blended edge pixels go to the nearest colour, which trims dark cells more than bright
   ones, a few per cent of area). Cells whose pixels (or their 3-pixel surroundings) span a UV-chart seam of the OBJ are
   flagged: there the pattern may jump, so the table gives both all cells and seam-free ones.

Views are CELLS_SIZE x CELLS_SIZE pixels (default 512). Prints a table and writes OUT_DIR/cells/cells.json and OUT_DIR/cells/<tag>_<space>_<view>.png
(the textured render | the kept cells in random colours, dropped ones grey).
"""
import json
import os
import struct
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "e2e"))
from pngio import read_png, write_png  # noqa: E402

PATTERN = np.array([[30, 30, 90], [230, 60, 40], [250, 250, 250]], float)  # blue, red, white
COLOUR_TOL = 45.0
BORDER_PX = 3
MIN_PIXELS = 40
SIZE = int(os.environ.get("CELLS_SIZE", "512"))  # render width and height (pixels)
FOV = 40.0
VIEWS = 4


def read_obj(path):
    v, vt, faces, uvf, groups = [], [], [], [], []
    group = None
    for line in open(path):
        p = line.split()
        if not p:
            continue
        if p[0] == "v":
            v.append([float(x) for x in p[1:4]])
        elif p[0] == "vt":
            vt.append([float(x) for x in p[1:3]])
        elif p[0] == "g":
            group = " ".join(p[1:])
        elif p[0] == "f":
            ids = [t.split("/") for t in p[1:]]
            vi = [int(t[0]) - 1 for t in ids]
            ti = [int(t[1]) - 1 if len(t) > 1 and t[1] else -1 for t in ids]
            for k in range(1, len(vi) - 1):
                faces.append([vi[0], vi[k], vi[k + 1]])
                uvf.append([ti[0], ti[k], ti[k + 1]])
                groups.append(group)
    return np.array(v), np.array(faces), np.array(uvf), groups


def seam_pairs(faces, uvf):
    """Pairs of faces across a mesh edge whose two sides have different UVs (a chart seam)."""
    edges = {}
    for f in range(len(faces)):
        for k in range(3):
            a, b = faces[f][k], faces[f][(k + 1) % 3]
            ta, tb = uvf[f][k], uvf[f][(k + 1) % 3]
            key = (min(a, b), max(a, b))
            uv = (ta, tb) if a < b else (tb, ta)
            edges.setdefault(key, []).append((f, uv))
    pairs = set()
    for lst in edges.values():
        for i in range(len(lst)):
            for j in range(i + 1, len(lst)):
                if lst[i][1] != lst[j][1]:
                    pairs.add((min(lst[i][0], lst[j][0]), max(lst[i][0], lst[j][0])))
    return pairs


def write_faceid_ply(path, v, faces):
    n = len(faces)
    ids = np.arange(1, n + 1)
    rgb = np.stack([(ids >> 16) & 255, (ids >> 8) & 255, ids & 255], 1).astype(np.uint8)
    with open(path, "wb") as f:
        f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
                 "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
                 "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % (3 * n, n)).encode())
        vert = np.zeros(3 * n, dtype=[("p", "<f4", 3), ("c", "u1", 3)])
        vert["p"] = v[faces.reshape(-1)]
        vert["c"] = np.repeat(rgb, 3, 0)
        f.write(vert.tobytes())
        fl = np.zeros(n, dtype=[("k", "u1"), ("i", "<i4", 3)])
        fl["k"] = 3
        fl["i"] = np.arange(3 * n).reshape(n, 3)
        f.write(fl.tobytes())


def look_at(target, direction, dist, size):
    fwd = direction / np.linalg.norm(direction)
    up = np.array([0.0, 1.0, 0.0])
    if abs(fwd @ up) > 0.95:
        up = np.array([0.0, 0.0, -1.0])
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    down = np.cross(fwd, right)
    R = np.stack([right, down, fwd])
    centre = target - fwd * dist
    f = 0.5 * size / np.tan(np.radians(FOV) / 2)
    return {"R": R, "t": -R @ centre, "C": centre, "f": f, "c": size / 2.0, "size": size}


def camera_json(path, cam):
    s = cam["size"]
    doc = {"images": [{"name": "view", "width": s, "height": s,
                       "K": [[cam["f"], 0, cam["c"]], [0, cam["f"], cam["c"]], [0, 0, 1]],
                       "R": cam["R"].tolist(), "t": cam["t"].tolist()}]}
    json.dump(doc, open(path, "w"))


def png_array(path):
    w, h, depth, ch, rows = read_png(path)
    assert depth == 8
    return np.frombuffer(b"".join(bytes(r) for r in rows), np.uint8).reshape(h, w, ch)


def render(tf, model, cam, path, background):
    camera_json(path + ".json", cam)
    subprocess.run([tf, "render", model, "--cameras", path + ".json", "--samples", "1", "--shading", "textured",
                    "--background", background, "-o", path, "-q"], check=True)
    return png_array(path)[:, :, :3]


def face_ids(tf, ply, cam, path):
    img = render(tf, ply, cam, path, "0,0,0").astype(np.int64)
    return (img[:, :, 0] << 16 | img[:, :, 1] << 8 | img[:, :, 2]) - 1  # -1: background


def unproject(cam, fid, v, faces, normals):
    """3D point per pixel (ray through the pixel centre meets the face's plane), per-pixel surface
    area, and the largest distance of a hit outside its own face (0 when the ids are right)."""
    H, W = fid.shape
    u, w = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    dcam = np.stack([(u - cam["c"]) / cam["f"], (w - cam["c"]) / cam["f"], np.ones_like(u)], -1)
    dcam /= np.linalg.norm(dcam, axis=-1, keepdims=True)
    d = dcam @ cam["R"]  # world direction (R^T d_cam)
    on = fid >= 0
    f = np.where(on, fid, 0)
    n = normals[f]
    p0 = v[faces[f, 0]]
    denom = np.einsum("ijk,ijk->ij", n, d)
    t = np.einsum("ijk,ijk->ij", n, p0 - cam["C"]) / np.where(np.abs(denom) > 1e-12, denom, 1e-12)
    X = cam["C"] + t[..., None] * d
    # barycentric check
    a, b, c = v[faces[f, 0]], v[faces[f, 1]], v[faces[f, 2]]
    e0, e1, e2 = b - a, c - a, X - a
    d00, d01, d11 = (e0 * e0).sum(-1), (e0 * e1).sum(-1), (e1 * e1).sum(-1)
    d20, d21 = (e2 * e0).sum(-1), (e2 * e1).sum(-1)
    den = d00 * d11 - d01 * d01
    bb = (d11 * d20 - d01 * d21) / den
    bc = (d00 * d21 - d01 * d20) / den
    ba = 1 - bb - bc
    outside = np.maximum(0, -np.minimum(np.minimum(ba, bb), bc))
    cos_theta = np.abs(denom)
    area = (t ** 2) * dcam[..., 2] ** 3 / (cam["f"] ** 2) / np.maximum(cos_theta, 1e-3)
    foot = t * dcam[..., 2] / cam["f"]  # pixel footprint (length) at the hit, before foreshortening
    return X, area, foot, np.where(on, outside, 0), cos_theta


def shift(a, dy, dx, fill):
    out = np.full_like(a, fill)
    H, W = a.shape[:2]
    ys, yd = (slice(0, H - dy), slice(dy, H)) if dy >= 0 else (slice(-dy, H), slice(0, H + dy))
    xs, xd = (slice(0, W - dx), slice(dx, W)) if dx >= 0 else (slice(-dx, W), slice(0, W + dx))
    out[yd, xd] = a[ys, xs]
    return out


N4 = [(1, 0), (-1, 0), (0, 1), (0, -1)]


def dilate(m, r):
    for _ in range(r):
        m = m | shift(m, 1, 0, False) | shift(m, -1, 0, False) | shift(m, 0, 1, False) | shift(m, 0, -1, False)
    return m


def label(mask):
    """4-connected components by min-label propagation; 0 = none."""
    H, W = mask.shape
    big = H * W + 1
    lab = np.where(mask, np.arange(1, H * W + 1).reshape(H, W), big)
    while True:
        m = lab
        for dy, dx in N4:
            m = np.minimum(m, shift(lab, dy, dx, big))
        m = np.where(mask, m, big)
        if np.array_equal(m, lab):
            break
        lab = m
    return np.where(mask, lab, 0)


def cells_of_view(col, fid, seg_faces, X, area, foot, normals, seams):
    H, W = fid.shape
    on = fid >= 0
    seg = on & seg_faces[np.where(on, fid, 0)]
    dist = np.linalg.norm(PATTERN[None, None] - col[:, :, None, :].astype(float), axis=-1)
    cls = np.argmin(dist, -1)
    ok = seg & (dist.min(-1) < COLOUR_TOL)
    # occlusion edges: a 4-neighbour on the mesh whose point is far, or off the mesh
    occl = np.zeros((H, W), bool)
    for dy, dx in N4:
        Xn = shift(X, dy, dx, 0.0)
        onn = shift(on, dy, dx, False)
        gap = np.linalg.norm(X - Xn, axis=-1)
        occl |= on & onn & (gap > 12 * np.maximum(foot, shift(foot, dy, dx, 0.0)))
    bad = ~seg | occl
    bad[:BORDER_PX, :] = bad[-BORDER_PX:, :] = True
    bad[:, :BORDER_PX] = bad[:, -BORDER_PX:] = True
    near_bad = dilate(bad, BORDER_PX)
    # seam pixels: 4-neighbours on faces across a UV seam
    seam_px = np.zeros((H, W), bool)
    fa = np.where(on, fid, -1)
    for dy, dx in [(1, 0), (0, 1)]:
        fb = shift(fa, dy, dx, -1)
        diff = (fa >= 0) & (fb >= 0) & (fa != fb)
        ys, xs = np.nonzero(diff)
        for y, x in zip(ys, xs):
            a, b = fa[y, x], fb[y, x]
            if (min(a, b), max(a, b)) in seams:
                seam_px[y, x] = True
                seam_px[y - dy, x - dx] = True
    near_seam = dilate(seam_px, BORDER_PX)
    labels = np.zeros((H, W), np.int64)
    offset = 0
    for k in range(3):
        m = ok & (cls == k)
        core = m & shift(m, 1, 0, False) & shift(m, -1, 0, False) & shift(m, 0, 1, False) & shift(m, 0, -1, False)
        lab = label(core)
        # grow back by one pixel into the class mask
        grown = lab.copy()
        for dy, dx in N4:
            nb = shift(lab, dy, dx, 0)
            grown = np.where((grown == 0) & m & (nb > 0), nb, grown)
        labels = np.where(grown > 0, grown + offset, labels)
        offset += H * W + 1
    cells, drawn = [], np.zeros((H, W), np.int64)
    ids, inv = np.unique(labels.reshape(-1), return_inverse=True)
    inv = inv.reshape(H, W)
    for i, lid in enumerate(ids):
        if lid == 0:
            continue
        pix = inv == i
        n = int(pix.sum())
        dropped = n < MIN_PIXELS or bool((pix & near_bad).any())
        if dropped:
            drawn[pix] = -1
            continue
        P, A = X[pix], area[pix]
        nrm = (normals[fid[pix]] * A[:, None]).sum(0)
        nrm /= np.linalg.norm(nrm)
        e1 = np.cross(nrm, [1.0, 0, 0] if abs(nrm[0]) < 0.9 else [0, 1.0, 0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(nrm, e1)
        Q = np.stack([(P - P.mean(0)) @ e1, (P - P.mean(0)) @ e2], 1)
        w = A / A.sum()
        mu = (Q * w[:, None]).sum(0)
        Qc = Q - mu
        C = (Qc * w[:, None]).T @ Qc
        l2, l1 = np.linalg.eigvalsh(C)
        cells.append({"pixels": n, "area": float(A.sum()), "aspect": float(np.sqrt(l1 / max(l2, 1e-30))),
                      "long": float(np.sqrt(12 * l1)), "short": float(np.sqrt(12 * l2)),
                      "seam": bool((pix & near_seam).any()), "colour": int(labels[pix][0] // (H * W + 1))})
        drawn[pix] = len(cells)
    return cells, drawn, seg


def stats(cells):
    if not cells:
        return {"cells": 0}
    asp = np.array([c["aspect"] for c in cells])
    ar = np.array([c["area"] for c in cells])
    # Within a colour: each cell's area over its colour's median (the blended edge pixels go to
    # the nearest colour, which trims dark and bright cells differently: a bias, not the pattern).
    col = np.array([c["colour"] for c in cells])
    rel = np.concatenate([ar[col == k] / np.median(ar[col == k]) for k in range(3) if (col == k).any()])
    return {"cells": len(cells), "area_cv_within_colour": float(rel.std() / rel.mean()), "aspect_median": float(np.median(asp)), "aspect_p90": float(np.percentile(asp, 90)),
            "aspect_max": float(asp.max()), "area_cv": float(ar.std() / ar.mean()), "area_median": float(np.median(ar)),
            "side_median": float(np.median([np.sqrt(c["long"] * c["short"]) for c in cells]))}


def pick_views(tf, ply, v, faces, normals, areas, seg_faces, work):
    """Look-at cameras: 26 directions, scored by head-on segment pixels in a small render."""
    dirs = []
    for x in (-1, 0, 1):
        for y in (-1, 0, 1):
            for z in (-1, 0, 1):
                if (x, y, z) != (0, 0, 0):
                    d = np.array([x, y, z], float)
                    dirs.append(d / np.linalg.norm(d))
    segf = np.nonzero(seg_faces)[0]
    cent = v[faces[segf]].mean(1)
    scored = []
    for i, d in enumerate(dirs):  # d: viewing direction (camera -> surface)
        facing = segf[(normals[segf] @ -d) > 0.5]
        if len(facing) < 10:
            continue
        w = areas[facing] * (normals[facing] @ -d)
        target = (cent[np.searchsorted(segf, facing)] * w[:, None]).sum(0) / w.sum()
        pts = v[faces[facing]].reshape(-1, 3)
        r = np.percentile(np.linalg.norm(pts - target, axis=1), 90)
        cam = look_at(target, d, r / np.sin(np.radians(FOV) / 2) * 1.05, 96)
        fid = face_ids(tf, ply, cam, os.path.join(work, "probe.png"))
        X, area, foot, out, cos_t = unproject(cam, fid, v, faces, normals)
        on = fid >= 0
        good = on & seg_faces[np.where(on, fid, 0)] & (cos_t > np.cos(np.radians(35)))
        scored.append((float(area[good].sum()), i, target, r, d))
    scored.sort(key=lambda s: -s[0])
    chosen = []
    for s in scored:
        if s[0] <= 0:
            break
        if all(np.degrees(np.arccos(np.clip(s[4] @ c[4], -1, 1))) >= 35 for c in chosen):
            chosen.append(s)
        if len(chosen) == VIEWS:
            break
    return [look_at(s[2], s[4], s[3] / np.sin(np.radians(FOV) / 2) * 1.05, SIZE) for s in chosen], chosen


def main():
    tf, out = sys.argv[1], sys.argv[2]
    segs = sys.argv[3:] or ["label 1", "label 2", "label 0"]
    work = os.path.join(out, "cells")
    os.makedirs(work, exist_ok=True)
    report = {}
    rng = np.random.default_rng(1)
    palette = rng.integers(60, 255, (100000, 3))
    for seg in segs:
        tag = seg.replace(" ", "")
        v, faces, uvf, groups = read_obj(os.path.join(out, "edit_%s_surface.obj" % tag))
        fn = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
        areas = 0.5 * np.linalg.norm(fn, axis=1)
        normals = fn / np.maximum(2 * areas, 1e-30)[:, None]
        seg_faces = np.array([g == seg for g in groups])
        ply = os.path.join(work, "%s_faceid.ply" % tag)
        write_faceid_ply(ply, v, faces)
        cams, chosen = pick_views(tf, ply, v, faces, normals, areas, seg_faces, work)
        report[seg] = {"views": [{"direction": c[4].round(3).tolist(), "target": c[2].round(3).tolist()} for c in chosen]}
        for space in ("surface", "uv"):
            v2, faces2, uvf2, groups2 = read_obj(os.path.join(out, "edit_%s_%s.obj" % (tag, space)))
            assert np.allclose(v2, v) and np.array_equal(faces2, faces) and groups2 == groups
            seams = seam_pairs(faces2, uvf2)
            glb = os.path.join(out, "edit_%s_%s.glb" % (tag, space))
            allc, per_view, worst_out, off_px, hit_px = [], [], 0.0, 0, 0
            for k, cam in enumerate(cams):
                base = os.path.join(work, "%s_%s_%d" % (tag, space, k))
                fid = face_ids(tf, ply, cam, base + "_faceid.png")
                col = render(tf, glb, cam, base + "_colour.png", "0,255,0")
                assert (fid < len(faces)).all()
                X, area, foot, outside, _ = unproject(cam, fid, v, faces, normals)
                worst_out = max(worst_out, float(outside.max()))
                off_px += int((outside > 0.005).sum())
                hit_px += int((fid >= 0).sum())
                cells, drawn, segpx = cells_of_view(col, fid, seg_faces, X, area, foot, normals, seams)
                allc += cells
                per_view.append(dict(stats(cells), seg_pixels=int(segpx.sum()),
                                     gap_pixels_green=int(((col == [0, 255, 0]).all(-1) & (fid >= 0)).sum())))
                vis = np.where(segpx[..., None], col // 3, col)
                vis = np.where((drawn > 0)[..., None], palette[np.maximum(drawn, 0) % len(palette)], vis)
                vis = np.where((drawn < 0)[..., None], 128, vis).astype(np.uint8)
                both = np.concatenate([col, vis], 1)
                write_png(base + ".png", both.shape[1], both.shape[0], 3, both.reshape(-1).tolist())
            report[seg][space] = {"all": stats(allc), "seam_free": stats([c for c in allc if not c["seam"]]),
                                  "per_view": per_view, "max_hit_outside_face_bary": worst_out,
                                  "hits_outside_face_over_0.005": off_px / max(hit_px, 1)}
            a, s = report[seg][space]["all"], report[seg][space]["seam_free"]

            def fmt(x):
                if not x["cells"]:
                    return "no cells"
                return ("%3d cells: aspect median %.3f p90 %.3f max %.2f, area CV %.3f (within a colour %.3f), side %.4f"
                        % (x["cells"], x["aspect_median"], x["aspect_p90"], x["aspect_max"], x["area_cv"],
                           x["area_cv_within_colour"], x["side_median"]))
            print("%s %-7s all %s | seam-free %s | hits outside their face: max %.3f (barycentric), %.4f%% over 0.005"
                  % (seg, space, fmt(a), fmt(s), worst_out, 100.0 * off_px / max(hit_px, 1)), flush=True)
    json.dump(report, open(os.path.join(work, "cells.json"), "w"), indent=1)
    print("cells: %s/cells.json, views %s/<tag>_<space>_<view>.png" % (work, work))


if __name__ == "__main__":
    main()
