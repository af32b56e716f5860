#!/usr/bin/python3
"""scale_inputs.py SHARED_MESHES OUT_DIR: the large inputs of the unwrap scale benchmark.

  bunny_x16.obj  stanford-bunny subdivided 1:4 twice (1.11M triangles; the scan's holes kept)
  scan5m.obj     stanford-bunny subdivided three times (4.44M) + ogre subdivided once (496k), side
                 by side, + 2,000 non-manifold fins (a third triangle on an existing edge, to a far
                 vertex): 4.94M triangles, 2,000 non-manifold edges, 45 components, 2,018 holes.
Uses bench/subdivide.py (midpoint 1:4). Deterministic (fixed seed)."""
import os
import random
import subprocess
import sys

here = os.path.dirname(os.path.abspath(__file__))
meshes, out = sys.argv[1], sys.argv[2]
os.makedirs(out, exist_ok=True)


def subdivide(src, dst):
    if not os.path.exists(dst):
        subprocess.run([sys.executable, os.path.join(here, 'subdivide.py'), src, dst], check=True)


b = os.path.join(out, 'bunny')
subdivide(os.path.join(meshes, 'bunny/stanford-bunny.obj'), b + '_x4.obj')
subdivide(b + '_x4.obj', b + '_x16.obj')
subdivide(b + '_x16.obj', b + '_x64.obj')
subdivide(os.path.join(meshes, 'ogre/ogre.obj'), os.path.join(out, 'ogre_x4.obj'))

random.seed(1)
with open(os.path.join(out, 'scan5m.obj'), 'w') as f:
    nv = 0
    faces = []
    for path, dx in ((b + '_x64.obj', 0.0), (os.path.join(out, 'ogre_x4.obj'), 0.5)):
        base = nv
        for line in open(path):
            if line.startswith('v '):
                x, y, z = map(float, line.split()[1:4])
                f.write('v %.6f %.6f %.6f\n' % (x + dx, y, z))
                nv += 1
            elif line.startswith('f '):
                faces.append([int(t.split('/')[0]) + base for t in line.split()[1:4]])
    first = len(faces)
    bunny_faces = faces[:first]
    for _ in range(2000):
        t = random.choice(bunny_faces[: len(bunny_faces) // 2])
        f.write('v 0 0 0\n')
        nv += 1
        faces.append([t[0], t[1], nv])
    for t in faces:
        f.write('f %d %d %d\n' % tuple(t))
print('wrote', os.path.join(out, 'bunny_x16.obj'), os.path.join(out, 'scan5m.obj'))
