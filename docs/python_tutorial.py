#!/usr/bin/python3
"""texforge from Python in five steps (docs/python.md). From the repository root, after a build:

    PYTHONPATH=build/python /usr/bin/python3 docs/python_tutorial.py [OUT_DIR]

Reads the bundled Spot, looks at it with numpy, unwraps it with a progress bar (and a checker
texture), bakes a normal and an occlusion map from a bumped copy, and renders the unwrapped mesh. Writes OUT_DIR (default
/tmp/texforge-tutorial): spot_unwrapped.glb, spot_baked.glb, render.png.
"""
import os
import sys

import numpy as np

import texforge

out = sys.argv[1] if len(sys.argv) > 1 else "/tmp/texforge-tutorial"
os.makedirs(out, exist_ok=True)

# 1. A mesh is numpy arrays: views of the C++ storage, no copy.
spot = texforge.read_mesh("data/spot/spot.obj")
print(spot, "bounds", spot.positions.min(axis=0), spot.positions.max(axis=0))
print("info:", {k: texforge.info(spot)[k] for k in ("vertices", "triangles", "components", "genus")})

# 2. Unwrap, with the CLI's options as keywords (texforge.help_text("unwrap") lists them) and a
#    progress callback; tqdm when it is installed, a plain print otherwise.
try:
    from tqdm import tqdm

    bar = tqdm(total=100, unit="%", leave=False)

    def progress(stage, fraction):
        bar.set_description(stage)
        bar.update(int(fraction * 100) - bar.n)
except ImportError:
    def progress(stage, fraction):
        if fraction in (0.0, 1.0):
            print(f"  {stage} {fraction:.0%}")

low, report = texforge.unwrap(spot, max_angle=50, resolution=512, checker=16, report=os.path.join(out, "unwrap.json"),
                              progress=progress)
print(f"unwrap: {report['charts']} charts in {report['seconds']['total']:.2f} s, "
      f"L2 stretch {report['distortion']['l2_stretch']:.3f}")
print("stats:", {k: round(v, 4) for k, v in texforge.stats(low).items() if k in ("angle_rms_deg", "utilization")})
texforge.write_mesh(low, os.path.join(out, "spot_unwrapped.glb"))

# 3. Edit geometry with numpy: a bumpy copy (waves in y).
high = spot.copy()
p = high.positions  # a view: writing it edits the mesh
p[:, 1] += 0.02 * np.sin(20 * p[:, 0]) * np.sin(20 * p[:, 2])

# 4. Bake the bumps into the unwrapped mesh's atlas: maps as numpy arrays, or (output=MESH) the
#    low-poly mesh written with the maps attached.
maps, bake_report = texforge.bake(high, low, maps=["normal", "ao"], resolution=256, ao_rays=16)
print("bake:", {name: (a.shape, a.dtype.name) for name, a in maps.items()}, f"mean AO {maps['ao'].mean() / 255:.2f}",
      f"{bake_report['seconds']['total']:.2f} s")
texforge.bake(high, low, maps="normal,ao", resolution=256, ao_rays=16, output=os.path.join(out, "spot_baked.glb"))

# 5. Render the unwrapped mesh with its checker texture: a picture of the atlas's distortion.
image, render_report = texforge.render(low, view="150,20", size="320x320", output=os.path.join(out, "render.png"))
print("render:", image.shape, image.dtype, f"{render_report['coverage_fraction']:.0%} covered ->", os.path.join(out, "render.png"))

# Errors are texforge.Error, naming the file or option.
try:
    texforge.unwrap(spot, max_angle=500)
except texforge.Error as e:
    print("error:", e)
