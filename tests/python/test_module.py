# The Python module texforge: numpy round trips and views, every function once on tiny data, the
# CLI's option definitions (names, checks, errors), texforge.Error, the GIL released, progress.
import json
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import texforge
from conftest import SPOT, grid

TEXFORGE = os.environ.get("TEXFORGE")


# --- Mesh and numpy ------------------------------------------------------------------------------

def test_mesh_round_trip_arrays_and_views():
    p, t = grid(8)
    m = texforge.mesh(p, t, uv=p[:, [0, 2]], colors=np.ones((len(p), 4), np.float32), face_segment=np.zeros(len(t), np.int32))
    assert m.positions.dtype == np.float32 and m.positions.shape == p.shape
    assert m.triangles.dtype == np.uint32 and np.array_equal(m.triangles, t)
    assert np.array_equal(m.uv, p[:, [0, 2]]) and np.array_equal(m.uv_index, t)
    assert m.segment_names == ["segment 0"] and m.colors.shape == (len(p), 4)
    # The properties are views of the C++ storage: the same memory each time, owned by the Mesh,
    # and a write through one is what the C++ side sees (info's bounding box).
    a, b = m.positions, m.positions
    assert np.shares_memory(a, b) and a.base is not None
    assert not np.shares_memory(a, p)  # the constructor copied the input once
    a[0, 1] = 5.0
    assert texforge.info(m)["bounding_box"]["max"][1] == 5.0
    # Reassigning: the same length writes the same storage (views follow); another length gets
    # new storage while views taken before keep the old values (retired, not freed).
    m.positions = p * 2
    assert np.shares_memory(a, m.positions) and np.array_equal(a, p * 2)
    small, _ = grid(2)
    old = m.positions
    m.positions = small
    assert m.positions.shape == small.shape and np.array_equal(old, p * 2)
    # A view keeps the mesh alive.
    v = texforge.mesh(p, t).positions
    import gc
    gc.collect()
    assert np.array_equal(v, p)


def test_mesh_rejects_bad_arrays():
    p, t = grid(2)
    with pytest.raises(texforge.Error, match="refers to vertex 100"):
        texforge.mesh(p, t + 100)
    with pytest.raises(ValueError, match=r"\(n,3\)"):
        texforge.mesh(p[:, :2], t)


def test_read_write_round_trip(tmp_path, spot):
    assert spot.triangle_count == 5856 and spot.uv.shape[1] == 2
    for ext in (".ply", ".obj", ".glb"):
        path = tmp_path / ("spot" + ext)
        texforge.write_mesh(spot, path)
        back = texforge.read_mesh(path)
        assert back.triangle_count == spot.triangle_count
        # glTF/PLY split vertices along UV seams; the corner positions are the same.
        assert np.allclose(back.positions[back.triangles], spot.positions[spot.triangles], atol=1e-6)


def test_info_matches_cli():
    d = texforge.info(SPOT)
    assert d["triangles"] == 5856 and d["format"] == "obj" and d["attributes"]["uv"]
    if TEXFORGE:
        cli = json.loads(subprocess.run([TEXFORGE, "info", SPOT, "--json"], check=True, capture_output=True).stdout)
        assert d == cli


def test_read_image():
    img = texforge.read_image(os.path.join(os.path.dirname(SPOT), "spot_texture.png"))
    assert img.ndim == 3 and img.dtype == np.uint8 and img.shape[2] in (3, 4) and img.flags["C_CONTIGUOUS"]
    assert img.base is not None  # numpy owns the decoded pixels through a capsule, no copy


# --- unwrap / stats: the CLI's options, in memory -----------------------------------------------

def test_unwrap_and_stats():
    p, t = grid(16, bump=0.3)
    m = texforge.mesh(p, t)
    out, report = texforge.unwrap(m, method="lscm", resolution=256, json=True)
    assert m.uv.shape == (0, 2)  # the input is not changed
    assert out.uv.shape[1] == 2 and out.uv_index.shape == t.shape and len(out.face_chart) == 0
    assert report["charts"] >= 1 and report["resolution"] == 256 and "distortion" in report
    assert 0 <= out.uv.min() and out.uv.max() <= 1
    s = texforge.stats(out, resolution=128)
    assert s["raster_res"] == 128 and s["faces"] == len(t) and s["flipped"] == 0


def test_unwrap_same_result_as_cli(tmp_path, spot):
    if not TEXFORGE:
        pytest.skip("TEXFORGE not set")
    cli_out = tmp_path / "cli.ply"
    subprocess.run([TEXFORGE, "unwrap", SPOT, "-o", str(cli_out), "--max-angle", "50", "-q"], check=True)
    out, report = texforge.unwrap(spot, max_angle=50)
    back = texforge.read_mesh(cli_out)
    texforge.write_mesh(out, tmp_path / "py.ply")
    mine = texforge.read_mesh(tmp_path / "py.ply")
    assert np.array_equal(mine.uv, back.uv) and np.array_equal(mine.uv_index, back.uv_index)


def test_options_are_the_clis():
    p, t = grid(4)
    m = texforge.mesh(p, t)
    with pytest.raises(texforge.Error, match="max-angle"):
        texforge.unwrap(m, max_angle=500)  # CLI::Range(1, 179)
    with pytest.raises(texforge.Error, match="no-such-option"):
        texforge.unwrap(m, no_such_option=1)
    with pytest.raises(texforge.Error, match="charts"):
        texforge.unwrap(m, charts="nonsense")  # CLI::IsMember
    assert "--max-angle" in texforge.help_text("unwrap") and "60" in texforge.help_text("unwrap")


