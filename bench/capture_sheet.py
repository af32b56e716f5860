#!/usr/bin/env python3
"""Contact sheet for the docs: one row per scene view: the photo, the reference mask, the captured
model rendered by texforge from that camera (textured) and its silhouette against the reference
(white = both, red = model only, blue = reference only).

  capture_sheet.py OUT.png SCALE PHOTO REF_MASK RENDER RENDER_MASK [PHOTO REF_MASK RENDER RENDER_MASK ...]

SCALE: integer downsampling of every cell (2 = half size). PNGs in, PNG out; no PIL needed.
"""
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, '..', 'tests', 'e2e'))
from png_read import read_png  # noqa: E402
from pngio import write_png  # noqa: E402


def rgb(img):
    if img.shape[2] == 1:
        return np.repeat(img, 3, axis=2)
    if img.shape[2] == 4:
        a = img[..., 3:4].astype(np.float64) / 255
        return (img[..., :3] * a + 255 * (1 - a)).astype(np.uint8)
    return img[..., :3]


def main():
    out, s, files = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    if len(files) % 4:
        sys.exit('capture_sheet.py: files come in fours (photo, reference mask, render, render mask)')
    rows = []
    for k in range(0, len(files), 4):
        photo, ref, ren, rmask = (read_png(f) for f in files[k:k + 4])
        r, m = ref[..., 0] >= 128, rmask[..., 0] >= 128
        diff = np.zeros(r.shape + (3,), np.uint8)
        diff[r & m] = 255
        diff[m & ~r] = (230, 40, 40)
        diff[r & ~m] = (40, 90, 255)
        cells = [rgb(photo), rgb(ref), rgb(ren), diff]
        gap = np.full((photo.shape[0], 6, 3), 255, np.uint8)
        row = np.concatenate([x for c in cells for x in (c, gap)][:-1], 1)
        rows.append(row)
        rows.append(np.full((6, row.shape[1], 3), 255, np.uint8))
    sheet = np.ascontiguousarray(np.concatenate(rows[:-1], 0)[::s, ::s])
    write_png(out, sheet.shape[1], sheet.shape[0], 3, sheet.tobytes())


if __name__ == '__main__':
    main()
