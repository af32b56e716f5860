#!/usr/bin/env python3
"""Scores texforge capture on the issue-13 scenes (bench/capture_real.sh drives it).

  capture_real.py iou   --masks REF_DIR --renders DIR --names a.png,b.png [--json OUT]
      per view: IoU of DIR/<stem>.png (a texforge render --shading mask) against REF_DIR/<stem>.png
  capture_real.py score --scene DIR --renders DIR --names ... --model OBJ --info INFO.json
                        --report REPORT.json --wall S [--json OUT]
      IoU per view as above (against DIR/masks), and, where the scene has truth.obj, the two-sided
      surface distance to it (mean and 95th percentile, % of truth.obj's bounding-box diagonal),
      the result's genus and components (texforge info --json) against scene.json's truth_genus,
      the unseen-face fraction (capture --report) and the time
  capture_real.py table RESULT.json... [--markdown OUT] [--json OUT]
      one markdown table (and one JSON) of several scores

Surface distance: 100,000 area-weighted points on the result against 200,000 on truth.obj (--samples)
(result -> truth: nearest truth point), and truth_surface.xyz (points on the truth's exterior,
made by bench/capture_scenes.py; interior surfaces of multi-part meshes left out) against the
result's points (truth -> result); both directions pooled for the mean and the 95th percentile.
Point-to-point nearest neighbours overestimate a point-to-surface distance by up to the sample
spacing (~0.2% of the diagonal here). Masks: >= 128 in the first channel = object.
"""
import argparse
import json
import os
import sys

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from png_read import read_png  # noqa: E402


def mask(path):
    img = read_png(path)
    return img[..., 0] >= 128


def iou(a, b):
    u = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / u) if u else 1.0


def ious(ref_dir, renders, names):
    rows = []
    for name in names:
        stem = os.path.splitext(os.path.basename(name))[0]
        ref = mask(os.path.join(ref_dir, stem + '.png'))
        got = mask(os.path.join(renders, stem + '.png'))
        if ref.shape != got.shape:
            sys.exit(f'capture_real.py: {stem}: mask {ref.shape} vs render {got.shape}')
        rows.append({'image': name, 'iou': iou(got, ref), 'ref_pixels': int(ref.sum()), 'pixels': int(got.sum())})
    return rows


def read_obj(path):
    V, F = [], []
    with open(path) as fh:
        for line in fh:
            if line.startswith('v '):
                V.append([float(x) for x in line.split()[1:4]])
            elif line.startswith('f '):
                idx = [int(t.split('/')[0]) for t in line.split()[1:]]
                idx = [i - 1 if i > 0 else len(V) + i for i in idx]
                for k in range(1, len(idx) - 1):
                    F.append([idx[0], idx[k], idx[k + 1]])
    return np.array(V, dtype=np.float64), np.array(F, dtype=np.int64).reshape(-1, 3)


