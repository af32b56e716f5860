#!/usr/bin/env python3
"""Reference silhouettes of the Middlebury sparse rings (dinoSparseRing, templeSparseRing: white
plaster on black, 16 calibrated photos) for bench/capture_real.sh, made without texforge: a
hysteresis threshold on luminance (seeds above 0.19, the Middlebury recipe's threshold; grown into
connected pixels above LOW = 0.12: the dark stand behind the dino reaches 0.08-0.10, the plaster's
shadows mostly stay above 0.12), connected components under 400 pixels dropped (bright specks on
the stand), enclosed holes filled when under 150 pixels, or under 4000 pixels and not black (10th
percentile of their luminance > 0.03: a shadowed crevice of the plaster, not the black backdrop
seen through a gap). The temple stands on a grey cloth as bright as its shadows: there
--max-blue-red 0.64 --close 5 also call bluish-grey pixels backdrop (the plaster is cream: B/R
~0.5, the cloth ~0.69) and close the notches this cuts (radius 5, only over pixels above 0.08,
so the black gaps between the columns stay open). Then optional per-view polygon edits (--edits JSON: {"<stem>": [{"op":
"add"|"erase", "polygon": [[x, y], ...]}]}; none are used so far: the overlays looked right).

  capture_middlebury.py OUT_DIR --photos DIR [--low 0.12] [--max-blue-red R --close N] [--edits JSON]

DIR holds the ring's photos and its *_par.txt. OUT_DIR gets scene.json (cameras = that par.txt),
masks/<stem>.png (255 = object), README.md and overlay.png (every photo, brightened, its mask
outline in red) to check the masks by eye.
"""
import argparse
import json
import os
import sys

import numpy as np
from scipy import ndimage

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, '..', 'tests', 'e2e'))
from png_read import read_png  # noqa: E402
from pngio import write_png  # noqa: E402

HIGH, LOW, MIN_COMPONENT, MAX_HOLE, MAX_SHADOW_HOLE, SHADOW_P10 = 0.19, 0.12, 400, 150, 4000, 0.03


def polygon_mask(shape, pts):
    """Pixels whose centres (x + 0.5, y + 0.5) lie inside the polygon pts [[x, y], ...]."""
    h, w = shape
    ys, xs = np.mgrid[0:h, 0:w]
    px, py = xs + 0.5, ys + 0.5
    inside = np.zeros(shape, bool)
    n = len(pts)
    for i in range(n):
        x0, y0 = pts[i]
        x1, y1 = pts[(i + 1) % n]
        if y0 == y1:
            continue
        cross = ((y0 > py) != (y1 > py)) & (px < x0 + (py - y0) * (x1 - x0) / (y1 - y0))
        inside ^= cross
    return inside


def disk(r):
    return np.add.outer(np.arange(-r, r + 1) ** 2, np.arange(-r, r + 1) ** 2) <= r * r


