"""numpy-only PNG reading and grey-mask writing for the bake benchmark (no PIL on this machine).

read_png(path) -> (H, W, C) uint8 or uint16 array: 8/16-bit grey, grey+alpha, RGB, RGBA,
non-interlaced, any mix of the five row filters. The rows are un-filtered along anti-diagonals
(pixel (x, y) needs only (x-1, y), (x, y-1) and (x-1, y-1), so every pixel with the same x + y is
independent): W + H - 1 vectorized steps instead of a Python loop over every byte, ~1 s for a
2048^2 RGB map whose rows are all Paeth-filtered (texforge's writer; Blender's are mixed).
write_png(path, image): an 8-bit PNG of a (H, W) or (H, W, C) array (bool -> 0/255).
`python3 bench/png_fast.py --self-test` checks the reader against a byte-loop reference on
synthetic images with every filter type.
"""
import struct
import sys
import zlib

import numpy as np


def _chunks(data, path):
    if data[:8] != b'\x89PNG\r\n\x1a\n':
        raise ValueError(f'{path}: not a PNG')
    i = 8
    while i + 8 <= len(data):
        n, kind = struct.unpack('>I4s', data[i:i + 8])
        yield kind, data[i + 8:i + 8 + n]
        i += 12 + n


def unfilter(raw, h, w, bpp):
    """Filtered scanlines (h x (1 + w*bpp) uint8) -> (h, w, bpp) uint8 bytes."""
    raw = raw.reshape(h, 1 + w * bpp)
    f = raw[:, 0].astype(np.int16)
    r = raw[:, 1:].astype(np.int16).reshape(h, w, bpp)
    d = np.zeros((h + 1, w + 1, bpp), np.int16)  # row 0 and column 0: the zero border
    if np.all((f == 0) | (f == 2)):  # no left dependency: row by row
        for y in range(h):
            d[y + 1, 1:] = (r[y] + (d[y, 1:] if f[y] == 2 else 0)) & 255
        return d[1:, 1:].astype(np.uint8)
    for t in range(w + h - 1):
        ys = np.arange(max(0, t - w + 1), min(h - 1, t) + 1)
        xs = t - ys
        a, b, c = d[ys + 1, xs], d[ys, xs + 1], d[ys, xs]
        pa, pb, pc = np.abs(b - c), np.abs(a - c), np.abs(a + b - 2 * c)
        paeth = np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, c))
        k = f[ys][:, None]
        pred = np.select([k == 0, k == 1, k == 2, k == 3], [0, a, b, (a + b) >> 1], paeth)
        d[ys + 1, xs + 1] = (r[ys, xs] + pred) & 255
    return d[1:, 1:].astype(np.uint8)


def read_png(path):
    data = open(path, 'rb').read()
    hdr, idat = None, []
    for kind, body in _chunks(data, path):
        if kind == b'IHDR':
            hdr = struct.unpack('>IIBBBBB', body)
        elif kind == b'IDAT':
            idat.append(body)
        elif kind == b'IEND':
            break
    if hdr is None:
        raise ValueError(f'{path}: no IHDR')
    w, h, depth, ctype, _, _, interlace = hdr
    if depth not in (8, 16) or interlace != 0 or ctype not in (0, 2, 4, 6):
        raise ValueError(f'{path}: only 8/16-bit non-interlaced grey/RGB(A) PNGs are read here')
    ch = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    bpp = ch * depth // 8
    raw = np.frombuffer(zlib.decompress(b''.join(idat)), np.uint8)
    if raw.size != h * (1 + w * bpp):
        raise ValueError(f'{path}: {raw.size} bytes of scanlines, expected {h * (1 + w * bpp)}')
    px = unfilter(raw, h, w, bpp).reshape(h, w * bpp)
    if depth == 16:
        px = (px[:, 0::2].astype(np.uint16) << 8) | px[:, 1::2]
    return px.reshape(h, w, ch)


def write_png(path, image):
    """An 8-bit PNG of a (H, W) or (H, W, C) array, C = 1..4 (bool -> 0/255)."""
    a = np.asarray(image)
    a = a.astype(np.uint8) * 255 if a.dtype == bool else a.astype(np.uint8)
    if a.ndim == 2:
        a = a[..., None]
    h, w, ch = a.shape
    raw = np.concatenate([np.zeros((h, 1), np.uint8), a.reshape(h, w * ch)], axis=1).tobytes()

    def chunk(kind, body):
        return struct.pack('>I', len(body)) + kind + body + struct.pack('>I', zlib.crc32(kind + body) & 0xffffffff)

    ctype = {1: 0, 2: 4, 3: 2, 4: 6}[ch]
    png = b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, ctype, 0, 0, 0))
    png += chunk(b'IDAT', zlib.compress(raw, 6)) + chunk(b'IEND', b'')
    open(path, 'wb').write(png)


def _reference_filter(img, bpp, ftype):
    """Filters rows of img (h, n) uint8 with the given per-row filter types (byte loop)."""
    h, n = img.shape
    out = np.zeros((h, n + 1), np.uint8)
    prev = np.zeros(n, np.int64)
    for y in range(h):
        cur, f = img[y].astype(np.int64), ftype[y]
        out[y, 0] = f
        for i in range(n):
            a = cur[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            pred = [0, a, b, (a + b) // 2, a if pa <= pb and pa <= pc else (b if pb <= pc else c)][f]
            out[y, i + 1] = (cur[i] - pred) & 255
        prev = cur
    return out


if __name__ == '__main__' and sys.argv[1:] == ['--self-test']:
    rng = np.random.default_rng(1)
    for (h, w, bpp) in [(7, 5, 3), (9, 11, 1), (6, 4, 8), (13, 3, 4)]:
        smooth = np.cumsum(rng.integers(-3, 4, (h, w * bpp)), axis=1) & 255
        img = np.where(rng.random((h, w * bpp)) < 0.2, rng.integers(0, 256, (h, w * bpp)), smooth).astype(np.uint8)
        for ftypes in (rng.integers(0, 5, h), np.full(h, 4), np.full(h, 2)):
            got = unfilter(_reference_filter(img, bpp, ftypes).reshape(-1), h, w, bpp).reshape(h, w * bpp)
            assert np.array_equal(got, img), (h, w, bpp, ftypes)
    import os, tempfile
    with tempfile.TemporaryDirectory() as d:
        img = rng.integers(0, 256, (5, 7, 3)).astype(np.uint8)
        write_png(os.path.join(d, 'a.png'), img)
        assert np.array_equal(read_png(os.path.join(d, 'a.png')), img)
    print('png_fast self-test: ok')
