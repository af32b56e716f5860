"""Counts texels that texforge edit changed under other segments' UV triangles (must be 0).

  python3 bench/edit_leak.py MODEL.obj BEFORE.png AFTER.png SEGMENT_GROUP

Reads the OBJ's vt / f / g lines itself (segment = OBJ group), rasterizes every triangle's texel
centres, and compares the two textures pixel by pixel (pure Python, tests/e2e/pngio.py).
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "e2e"))
from pngio import read_png  # noqa: E402


def main():
    model, before, after, name = sys.argv[1:5]
    W, H, _, ch, a = read_png(before)
    W2, H2, _, ch2, b = read_png(after)
    assert (W, H) == (W2, H2)
    changed = {(x, y) for y in range(H) for x in range(W) if a[y][ch * x:ch * x + 3] != b[y][ch2 * x:ch2 * x + 3]}
    vt, group, mine, others = [], None, set(), set()
    for line in open(model):
        p = line.split()
        if not p:
            continue
        if p[0] == "vt":
            vt.append((float(p[1]), float(p[2])))
        elif p[0] == "g":
            group = " ".join(p[1:])
        elif p[0] == "f":
            ids = [int(t.split("/")[1]) - 1 for t in p[1:]]
            for k in range(1, len(ids) - 1):
                t = [vt[ids[0]], vt[ids[k]], vt[ids[k + 1]]]
                xs = [u * W for u, v in t]
                ys = [(1 - v) * H for u, v in t]
                target = mine if group == name else others
                for y in range(max(0, int(min(ys))), min(H, int(max(ys)) + 1)):
                    for x in range(max(0, int(min(xs))), min(W, int(max(xs)) + 1)):
                        px, py = x + 0.5, y + 0.5
                        s = [(xs[(i + 1) % 3] - xs[i]) * (py - ys[i]) - (ys[(i + 1) % 3] - ys[i]) * (px - xs[i]) for i in range(3)]
                        if all(v >= 0 for v in s) or all(v <= 0 for v in s):
                            target.add((x, y))
    leak = changed & others
    print("leak: %d changed texels, %d under other segments (of %d), %d of %d segment texels changed"
          % (len(changed), len(leak), len(others), len(changed & mine), len(mine)))
    return 1 if leak else 0


if __name__ == "__main__":
    sys.exit(main())
