# texforge-dask (python/texforge/dask_batch.py): a manifest on a Dask LocalCluster, the workers
# running jobs in-process through the module. 20 small unwrap jobs on 2 workers; one worker killed
# by its pid in the middle loses no job; outputs byte-identical to `texforge batch`; a broken job
# (a missing file) is reported and the rest finish; --send-inputs gives the same bytes; the CLI on a
# scheduler and a worker started as separate processes (--scheduler) gives them too.
import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest

import texforge
from conftest import grid

distributed = pytest.importorskip("distributed")
from texforge import dask_batch  # noqa: E402


def outputs(folder):
    """{relative path: bytes} of every job output (logs and reports hold times: left out)."""
    root = Path(folder)
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and p.name not in ("report.json", "log.txt") and not p.name.startswith(".")}


@pytest.fixture(scope="module")
def manifest(tmp_path_factory):
    d = tmp_path_factory.mktemp("dask")
    (d / "meshes").mkdir()
    lines = []
    for i in range(19):
        n = 8 + 3 * (i % 5)  # 128-968 triangles: each job a few tens of milliseconds
        positions, triangles = grid(n, bump=0.2 + 0.05 * i)
        texforge.write_mesh(texforge.mesh(positions, triangles), str(d / "meshes" / f"g{i}.obj"))
        lines.append({"id": f"g{i}", "command": "unwrap", "inputs": {"input": f"meshes/g{i}.obj"},
                      "options": {"resolution": 128, "method": ["lscm", "abf", "arap"][i % 3]}})
    lines.insert(7, {"id": "broken", "command": "unwrap", "inputs": {"input": "meshes/missing.obj"}})
    m = d / "jobs.jsonl"
    m.write_text("".join(json.dumps(l) + "\n" for l in lines))
    return m


@pytest.fixture(scope="module")
def local_batch(manifest, tmp_path_factory):
    """The same manifest through `texforge batch` (the local pool): the reference bytes."""
    out = tmp_path_factory.mktemp("local") / "out"
    r = subprocess.run([os.environ["TEXFORGE"], "batch", str(manifest), "-o", str(out), "--jobs", "2", "-q"],
                       capture_output=True, text=True)
    assert r.returncode == 1, r.stderr  # the broken job
    return out


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        with distributed.Client(c) as cl:
            yield cl


def test_twenty_jobs_and_a_killed_worker(manifest, local_batch, client, tmp_path):
    out = tmp_path / "out"
    pids = list(client.run(os.getpid).values())
    assert len(pids) == 2
    killed = threading.Event()

    def progress(done, total, report):
        if done == 4 and not killed.is_set():  # in the middle: kill a worker process by its pid
            os.kill(pids[0], signal.SIGKILL)
            killed.set()

    t0 = time.monotonic()
    reports = dask_batch.run_manifest(manifest, out, client, progress=progress)
    assert killed.is_set()
    # The killed worker is gone (its nanny starts a new one); the run went on without it.
    with pytest.raises(ProcessLookupError):
        os.kill(pids[0], 0)
    print(f"20 jobs, one worker killed after 4: {time.monotonic() - t0:.2f} s")
    assert [r["id"] for r in reports][:8] == [f"g{i}" for i in range(7)] + ["broken"]
    status = {r["id"]: r["status"] for r in reports}
    assert status.pop("broken") == "failed"
    # No job lost with the killed worker ("skipped": it had finished the job, not yet reported it).
    assert set(status.values()) <= {"ok", "skipped"} and "ok" in status.values(), status
    broken = next(r for r in reports if r["id"] == "broken")
    assert "missing.obj" in broken["error"]
    assert outputs(out) == outputs(local_batch)  # byte-identical to the local pool
    assert len(outputs(out)) == 19
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no scratch folder left

    # A rerun skips the finished jobs (the broken one fails again).
    again = dask_batch.run_manifest(manifest, out, client)
    assert sorted({r["status"] for r in again if r["id"] != "broken"}) == ["skipped"]


def test_send_inputs_gives_the_same_bytes(manifest, local_batch, client, tmp_path):
    out = tmp_path / "sent"
    reports = dask_batch.run_manifest(manifest, out, client, send_inputs=True)
    assert sum(r["status"] == "ok" for r in reports) == 19
    assert outputs(out) == outputs(local_batch)


def test_cli_local_cluster_and_errors(manifest, tmp_path):
    launcher = Path(texforge.__file__).parent.parent.parent / "texforge-dask"  # build/texforge-dask
    script = [str(launcher)] if launcher.exists() else ["/usr/bin/python3", "-m", "texforge.dask_batch"]
    out = tmp_path / "cli"
    r = subprocess.run(script + [str(manifest), "-o", str(out), "--local", "2",
                        "--report", str(tmp_path / "r.json")], capture_output=True, text=True,
                       env=dict(os.environ), timeout=300)
    assert r.returncode == 1, r.stderr  # the broken job
    assert "20 jobs: 19 ok, 1 failed, 0 skipped" in r.stdout, r.stdout
    r = json.loads((tmp_path / "r.json").read_text())
    assert (r["ok"], r["failed"], r["skipped"], len(r["results"])) == (19, 1, 0, 20)
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"id": "a", "command": "paint"}\n')
    r = subprocess.run(script + [str(bad), "-o", str(tmp_path / "b"), "--local", "1"],
                       capture_output=True, text=True, env=dict(os.environ), timeout=120)
    assert r.returncode == 1 and "bad.jsonl:1" in r.stderr and "paint" in r.stderr, r.stderr


def test_cli_on_a_separate_scheduler_and_worker(manifest, local_batch, tmp_path):
    """--scheduler: a scheduler and a worker started as their own processes (as on a cluster,
    here on localhost), the manifest sent with --send-inputs from another folder: the same bytes."""
    import sys
    sched_file = tmp_path / "scheduler.json"
    env = dict(os.environ)
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                               "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(sched_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)]
    try:
        for _ in range(300):
            if sched_file.exists() and sched_file.stat().st_size > 0:
                break
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        worker_dir = tmp_path / "worker"
        worker_dir.mkdir()
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
                                       "--nthreads", "1", "--no-dashboard", "--local-directory", str(worker_dir)],
                                      cwd=worker_dir, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env))
        launcher = Path(texforge.__file__).parent.parent.parent / "texforge-dask"
        script = [str(launcher)] if launcher.exists() else [sys.executable, "-m", "texforge.dask_batch"]
        out = tmp_path / "remote"
        r = subprocess.run(script + [str(manifest), "-o", str(out), "--scheduler", address, "--send-inputs"],
                           capture_output=True, text=True, env=env, timeout=300, cwd=tmp_path)
        assert r.returncode == 1, r.stderr  # the broken job
        assert "20 jobs: 19 ok, 1 failed, 0 skipped" in r.stdout, r.stdout + r.stderr
        assert outputs(out) == outputs(local_batch)
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
