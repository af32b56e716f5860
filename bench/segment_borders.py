#!/usr/bin/python3
"""Chart borders and per-segment distortion of an unwrapped OBJ (v/vt faces) with its label file.
  segment_borders.py OUT.obj LABELS.txt  -> JSON on stdout
inner borders = UV seams between two charts of the same segment (what unwrap cut, not the user):
  inner_border_rel   their 3D length / sqrt(total 3D area)
  inner_turn_frac    fraction of inner-border vertices (exactly 2 inner-border edges) where the
                     border turns by more than 60 degrees in 3D (a sawtooth turns at most vertices)
  perim_per_sqrt_area  mean over charts of 3D chart perimeter / sqrt(3D chart area) (a disk: 3.54)
  angle_rms_by_segment RMS over the segment's corners of (UV angle - 3D angle), degrees
  charts_by_segment    UV-connected charts per segment
"""
import json, math, sys
import numpy as np


def main():
    v, vt, f = [], [], []
    for line in open(sys.argv[1]):
        if line.startswith("v "): v.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("vt "): vt.append([float(x) for x in line.split()[1:3]])
        elif line.startswith("f "):
            c = [t.split("/") for t in line.split()[1:]]
            ids = [(int(a[0]) - 1, int(a[1]) - 1) for a in c]
            for j in range(1, len(ids) - 1): f.append([ids[0], ids[j], ids[j + 1]])
    labels = [int(x) for x in open(sys.argv[2]).read().split()]
    assert len(labels) == len(f), (len(labels), len(f))
    P, T = np.array(v), np.array(vt)
    # weld by position so that seams show (texforge writes shared v indices anyway)
    key = {}
    weld = [key.setdefault(tuple(p), len(key)) for p in v]
    edges = {}
    for fi, t in enumerate(f):
        for k in range(3):
            (a, ta), (b, tb) = t[k], t[(k + 1) % 3]
            edges.setdefault(tuple(sorted((weld[a], weld[b]))), []).append((fi, tuple(sorted((ta, tb))), a, b))
    # charts: faces sharing a vt pair
    parent = list(range(len(f)))
    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]; x = parent[x]
        return x
    for uses in edges.values():
        for i in range(1, len(uses)):
            if uses[i][1] == uses[0][1]:
                ra, rb = find(uses[i][0]), find(uses[0][0])
                if ra != rb: parent[ra] = rb
    chart = [find(i) for i in range(len(f))]
    area3 = np.zeros(len(f))
    for fi, t in enumerate(f):
        a, b, c = (P[t[k][0]] for k in range(3))
        area3[fi] = 0.5 * np.linalg.norm(np.cross(b - a, c - a))
    total = area3.sum()
    perim, carea = {}, {}
    for fi in range(len(f)): carea[chart[fi]] = carea.get(chart[fi], 0) + area3[fi]
    inner_len = 0.0
    inner_edges_at = {}
    for e, uses in edges.items():
        a, b = uses[0][2], uses[0][3]
        L = float(np.linalg.norm(P[a] - P[b]))
        for u in uses:
            if not any(w[1] == u[1] and w[0] != u[0] for w in uses): perim[chart[u[0]]] = perim.get(chart[u[0]], 0) + L
        if len(uses) == 2 and uses[0][1] != uses[1][1] and labels[uses[0][0]] == labels[uses[1][0]]:
            inner_len += L
            for x, y in ((e[0], e[1]), (e[1], e[0])): inner_edges_at.setdefault(x, []).append(y)
    wpos = {}
    for i, p in enumerate(v): wpos.setdefault(weld[i], np.array(p))
    turns = n2 = 0
    for x, ys in inner_edges_at.items():
        if len(ys) != 2: continue
        n2 += 1
        d1, d2 = wpos[ys[0]] - wpos[x], wpos[ys[1]] - wpos[x]
        cosang = np.dot(d1, d2) / (np.linalg.norm(d1) * np.linalg.norm(d2) + 1e-300)
        interior = math.degrees(math.acos(max(-1, min(1, cosang))))
        turns += (180 - interior) > 60
    # angle distortion per segment
    sq, cnt = {}, {}
    for fi, t in enumerate(f):
        p = [P[t[k][0]] for k in range(3)]; q = [T[t[k][1]] for k in range(3)]
        for k in range(3):
            def ang(x, y, z):
                u, w = y - x, z - x
                nu, nw = np.linalg.norm(u), np.linalg.norm(w)
                if nu == 0 or nw == 0: return None
                return math.acos(max(-1, min(1, float(np.dot(u, w) / (nu * nw)))))
            a3 = ang(p[k], p[(k + 1) % 3], p[(k + 2) % 3]); a2 = ang(q[k], q[(k + 1) % 3], q[(k + 2) % 3])
            if a3 is None or a2 is None: continue
            s = labels[fi]
            sq[s] = sq.get(s, 0) + math.degrees(a2 - a3) ** 2; cnt[s] = cnt.get(s, 0) + 1
    charts_by_seg = {}
    for fi in range(len(f)): charts_by_seg.setdefault(labels[fi], set()).add(chart[fi])
    out = {
        "charts": len(carea),
        "charts_by_segment": {str(s): len(c) for s, c in sorted(charts_by_seg.items())},
        "angle_rms_by_segment": {str(s): round(math.sqrt(sq[s] / cnt[s]), 3) for s in sorted(sq)},
        "inner_border_rel": round(inner_len / math.sqrt(total), 3),
        "inner_turn_frac": round(turns / n2, 3) if n2 else 0.0,
        "perim_per_sqrt_area": round(float(np.mean([perim.get(c, 0) / math.sqrt(carea[c]) for c in carea if carea[c] > 0])), 3),
    }
    print(json.dumps(out))


main()