def segment(rgb, low=LOW, max_blue_red=None, close=0):
    f = rgb[..., :3].astype(np.float64)
    lum = (f @ np.array([0.2126, 0.7152, 0.0722])) / 255.0
    lum_all = lum
    if max_blue_red:  # a warm object on a neutral backdrop: bluish-grey pixels are backdrop
        lum = np.where((f[..., 2] + 4) / (f[..., 0] + 4) < max_blue_red, lum, 0.0)
    weak = lum > low
    lab, n = ndimage.label(weak)
    strong_labels = np.unique(lab[(lum > HIGH) & (lab > 0)])
    keep = np.zeros(n + 1, bool)
    keep[strong_labels] = True
    sizes = ndimage.sum(np.ones_like(lab), lab, index=np.arange(n + 1))
    keep &= sizes >= MIN_COMPONENT
    keep[0] = False
    m = keep[lab]
    holes, nh = ndimage.label(~m)
    hs = ndimage.sum(np.ones_like(holes), holes, index=np.arange(nh + 1))
    border = np.unique(np.concatenate([holes[0], holes[-1], holes[:, 0], holes[:, -1]]))
    p10 = ndimage.labeled_comprehension(lum, holes, np.arange(nh + 1), lambda v: np.percentile(v, 10), float, 0.0)
    small = (hs < MAX_HOLE) | ((hs < MAX_SHADOW_HOLE) & (p10 > SHADOW_P10))
    small[border] = False
    small[0] = False
    m = m | small[holes]
    if close:  # close the notches the colour gate cuts into shadowed parts; not into black gaps
        m = (ndimage.binary_closing(m, disk(close)) & (lum_all > 0.08)) | m
        m = ndimage.binary_opening(m, disk(1))
    return m


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('out')
    ap.add_argument('--photos', required=True)
    ap.add_argument('--edits')
    ap.add_argument('--low', type=float, default=LOW, help='grow threshold')
    ap.add_argument('--max-blue-red', type=float, help='pixels with (B+4)/(R+4) >= this are backdrop (temple: 0.64)')
    ap.add_argument('--close', type=int, default=0, help='closing radius after the colour gate (temple: 5)')
    a = ap.parse_args()
    photos = os.path.abspath(a.photos)
    pars = sorted(f for f in os.listdir(photos) if f.endswith('_par.txt')) if os.path.isdir(photos) else []
    if not pars:
        sys.exit(f'capture_middlebury.py: {a.photos}: no *_par.txt there')
    par = os.path.join(photos, pars[0])
    scene = os.path.basename(os.path.normpath(a.out))
    names = [l.split()[0] for l in open(par).read().splitlines()[1:] if l.strip()]
    edits = json.load(open(a.edits)) if a.edits else {}
    os.makedirs(os.path.join(a.out, 'masks'), exist_ok=True)
    cells = []
    for name in names:
        stem = os.path.splitext(name)[0]
        rgb = read_png(os.path.join(photos, name))[..., :3]
        m = segment(rgb, a.low, a.max_blue_red, a.close)
        for e in edits.get(stem, []):
            poly = polygon_mask(m.shape, e['polygon'])
            m = (m | poly) if e['op'] == 'add' else (m & ~poly)
        h, w = m.shape
        write_png(os.path.join(a.out, 'masks', stem + '.png'), w, h, 1, (m * 255).astype(np.uint8).tobytes())
        edge = m & ~ndimage.binary_erosion(m)
        view = (255 * (rgb / 255.0) ** 0.5).astype(np.uint8)  # brightened: the dark stand shows
        view[edge] = (255, 0, 0)
        cells.append(view)
    rows = [np.concatenate(cells[i:i + 4], 1) for i in range(0, len(cells), 4)]
    sheet = np.concatenate(rows, 0)[::2, ::2]
    write_png(os.path.join(a.out, 'overlay.png'), sheet.shape[1], sheet.shape[0], 3, np.ascontiguousarray(sheet).tobytes())
    with open(os.path.join(a.out, 'scene.json'), 'w') as fh:
        json.dump({'scene': scene, 'cameras': par, 'images': photos, 'rig': 'orbit (Stanford gantry)',
                   'note': f'Middlebury {pars[0][:-8]} ring, real photos; reference masks by bench/capture_middlebury.py',
                   'mask_method': {'high': HIGH, 'low': a.low, 'max_blue_red': a.max_blue_red, 'close': a.close, 'min_component': MIN_COMPONENT, 'max_hole': MAX_HOLE,
                                   'max_shadow_hole': MAX_SHADOW_HOLE, 'shadow_p10': SHADOW_P10,
                                   'edits': a.edits if edits else None}}, fh, indent=1)
    with open(os.path.join(a.out, 'README.md'), 'w') as fh:
        fh.write(f"""# {scene}

A Middlebury multi-view ring ({len(names)} real photos, calibrated, {photos}; source: Middlebury MVS,
https://vision.middlebury.edu/mview/data/ (Seitz, Curless, Diebel, Scharstein, Szeliski, CVPR 2006), via
github.com/maximm8/VisualHull; no licence stated, the dataset README says its silhouette recipe is free to
use) with reference silhouettes made by texforge's bench/capture_middlebury.py, independently of
texforge's segmentation: hysteresis threshold on luminance (seeds > {HIGH}, grown over pixels > {a.low}; colour gate B/R < {a.max_blue_red}, closing {a.close}),
components < {MIN_COMPONENT} px dropped, holes < {MAX_HOLE} px (or < {MAX_SHADOW_HOLE} px and not black) filled, then the per-view polygon edits of
--edits (none). `overlay.png` shows every photo (brightened) with its mask outline in red.
""")
    print(f'capture_middlebury.py: {len(names)} masks in {a.out}/masks, overlay {a.out}/overlay.png')


if __name__ == '__main__':
    main()
