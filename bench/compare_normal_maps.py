#!/usr/bin/python3
"""compare_normal_maps.py A.png B.png [--mask MASK.png] [--flip-green-b] [-o OUT.json]
   compare_normal_maps.py --self-test      (known answers on synthetic maps; exit 0 = all hold)

Angular difference, in degrees, between two tangent-space normal maps of the same size, texel by
texel, over the texels where MASK (a grey or RGB(A) PNG; first channel) is non-zero, or over every
texel without --mask. Each texel is decoded as n = 2 c - 1 with c = value / 255 (RGB or RGBA PNG,
alpha ignored; a 16-bit one is read at 8 bits, see read_rgb), then normalized; the angle is
the one between nA and nB.
Texels where either decoded vector has length < 0.1 (an unbaked black background) are counted
in 'degenerate' and left out of the statistics.
--flip-green-b negates B's green channel first (compares an OpenGL map with a DirectX one).

Prints one JSON object (also written to OUT.json with -o): texels compared, the mean, median, p95,
p99 and max angle, the fractions of texels above 1, 5 and 10 degrees, and each map's mean tilt
(angle of its normals from the tangent-space +Z), which says how much detail there is to agree on.
Exit status 1 on unreadable or mismatched inputs.
"""
import argparse
import json
import sys

import numpy as np

try:
    from PIL import Image
except ImportError:  # no PIL here: bench/png_fast.py (numpy) reads and writes the PNGs
    Image = None
    import os as _os
    sys.path.insert(0, _os.path.dirname(_os.path.abspath(__file__)))
    import png_fast


def read_any(path):
    """A PNG as an array (PIL, else png_fast: 8/16-bit as stored)."""
    return np.asarray(Image.open(path)) if Image else png_fast.read_png(path)


def save_png(path, img):
    if Image:
        Image.fromarray(img).save(path)
    else:
        png_fast.write_png(path, img)


def read_rgb(path):
    """The RGB channels of a PNG as floats in [0, 1], shape (H, W, 3). PIL reads 8-bit PNGs and
    16-bit grey ones exactly; 16-bit RGB(A) ones it reads at 8 bits (about 0.2 degrees of
    quantization), which is what the benchmark's default png8 maps are anyway."""
    if Image is None:  # png_fast: 16-bit channels at full precision
        a = png_fast.read_png(path)
        a = a.astype(np.float64) / (65535.0 if a.dtype == np.uint16 else 255.0)
        return np.repeat(a[..., :1], 3, axis=2) if a.shape[2] <= 2 else a[..., :3]
    im = Image.open(path)
    if im.mode.startswith('I'):  # 16/32-bit grey
        a = np.asarray(im, dtype=np.float64) / (65535.0 if im.mode.startswith('I;16') else 4294967295.0)
        return np.repeat(a[..., None], 3, axis=2)
    return np.asarray(im.convert('RGB'), dtype=np.float64) / 255.0


def decode(c):
    """Encoded colours (H, W, 3) in [0, 1] -> unit normals and a 'valid' mask (length >= 0.1)."""
    n = 2.0 * c - 1.0
    length = np.linalg.norm(n, axis=2)
    valid = length >= 0.1
    return n / np.maximum(length, 1e-12)[..., None], valid


def angles_deg(na, nb):
    """Angle between unit vectors, as atan2(|a x b|, a . b): exact near 0 and 180 degrees, where
    acos of the dot product loses digits."""
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(na, nb), axis=-1), np.sum(na * nb, axis=-1)))


def compare(a_rgb, b_rgb, mask):
    """Statistics of the angle between the two maps over `mask` (bool, H x W)."""
    na, va = decode(a_rgb)
    nb, vb = decode(b_rgb)
    use = mask & va & vb
    d = angles_deg(na[use], nb[use])
    z = np.array([0.0, 0.0, 1.0])
    r = {'texels': int(use.sum()), 'masked_texels': int(mask.sum()),
         'degenerate': int((mask & ~(va & vb)).sum())}
    if d.size == 0:
        return r
    r.update({
        'mean_deg': float(d.mean()), 'median_deg': float(np.median(d)),
        'p95_deg': float(np.percentile(d, 95)), 'p99_deg': float(np.percentile(d, 99)),
        'max_deg': float(d.max()),
        'frac_over_1deg': float((d > 1).mean()), 'frac_over_5deg': float((d > 5).mean()),
        'frac_over_10deg': float((d > 10).mean()),
        'a_mean_tilt_deg': float(angles_deg(na[use], z).mean()),
        'b_mean_tilt_deg': float(angles_deg(nb[use], z).mean()),
    })
    return r


def encode8(n):
    """Unit normals (..., 3) -> 8-bit colours as a normal-map PNG holds them (n * 0.5 + 0.5)."""
    return np.clip(np.round((n * 0.5 + 0.5) * 255.0), 0, 255).astype(np.uint8)


