#!/usr/bin/env python3
"""Scores a captured model against its photos: per camera, the silhouette IoU between the
rendered mask (texforge render --shading mask) and the photo's mask, and the PSNR of the textured
render against the photo over the photo mask's pixels.

  capture_score.py --photos DIR --names a.png,b.png,... --renders DIR [--masks DIR] [--json OUT]

renders: DIR/mask_<stem>.png and DIR/tex_<stem>.png per photo. Photo masks: DIR/<stem>.png from
--masks (texforge capture --save-masks writes them), and always also a plain luminance threshold
at 0.19 (the Middlebury recipe's first step) as a second reference independent of texforge."""
import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from png_read import read_png  # noqa: E402


def to_mask(img):
    return img[..., 0] >= 128 if img.shape[2] in (1, 3) else img[..., -1] >= 128


def iou(a, b):
    u = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / u) if u else 1.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--photos', required=True)
    ap.add_argument('--names', required=True)
    ap.add_argument('--renders', required=True)
    ap.add_argument('--masks')
    ap.add_argument('--json')
    ap.add_argument('--iou-only', action='store_true', help='no textured renders: IoU only')
    a = ap.parse_args()
    rows = []
    for name in a.names.split(','):
        stem = os.path.splitext(os.path.basename(name))[0]
        photo = read_png(os.path.join(a.photos, name))[..., :3].astype(np.float64)
        lum = photo @ np.array([0.2126, 0.7152, 0.0722])
        thr = lum > 0.19 * 255
        ref = to_mask(read_png(os.path.join(a.masks, stem + '.png'))) if a.masks else thr
        rmask = to_mask(read_png(os.path.join(a.renders, f'mask_{stem}.png')))
        mse = float('nan')
        if not a.iou_only:
            tex = read_png(os.path.join(a.renders, f'tex_{stem}.png'))[..., :3].astype(np.float64)
            mse = float(((tex[ref] - photo[ref]) ** 2).mean())
        rows.append({'image': name, 'iou': iou(rmask, ref), 'iou_threshold_0.19': iou(rmask, thr),
                     'psnr': (10 * math.log10(255 ** 2 / mse) if mse > 0 else 99.0) if mse == mse else float('nan')})
    mean = {k: sum(r[k] for r in rows) / len(rows) for k in ('iou', 'iou_threshold_0.19', 'psnr')}
    mean['iou_min'] = min(r['iou'] for r in rows)
    print(f"{'image':<18} {'IoU':>7} {'IoU(0.19)':>10} {'PSNR dB':>8}")
    for r in rows:
        print(f"{r['image']:<18} {r['iou']:7.4f} {r['iou_threshold_0.19']:10.4f} {r['psnr']:8.2f}")
    print(f"{'mean':<18} {mean['iou']:7.4f} {mean['iou_threshold_0.19']:10.4f} {mean['psnr']:8.2f}   (min IoU {mean['iou_min']:.4f})")
    if a.json:
        with open(a.json, 'w') as f:
            json.dump({'views': rows, 'mean': mean}, f, indent=1)


if __name__ == '__main__':
    main()
