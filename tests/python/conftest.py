# Shared fixtures of the Python module's tests (tests/python/run.sh runs them against build/python).
import os

import numpy as np
import pytest

import texforge

SOURCE = os.environ.get("TEXFORGE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SPOT = os.path.join(SOURCE, "data", "spot", "spot.obj")


def grid(n=20, bump=0.0):
    """An n x n quad grid (2 n^2 triangles) in the xz-plane, optionally a bump in y."""
    u = np.linspace(0.0, 1.0, n + 1, dtype=np.float32)
    x, z = np.meshgrid(u, u, indexing="xy")
    y = bump * np.sin(np.pi * x) * np.sin(np.pi * z)
    positions = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1).astype(np.float32)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
    a = (j * (n + 1) + i).ravel()
    b, c, d = a + 1, a + n + 1, a + n + 2
    triangles = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)]).astype(np.uint32)
    return positions, triangles


@pytest.fixture(scope="session")
def spot():
    return texforge.read_mesh(SPOT)


@pytest.fixture(scope="session")
def frames(tmp_path_factory):
    """16 turntable frames of data/spot (images, masks, cameras.json), rendered by the module."""
    d = tmp_path_factory.mktemp("frames")
    texforge.run("render", SPOT, turntable=16, frames=str(d / "f"), size="96x96")
    return d / "f"