def test_missing_file_is_an_error_naming_it(tmp_path):
    missing = str(tmp_path / "missing.obj")
    with pytest.raises(texforge.Error) as e:
        texforge.read_mesh(missing)
    assert e.value.file == missing and e.value.message and missing in str(e.value)
    with pytest.raises(texforge.Error) as e:
        texforge.info(missing)
    assert e.value.file == missing
    with pytest.raises(texforge.Error) as e:
        texforge.bake(missing, SPOT, maps=["normal"], resolution=32)
    assert missing in str(e.value)
    assert issubclass(texforge.Error, Exception)
    import pickle
    back = pickle.loads(pickle.dumps(e.value))
    assert type(back) is texforge.Error and back.file == e.value.file and str(back) == str(e.value)


# --- GIL and progress ---------------------------------------------------------------------------

def test_gil_released_two_threads_overlap():
    # Two threads unwrap two meshes (no progress callback: calling Python would hand the GIL over)
    # while this thread ticks every millisecond. Were the GIL held during a call, no Python could
    # run for the whole of it: the ticks would stop for at least one call's duration.
    meshes = [texforge.mesh(*grid(70, bump=b)) for b in (0.2, 0.4)]
    spans = [None, None]
    barrier = threading.Barrier(3)

    def work(k):
        barrier.wait()
        t0 = time.perf_counter()
        texforge.unwrap(meshes[k])
        spans[k] = (t0, time.perf_counter())

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for th in threads:
        th.start()
    barrier.wait()
    ticks = [time.perf_counter()]
    while any(th.is_alive() for th in threads):
        time.sleep(0.001)
        ticks.append(time.perf_counter())
    for th in threads:
        th.join()
    (a0, a1), (b0, b1) = spans
    shortest = min(a1 - a0, b1 - b0)
    gap = max(np.diff(ticks))
    assert a0 < b1 and b0 < a1, f"calls do not overlap: {spans}"
    assert gap < 0.5 * shortest, f"Python stalled {gap:.3f} s during calls of {shortest:.3f} s: GIL held?"


def test_progress_callback_and_its_exception():
    p, t = grid(10)
    m = texforge.mesh(p, t)
    seen = []
    texforge.unwrap(m, progress=lambda stage, f: seen.append((stage, f)))
    stages = [s for s, _ in seen]
    assert stages[0] == "charts" and "pack" in stages and seen[-1] == ("pack", 1.0)

    class Stop(Exception):
        pass

    def stop(stage, fraction):
        raise Stop(stage)

    with pytest.raises(Stop):
        texforge.unwrap(m, progress=stop)


# --- every other function once, on tiny data ----------------------------------------------------

def test_bake(tmp_path, spot):
    low, _ = texforge.unwrap(spot, resolution=64)
    images, report = texforge.bake(spot, low, maps=["normal", "ao"], resolution=32, ao_rays=4)
    assert set(images) == {"normal", "ao"} and images["normal"].shape[:2] == (32, 32)
    assert report["resolution"] == 32 and report["low_triangles"] == 5856


def test_render_texture_capture(frames, spot):
    img, rreport = texforge.render(spot, size="64x48", view="30,20")
    assert img.shape[:2] == (48, 64) and img.dtype == np.uint8
    assert rreport["width"] == 64 and rreport["faces"] == 5856 and 0 < rreport["coverage_fraction"] < 1
    assert rreport["output"] is None
    assert (frames / "cameras.json").exists()
    model, report = texforge.capture(frames / "cameras.json", frames / "images", masks=frames / "masks", grid=32,
                                     faces=400, resolution=64)
    assert report["views"] == 16 and 0 < model.triangle_count <= 400 and model.texture_uris
    textured, treport = texforge.texture_from_photos(SPOT, frames / "cameras.json", frames / "images", resolution=64)
    assert textured.triangle_count == 5856 and textured.texture_uris and isinstance(treport, dict)


def test_fuse_morph_weather(tmp_path, spot):
    low, _ = texforge.unwrap(spot, resolution=64)
    maps_dir = tmp_path / "maps"
    images, _ = texforge.bake(spot, low, maps="normal,color", resolution=32, output=maps_dir)
    fused, freport = texforge.fuse(maps_dir / "color.png", maps_dir / "normal.png")
    assert fused.ndim == 3 and fused.shape[:2] == (32, 32) and set(images) == {"normal", "color"}
    assert freport["width"] == 32 and freport["delta_e2000"] >= 0
    model, report = texforge.morph(SPOT, faces=500, resolution=32, ao_rays=0, samples=1)
    assert 0 < model.triangle_count <= 500 and isinstance(report, dict)
    photo = tmp_path / "photo.png"
    texforge.render(spot, output=photo, size="48x48", shading="shaded", background="128,128,128")
    sample = texforge.weather_sample(photo, tmp_path / "sample", max_nodes=256)
    assert isinstance(sample, dict) and (tmp_path / "sample" / "albedo.png").exists()
    weathered, wreport = texforge.weather_apply(spot, tmp_path / "sample", texture_size=32)
    assert weathered.triangle_count > 0 and isinstance(wreport, dict)
