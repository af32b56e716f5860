#!/usr/bin/env bash
# The capture benchmark's scorer (bench/capture_real.py, issue 13) on inputs with known answers:
# IoU of two rectangles (known overlap), the surface distance between nested cubes (faces 0.05
# apart: ~2.9% of the inner cube's diagonal) and of a mesh to itself (~0), the genus read from
# texforge info --json on a torus (1) and a cube (0), and the holes_kept verdict. Python only
# plus texforge info on two tiny meshes: about a second. Skips (77) without numpy/scipy.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
py=/usr/bin/python3
"$py" -c "import numpy, scipy.spatial" 2>/dev/null || { echo "SKIP: numpy/scipy not available"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$py" - "$tmp" "$TEXFORGE_SOURCE_DIR" <<'PY' || { echo "FAIL: making the inputs"; exit 1; }
import json, math, os, sys
tmp, src = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(src, 'tests', 'e2e'))
from pngio import write_png

def cube(path, h):
    V = [(x * h, y * h, z * h) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    F = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    with open(path, 'w') as f:
        f.writelines('v %g %g %g\n' % v for v in V)
        for a, b, c, d in F:
            f.write('f %d %d %d\nf %d %d %d\n' % (a + 1, b + 1, c + 1, a + 1, c + 1, d + 1))

def torus(path, R=1.0, r=0.35, n=40, m=20):
    with open(path, 'w') as f:
        for i in range(n):
            for j in range(m):
                u, v = 2 * math.pi * i / n, 2 * math.pi * j / m
                f.write('v %g %g %g\n' % ((R + r * math.cos(v)) * math.cos(u), r * math.sin(v), (R + r * math.cos(v)) * math.sin(u)))
        for i in range(n):
            for j in range(m):
                a, b = i * m + j, ((i + 1) % n) * m + j
                c, d = ((i + 1) % n) * m + (j + 1) % m, i * m + (j + 1) % m
                f.write('f %d %d %d\nf %d %d %d\n' % (a + 1, d + 1, c + 1, a + 1, c + 1, b + 1))

for s in ('scene', 'scene/masks', 'renders'):
    os.makedirs(os.path.join(tmp, s), exist_ok=True)
W, H = 40, 30
def rect(path, x0, x1):
    write_png(path, W, H, 1, bytes(255 if x0 <= x < x1 and 5 <= y < 25 else 0 for y in range(H) for x in range(W)))
rect(os.path.join(tmp, 'scene/masks/a.png'), 10, 30)   # 20 x 20
rect(os.path.join(tmp, 'renders/a.png'), 15, 35)       # overlap 15 x 20, union 25 x 20: IoU 0.6
cube(os.path.join(tmp, 'cube1.obj'), 0.5)
cube(os.path.join(tmp, 'cube11.obj'), 0.55)
torus(os.path.join(tmp, 'scene/truth.obj'))
json.dump({'scene': 'synthetic', 'truth_genus': 1}, open(os.path.join(tmp, 'scene/scene.json'), 'w'))
json.dump({'faces': {'final': 100}, 'texture': {'faces_unseen': 25}, 'seconds': {'total': 1.5}},
          open(os.path.join(tmp, 'report.json'), 'w'))
PY
"$TEXFORGE" info --json "$tmp/scene/truth.obj" > "$tmp/torus_info.json" || { echo "FAIL: info torus"; exit 1; }
"$TEXFORGE" info --json "$tmp/cube1.obj" > "$tmp/cube_info.json" || { echo "FAIL: info cube"; exit 1; }
sc="$TEXFORGE_SOURCE_DIR/bench/capture_real.py"
for m in torus cube; do
  model="$tmp/scene/truth.obj"; [ $m = cube ] && model="$tmp/cube1.obj"
  "$py" "$sc" score --scene "$tmp/scene" --renders "$tmp/renders" --names a.png --model "$model" \
    --info "$tmp/${m}_info.json" --report "$tmp/report.json" --wall 2 --samples 20000 --json "$tmp/$m.json" >/dev/null ||
    { echo "FAIL: score ($m)"; exit 1; }
done
"$py" - "$tmp" "$sc" <<'PY'
import importlib.util, json, sys
tmp, sc = sys.argv[1], sys.argv[2]
spec = importlib.util.spec_from_file_location('capture_real', sc)
cr = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cr)
t, c = json.load(open(tmp + '/torus.json')), json.load(open(tmp + '/cube.json'))
d = cr.surface_distance(tmp + '/cube11.obj', tmp + '/cube1.obj', None, 40000)
ok = True
def check(name, cond, value):
    global ok
    print(f"{name}: {value} {'ok' if cond else 'FAIL'}")
    ok &= bool(cond)
check('IoU of the rectangles (0.6)', abs(t['iou_mean'] - 0.6) < 1e-9, t['iou_mean'])
check('torus genus 1, holes kept', t['genus'] == 1 and t['holes_kept'] and t['closed'], (t['genus'], t['holes_kept']))
check('torus to itself < 0.6%', t['distance']['mean_pct'] < 0.6, round(t['distance']['mean_pct'], 4))
check('cube genus 0, holes not kept', c['genus'] == 0 and not c['holes_kept'], (c['genus'], c['holes_kept']))
check('cube far from the torus > 5%', c['distance']['mean_pct'] > 5, round(c['distance']['mean_pct'], 2))
check('nested cubes 2.9-3.4% mean', 2.8 < d['mean_pct'] < 3.4, round(d['mean_pct'], 3))
check('nested cubes p95 < 4.2%', d['p95_pct'] < 4.2, round(d['p95_pct'], 3))
check('unseen fraction 0.25', abs(t['unseen_fraction'] - 0.25) < 1e-12, t['unseen_fraction'])
sys.exit(0 if ok else 1)
PY