def sample(V, F, n, rng):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    f = rng.choice(len(F), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    return a[f] + (b[f] - a[f]) * u[:, None] + (c[f] - a[f]) * v[:, None]


def surface_distance(model, truth, exterior, n=200000):
    rng = np.random.default_rng(13)
    TV, TF = read_obj(truth)
    MV, MF = read_obj(model)
    diag = float(np.linalg.norm(TV.max(0) - TV.min(0)))
    tp = sample(TV, TF, n, rng)
    mp = sample(MV, MF, n // 2, rng)
    ext = np.loadtxt(exterior) if exterior and os.path.exists(exterior) else sample(TV, TF, 20000, rng)
    d_mt = cKDTree(tp).query(mp)[0] / diag * 100
    d_tm = cKDTree(mp).query(ext)[0] / diag * 100
    both = np.concatenate([d_mt, d_tm])
    return {'diagonal': diag, 'mean_pct': float(both.mean()), 'p95_pct': float(np.percentile(both, 95)),
            'model_to_truth_mean_pct': float(d_mt.mean()), 'truth_to_model_mean_pct': float(d_tm.mean()),
            'model_to_truth_p95_pct': float(np.percentile(d_mt, 95)),
            'truth_to_model_p95_pct': float(np.percentile(d_tm, 95))}


def score(a):
    names = a.names.split(',')
    meta = {}
    if os.path.exists(os.path.join(a.scene, 'scene.json')):
        with open(os.path.join(a.scene, 'scene.json')) as fh:
            meta = json.load(fh)
    rows = ious(os.path.join(a.scene, 'masks'), a.renders, names)
    out = {'scene': meta.get('scene', os.path.basename(os.path.normpath(a.scene))), 'views': rows,
           'iou_mean': float(np.mean([r['iou'] for r in rows])), 'iou_min': float(min(r['iou'] for r in rows))}
    with open(a.info) as fh:
        info = json.load(fh)
    genus = [g for g in info.get('genus', []) if g >= 0]
    out['components'] = info.get('components')
    out['genus'] = int(sum(genus)) if genus else -1
    out['closed'] = info.get('boundary_edges', 1) == 0 and info.get('non_manifold_edges', 1) == 0
    with open(a.report) as fh:
        rep = json.load(fh)
    faces = rep['faces']['final']
    out['faces'] = faces
    out['unseen_fraction'] = rep['texture']['faces_unseen'] / faces if faces else 1.0
    out['seconds'] = rep['seconds']['total']
    out['wall_seconds'] = a.wall
    out['warnings'] = rep.get('warnings', [])
    truth = os.path.join(a.scene, 'truth.obj')
    if os.path.exists(truth):
        out['truth_genus'] = meta.get('truth_genus')
        out['holes_kept'] = out['truth_genus'] is not None and out['genus'] >= out['truth_genus']
        out['distance'] = surface_distance(a.model, truth, os.path.join(a.scene, 'truth_surface.xyz'), a.samples)
    return out


def fmt_row(r):
    d = r.get('distance')
    dist = f"{d['mean_pct']:.2f} | {d['p95_pct']:.2f}" if d else '- | -'
    g = f"{r['genus']} / {r['truth_genus']}" if 'truth_genus' in r else f"{r['genus']} / -"
    kept = ('yes' if r['holes_kept'] else '**no**') if 'holes_kept' in r else '-'
    return (f"| {r['scene']} | {len(r['views'])} | {r['iou_mean']:.4f} | {r['iou_min']:.4f} | {dist} | {g} | {kept} | "
            f"{r['components']} | {100 * r['unseen_fraction']:.1f} | {r['wall_seconds']:.1f} |")


HEADER = ('| scene | views | mean IoU | min IoU | distance mean % | distance p95 % | genus (result / truth) | '
          'holes kept | components | unseen faces % | capture s |\n|---|---|---|---|---|---|---|---|---|---|---|')


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest='cmd', required=True)
    p = sub.add_parser('iou')
    p.add_argument('--masks', required=True)
    p.add_argument('--renders', required=True)
    p.add_argument('--names', required=True)
    p.add_argument('--json')
    p = sub.add_parser('score')
    for k in ('--scene', '--renders', '--names', '--model', '--info', '--report'):
        p.add_argument(k, required=True)
    p.add_argument('--wall', type=float, required=True)
    p.add_argument('--samples', type=int, default=200000, help='points on truth.obj (half as many on the model)')
    p.add_argument('--json')
    p = sub.add_parser('table')
    p.add_argument('results', nargs='+')
    p.add_argument('--markdown')
    p.add_argument('--json')
    a = ap.parse_args()
    if a.cmd == 'iou':
        rows = ious(a.masks, a.renders, a.names.split(','))
        res = {'views': rows, 'iou_mean': float(np.mean([r['iou'] for r in rows])),
               'iou_min': float(min(r['iou'] for r in rows))}
        print(f"IoU mean {res['iou_mean']:.4f} min {res['iou_min']:.4f} over {len(rows)} views")
    elif a.cmd == 'score':
        res = score(a)
        print(HEADER)
        print(fmt_row(res))
    else:
        rs = []
        for path in a.results:
            with open(path) as fh:
                rs.append(json.load(fh))
        text = HEADER + '\n' + '\n'.join(fmt_row(r) for r in rs) + '\n'
        print(text, end='')
        if a.markdown:
            with open(a.markdown, 'w') as fh:
                fh.write(text)
        res = {'scenes': rs}
    if a.json:
        with open(a.json, 'w') as fh:
            json.dump(res, fh, indent=1)


if __name__ == '__main__':
    main()