def self_test():
    """Known answers through the whole path (encode 8-bit, write PNG, read, decode, compare):
    a map against itself is 0 degrees; +Z against normals tilted 30 degrees is 30 (to 8-bit
    quantization); a tilted map against its green-flipped copy is twice the tilt around X; the
    mask selects texels. Returns 0 when all hold."""
    import os
    import tempfile
    d = tempfile.mkdtemp(prefix='compare_normal_maps.')
    h, w = 64, 96
    t = np.radians(30.0)
    flat = np.zeros((h, w, 3))
    flat[..., 2] = 1.0
    phi = np.linspace(0, 2 * np.pi, w, endpoint=False)[None, :].repeat(h, 0)  # tilt direction per column
    tilted = np.stack([np.sin(t) * np.cos(phi), np.sin(t) * np.sin(phi), np.full_like(phi, np.cos(t))], -1)
    around_x = np.zeros((h, w, 3))  # tilted towards +Y only: flipping green makes it 60 degrees away
    around_x[..., 1], around_x[..., 2] = np.sin(t), np.cos(t)
    mask = np.zeros((h, w), np.uint8)
    mask[:, : w // 2] = 255
    half = flat.copy()
    half[:, w // 2:] = tilted[:, w // 2:]  # differs from flat only outside the mask
    paths = {}
    for name, img in (('flat', encode8(flat)), ('tilted', encode8(tilted)), ('around_x', encode8(around_x)),
                      ('half', encode8(half)), ('mask', mask)):
        paths[name] = os.path.join(d, name + '.png')
        save_png(paths[name], img)
    ok = True

    def check(what, got, want, tol):
        nonlocal ok
        good = abs(got - want) <= tol
        ok &= good
        print('%-34s %8.4f (want %g +- %g) %s' % (what, got, want, tol, 'ok' if good else 'FAIL'))

    def run(a, b, m=None, flip=False):
        A, B = read_rgb(paths[a]), read_rgb(paths[b])
        if flip:
            B[..., 1] = 1.0 - B[..., 1]
        M = np.ones((h, w), bool) if m is None else read_any(paths[m]).reshape(h, w) > 0
        return compare(A, B, M)

    check('tilted vs itself: max', run('tilted', 'tilted')['max_deg'], 0.0, 0.0)
    r = run('flat', 'tilted')
    check('flat vs 30 deg tilt: mean', r['mean_deg'], 30.0, 0.5)
    check('flat vs 30 deg tilt: p95', r['p95_deg'], 30.0, 0.7)
    check('30 deg tilt: b mean tilt', r['b_mean_tilt_deg'], 30.0, 0.5)
    check('tilt +Y vs green flipped: mean', run('around_x', 'around_x', flip=True)['mean_deg'], 60.0, 0.5)
    check('half vs flat, masked: max', run('half', 'flat', 'mask')['max_deg'], 0.0, 0.0)
    check('half vs flat, masked: texels', run('half', 'flat', 'mask')['texels'], h * w // 2, 0)
    check('half vs flat, unmasked: mean', run('half', 'flat')['mean_deg'], 15.0, 0.5)
    return 0 if ok else 1


def main(argv):
    if argv == ['--self-test']:
        return self_test()
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('a')
    p.add_argument('b')
    p.add_argument('--mask')
    p.add_argument('--flip-green-b', action='store_true')
    p.add_argument('-o', '--output')
    args = p.parse_args(argv)
    try:
        a, b = read_rgb(args.a), read_rgb(args.b)
        if a.shape != b.shape:
            raise ValueError('size mismatch: %s is %dx%d, %s is %dx%d' % (
                args.a, a.shape[1], a.shape[0], args.b, b.shape[1], b.shape[0]))
        if args.mask:
            m = read_any(args.mask)
            m = (m[..., 0] if m.ndim == 3 else m) > 0
            if m.shape != a.shape[:2]:
                raise ValueError('mask %s is %dx%d, maps are %dx%d' % (args.mask, m.shape[1], m.shape[0],
                                                                         a.shape[1], a.shape[0]))
        else:
            m = np.ones(a.shape[:2], bool)
    except (OSError, ValueError) as e:
        print('compare_normal_maps.py: %s' % e, file=sys.stderr)
        return 1
    if args.flip_green_b:
        b = b.copy()
        b[..., 1] = 1.0 - b[..., 1]
    r = {'a': args.a, 'b': args.b, 'mask': args.mask, 'flip_green_b': args.flip_green_b, **compare(a, b, m)}
    s = json.dumps(r, indent=1)
    if args.output:
        with open(args.output, 'w') as f:
            f.write(s + '\n')
    print(s)
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
