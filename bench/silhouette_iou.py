#!/usr/bin/env python3
"""Silhouette IoU of texforge's masks (capture --save-masks) against reference masks, per view,
and how much of the reference's through-holes (background regions not reaching the image border)
the masks keep as background.

  silhouette_iou.py --masks DIR --ref DIR [--json OUT] [--label NAME]
Both folders hold <stem>.png (>= 128 = object; alpha when there is one); views = the reference's."""
import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from png_read import read_png  # noqa: E402


def to_mask(img):
    return img[..., 0] >= 128 if img.shape[2] in (1, 3) else img[..., -1] >= 128


def enclosed_background(m):
    """Background pixels not 4-connected to the image border."""
    bg = ~m
    reach = np.zeros_like(bg)
    reach[0, :], reach[-1, :], reach[:, 0], reach[:, -1] = bg[0, :], bg[-1, :], bg[:, 0], bg[:, -1]
    while True:
        g = reach.copy()
        g[1:, :] |= reach[:-1, :]
        g[:-1, :] |= reach[1:, :]
        g[:, 1:] |= reach[:, :-1]
        g[:, :-1] |= reach[:, 1:]
        g &= bg
        if (g == reach).all():
            return bg & ~reach
        reach = g


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--masks', required=True)
    ap.add_argument('--ref', required=True)
    ap.add_argument('--json')
    ap.add_argument('--label', default='')
    a = ap.parse_args()
    rows = []
    for name in sorted(os.listdir(a.ref)):
        if not name.endswith('.png'):
            continue
        ref = to_mask(read_png(os.path.join(a.ref, name)))
        got = to_mask(read_png(os.path.join(a.masks, name)))
        u = np.logical_or(ref, got).sum()
        holes = enclosed_background(ref)
        rows.append({'view': name, 'iou': float(np.logical_and(ref, got).sum() / u) if u else 1.0,
                     'hole_pixels': int(holes.sum()),
                     'hole_kept': float((holes & ~got).sum() / holes.sum()) if holes.sum() else None})
    ious = [r['iou'] for r in rows]
    hk = [r['hole_kept'] for r in rows if r['hole_kept'] is not None and r['hole_pixels'] >= 20]
    mean = {'iou': float(np.mean(ious)), 'iou_min': float(np.min(ious)),
            'hole_kept': float(np.mean(hk)) if hk else None, 'views_with_holes': len(hk)}
    hole = f"{mean['hole_kept']:.3f} over {len(hk)} views" if hk else '-'
    print(f"{a.label or a.masks}: mean IoU {mean['iou']:.4f} (min {mean['iou_min']:.4f}), through-hole pixels kept {hole}")
    if a.json:
        with open(a.json, 'w') as f:
            json.dump({'views': rows, 'mean': mean}, f, indent=1)


if __name__ == '__main__':
    main()
