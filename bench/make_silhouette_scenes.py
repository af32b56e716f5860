#!/usr/bin/env python3
"""Synthetic backdrops for the silhouette benchmark (issue 13): texforge render's turntable
frames of a mesh (RGBA, transparent background) composited onto
  sweep: a light paper sweep (vertical gradient, warm tint, sensor noise) with a soft shadow
         cast down-right of the object;
  cloth: a dark grey cloth with folds (sinusoidal shading, noise) and a shadow.
The object is tinted (`--tint`, a cream ceramic by default) so it is not the backdrop's grey.
Reference masks = the render's alpha (>= 128). Also writes background/ (the empty backdrop, no
shadow: a clean plate) and cameras.json (copied).

  make_silhouette_scenes.py --frames DIR --out DIR [--tint 1,0.93,0.82] [--backdrop sweep|cloth]
"""
import argparse
import json
import os
import shutil
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'tests', 'e2e'))
from png_read import read_png  # noqa: E402
from pngio import write_png  # noqa: E402


def box_blur(a, r):
    for axis in (0, 1):
        c = np.cumsum(np.pad(a, [(r + 1, r) if ax == axis else (0, 0) for ax in range(a.ndim)], mode='edge'), axis=axis)
        n = a.shape[axis]
        a = (np.take(c, range(2 * r + 1, 2 * r + 1 + n), axis=axis) - np.take(c, range(0, n), axis=axis)) / (2 * r + 1)
    return a


def backdrop(kind, h, w, rng, view):
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    if kind == 'sweep':
        base = 238 - 38 * (yy / h) ** 1.5
        tint = np.array([1.0, 0.985, 0.95])
    else:
        phase = view * 0.7
        folds = 0.55 + 0.25 * np.sin(xx / w * 9 + 3 * np.sin(yy / h * 4 + phase)) + 0.1 * np.sin(yy / h * 23 + xx / w * 5)
        base = 70 * folds + 12
        tint = np.array([1.0, 0.97, 1.04])
    img = base[..., None] * tint[None, None, :]
    return img


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--frames', required=True)
    ap.add_argument('--out', required=True)
    ap.add_argument('--backdrop', choices=['sweep', 'cloth'], default='sweep')
    ap.add_argument('--tint', default='1,0.93,0.82')
    a = ap.parse_args()
    tint = np.array([float(v) for v in a.tint.split(',')])
    for d in ('images', 'masks', 'background'):
        os.makedirs(os.path.join(a.out, d), exist_ok=True)
    shutil.copy(os.path.join(a.frames, 'cameras.json'), os.path.join(a.out, 'cameras.json'))
    rng = np.random.default_rng(13)
    names = sorted(os.listdir(os.path.join(a.frames, 'images')))
    for i, name in enumerate(names):
        rgba = read_png(os.path.join(a.frames, 'images', name)).astype(np.float64)
        h, w = rgba.shape[:2]
        alpha = rgba[..., 3:4] / 255
        bg = backdrop(a.backdrop, h, w, rng, i)
        # Shadow: the silhouette pushed down-right and blurred, darkening to 0.55.
        dy, dx = h // 20, w // 14
        s = np.zeros((h, w))
        s[dy:, dx:] = alpha[:h - dy, :w - dx, 0]
        s = np.clip(box_blur(s, max(2, w // 60)), 0, 1)
        shadowed = bg * (1 - 0.45 * s)[..., None]
        obj = rgba[..., :3] * tint[None, None, :]
        photo = obj * alpha + shadowed * (1 - alpha)
        noise = rng.normal(0, 2.5, photo.shape)
        photo = np.clip(np.round(photo + noise), 0, 255).astype(np.uint8)
        plate = np.clip(np.round(bg + rng.normal(0, 2.5, bg.shape)), 0, 255).astype(np.uint8)
        mask = np.where(alpha[..., 0] >= 0.5, 255, 0).astype(np.uint8)
        write_png(os.path.join(a.out, 'images', name), w, h, 3, photo.reshape(-1).tolist())
        write_png(os.path.join(a.out, 'background', name), w, h, 3, plate.reshape(-1).tolist())
        write_png(os.path.join(a.out, 'masks', name), w, h, 1, mask.reshape(-1).tolist())
    json.dump({'frames': a.frames, 'backdrop': a.backdrop, 'tint': tint.tolist(), 'views': len(names)},
              open(os.path.join(a.out, 'README.json'), 'w'), indent=1)


if __name__ == '__main__':
    main()
