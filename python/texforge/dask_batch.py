"""texforge-dask: a texforge batch manifest on a Dask distributed cluster.

The same manifest as ``texforge batch`` (one JSON job a line; see ``texforge batch --help``), the
same job runner: each Dask task calls :func:`texforge.run_job` in the worker's own process (no
subprocess per job), so a job gives the same output bytes here as in the local pool, and a rerun
skips the jobs whose inputs, command and options are unchanged.

    texforge-dask MANIFEST.jsonl -o OUT_DIR --local 4
    texforge-dask MANIFEST.jsonl -o OUT_DIR --scheduler tcp://HOST:8786

Inputs are read from a path every worker sees (the manifest's folder), or sent as bytes with
``--send-inputs`` (workers run in a scratch folder and send the job folder back), for workers
without a shared file system. A task whose worker dies is run again elsewhere (Dask reschedules
it; ``--retries`` more times for a task that raises). One failed job never stops the rest.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
import uuid
from pathlib import Path
from typing import Callable, Optional


def _run_shared(job: dict, manifest_dir: str, out_dir: str, threads: int, force: bool) -> dict:
    import texforge

    return texforge.run_job(job, manifest_dir, out_dir, threads=threads, force=force)


def _run_sent(job: dict, inputs: dict, threads: int, force: bool) -> dict:
    """Runs a job in a scratch folder of the worker: inputs arrive as {relative path: bytes},
    the job folder goes back as {"report": ..., "files": {relative path: bytes}}."""
    import texforge

    with tempfile.TemporaryDirectory(prefix="texforge-dask-") as tmp:
        mdir, out = Path(tmp, "in"), Path(tmp, "out")
        for rel, data in inputs.items():
            p = mdir / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)
        out.mkdir()
        report = texforge.run_job(job, str(mdir), str(out), threads=threads, force=force)
        root = out / job["id"]
        files = {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}
        return {"report": report, "files": files}


def _input_files(job: dict, manifest_dir: Path) -> dict:
    """Every input file of a job (folders recursively), by path relative to the manifest."""
    files = {}
    for rel in job.get("inputs", {}).values():
        p = manifest_dir / rel
        paths = sorted(q for q in p.rglob("*") if q.is_file()) if p.is_dir() else [p]
        for q in paths:
            if q.is_file():  # a missing input is the job's own error, reported by run_job
                files[q.relative_to(manifest_dir).as_posix()] = q.read_bytes()
    return files


def _write_job_folder(out_dir: Path, job_id: str, files: dict) -> None:
    """The job folder the worker sent, written atomically (a scratch folder renamed into place)."""
    tmp = out_dir / f".tmp-{job_id}-{uuid.uuid4().hex[:8]}"
    for rel, data in files.items():
        p = tmp / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    tmp.mkdir(exist_ok=True)
    final = out_dir / job_id
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)


def run_manifest(manifest: str | os.PathLike, out_dir: str | os.PathLike, client, *, threads: int = 1,
                 force: bool = False, retries: int = 2, send_inputs: bool = False,
                 progress: Optional[Callable[[int, int, dict], None]] = None) -> list[dict]:
    """Runs every job of `manifest` on the Dask `client`; returns the job reports in manifest
    order (the same dicts ``texforge batch`` writes to OUT_DIR/<id>/report.json)."""
    import texforge
    from distributed import as_completed

    manifest = Path(manifest).resolve()
    jobs = texforge.read_manifest(str(manifest))  # the batch's own parser: errors name the line
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    run = uuid.uuid4().hex[:8]  # task keys unique per run: a rerun is never served from a cache
    futures = {}
    reports = {}
    for job in jobs:
        key = f"texforge-job-{job['id']}-{run}"
        if send_inputs:
            done = None if force else texforge.finished_report(job, manifest.parent, out)
            if done is not None:  # finished earlier, same content hash: nothing to send
                reports[job["id"]] = done
                continue
            fut = client.submit(_run_sent, job, _input_files(job, manifest.parent), threads, force, key=key,
                                retries=retries, pure=False)
        else:
            fut = client.submit(_run_shared, job, str(manifest.parent), str(out), threads, force, key=key,
                                retries=retries, pure=False)
        futures[fut] = job
    for fut in as_completed(list(futures)):
        job = futures[fut]
        try:
            result = fut.result()
            if send_inputs:
                report = result["report"]
                _write_job_folder(out, job["id"], result["files"])
            else:
                report = result
        except Exception as e:  # the task failed more often than allowed (a worker died each time)
            report = {"id": job["id"], "command": job["command"], "status": "failed", "exit_code": None,
                      "error": f"{type(e).__name__}: {e}"}
        reports[job["id"]] = report
        if progress:
            progress(len(reports), len(jobs), report)
    return [reports[job["id"]] for job in jobs]


def summary(reports: list[dict], seconds: float, where: str) -> str:
    """The summary table, as ``texforge batch`` prints it (the same C++ code)."""
    import texforge

    return texforge.batch_summary(reports, seconds, where)


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="texforge-dask", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n\n".join(__doc__.split("\n\n")[1:]))
    ap.add_argument("manifest", help="JSON Lines manifest (the format of texforge batch)")
    ap.add_argument("-o", "--output", required=True, help="output folder: OUT_DIR/<id>/ per job")
    where = ap.add_mutually_exclusive_group(required=True)
    where.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://HOST:8786")
    where.add_argument("--local", type=int, metavar="N", help="start a LocalCluster of N worker processes")
    ap.add_argument("--threads-per-job", type=int, default=1, help="TBB threads of each job (default 1)")
    ap.add_argument("--retries", type=int, default=2, help="reruns of a task that raised (default 2)")
    ap.add_argument("--force", action="store_true", help="rerun jobs whose recorded hash matches")
    ap.add_argument("--send-inputs", action="store_true",
                    help="send inputs and outputs as bytes (workers without the shared folder)")
    ap.add_argument("--report", help="write every job's report and the totals as JSON")
    ap.add_argument("-q", "--quiet", action="store_true", help="no progress line")
    a = ap.parse_args(argv)
    if a.local is not None and a.local < 1:
        ap.error("--local: expected at least 1 worker")
    if a.threads_per_job < 1:
        ap.error("--threads-per-job: expected at least 1")

    import texforge
    from distributed import Client, LocalCluster

    cluster = None
    try:
        if a.local is not None:
            cluster = LocalCluster(n_workers=a.local, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        else:
            client = Client(a.scheduler, timeout="30s")
    except OSError as e:
        print(f"texforge-dask: error: --scheduler {a.scheduler}: {e}", file=sys.stderr)
        return 1
    tty = sys.stderr.isatty() and not a.quiet

    def progress(done, total, report):
        if tty:
            print(f"\r{done}/{total} jobs", end="" if done < total else "\n", file=sys.stderr, flush=True)

    t0 = time.monotonic()
    try:
        reports = run_manifest(a.manifest, a.output, client, threads=a.threads_per_job, force=a.force,
                               retries=a.retries, send_inputs=a.send_inputs, progress=progress)
    except texforge.Error as e:
        print(f"texforge-dask: error: {e}", file=sys.stderr)
        return 1
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    seconds = time.monotonic() - t0
    where = f"Dask {'LocalCluster of ' + str(a.local) if a.local else a.scheduler}, {a.threads_per_job} thread(s) per job"
    print(summary(reports, seconds, where), end="")
    if a.report:
        totals = {s: sum(r.get("status") == s for r in reports) for s in ("ok", "failed", "skipped")}
        text = json.dumps({"manifest": a.manifest, "output": str(Path(a.output).resolve()), "jobs": len(reports),
                           **totals, "seconds": {"wall": seconds, "jobs": sum(r.get("seconds", 0) for r in reports)},
                           "results": reports}, indent=1)
        tmp = Path(a.report).with_name(Path(a.report).name + ".tmp")
        tmp.write_text(text + "\n")
        os.replace(tmp, a.report)
    return 1 if any(r.get("status") == "failed" for r in reports) else 0


if __name__ == "__main__":
    sys.exit(main())
