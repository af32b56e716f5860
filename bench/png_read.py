"""A numpy-only PNG decoder (8-bit, non-interlaced; grey, grey+alpha, RGB, RGBA): the bench
scorers read texforge's renders and the photos without PIL or OpenCV Python."""
import struct
import zlib

import numpy as np


def _unfilter_row(f, row, prev, ch):
    if f == 0:
        return row
    if f == 2:
        return (row + prev) & 255
    if f == 1:  # Sub: a running sum per channel
        out = row.reshape(-1, ch).cumsum(axis=0, dtype=np.int64) & 255
        return out.reshape(-1).astype(np.int32)
    r, p = row.tolist(), prev.tolist()
    n = len(r)
    cur = [0] * n
    for x in range(n):
        a = cur[x - ch] if x >= ch else 0
        b = p[x]
        if f == 3:
            cur[x] = (r[x] + ((a + b) >> 1)) & 255
        else:  # Paeth
            c = p[x - ch] if x >= ch else 0
            pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
            cur[x] = (r[x] + (a if pa <= pb and pa <= pc else (b if pb <= pc else c))) & 255
    return np.array(cur, np.int32)


def read_png(path):
    """(H, W, C) uint8 array."""
    d = open(path, 'rb').read()
    if d[:8] != b'\x89PNG\r\n\x1a\n':
        raise ValueError(f'{path}: not a PNG')
    i, idat = 8, []
    w = h = bd = ct = il = None
    while i < len(d):
        n = struct.unpack('>I', d[i:i + 4])[0]
        t, c = d[i + 4:i + 8], d[i + 8:i + 8 + n]
        i += 12 + n
        if t == b'IHDR':
            w, h, bd, ct, _, _, il = struct.unpack('>IIBBBBB', c)
        elif t == b'IDAT':
            idat.append(c)
        elif t == b'IEND':
            break
    if bd != 8 or il != 0 or ct not in (0, 2, 4, 6):
        raise ValueError(f'{path}: only 8-bit non-interlaced grey/RGB(A) PNGs are read here')
    ch = {0: 1, 2: 3, 4: 2, 6: 4}[ct]
    raw = np.frombuffer(zlib.decompress(b''.join(idat)), np.uint8).reshape(h, w * ch + 1)
    out = np.zeros((h, w * ch), np.uint8)
    prev = np.zeros(w * ch, np.int32)
    for y in range(h):
        prev = _unfilter_row(raw[y, 0], raw[y, 1:].astype(np.int32), prev, ch)
        out[y] = prev
    return out.reshape(h, w, ch)
