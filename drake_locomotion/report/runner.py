"""Runs the report's jobs as subprocesses, each at most once per content key.

A job's cache entry is the folder `<cache_dir>/<job id>/`: record.json (what the report
reads), the app's summary.json, stdout.txt, stderr.txt and out/ (its --output_dir). An
entry is reused while its key (`cache.job_key`) matches; it is replaced whole (built
beside it, then renamed). Runs that end on their own are cached whatever their exit
code (the same inputs fail the same way); a timeout or a kill is not.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from pathlib import Path

from drake_locomotion.report.cache import job_key, source_digest
from drake_locomotion.report.figures import Job
from drake_locomotion.report.machine import machine_info, utc_now

RECORD = "record.json"
# Longest failure reason kept from a run's output [characters].
REASON_LENGTH = 240


def load_record(cache_dir: Path, job_id: str) -> dict | None:
    """The cached record of a job, or None."""
    path = Path(cache_dir) / job_id / RECORD
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _write_json(path: Path, data) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    os.replace(tmp, path)


def failure_reason(exit_code: int, stdout: str, stderr: str, summary: dict | None) -> str:
    """Why a run failed, in one line: its exit code and the last line that says so
    (an "error: ..." line first, else stderr's last line that is not a log notice)."""
    lines = [line.strip() for line in stderr.replace("\r", "\n").splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("error:") or "Error" in line]
    useful = [line for line in lines if not line.startswith(("INFO:", "WARNING:drake"))]
    parts = [f"exit code {exit_code}"]
    if errors or useful:
        parts.append((errors or useful)[-1])
    failed = [line.strip() for line in stdout.splitlines() if "FAILED" in line]
    if failed:
        parts.append(failed[-1])
    if summary is not None and summary.get("success") is False:
        termination = [
            line.split(None, 1)[1].strip()
            for line in stdout.splitlines()
            if line.startswith("termination") and len(line.split(None, 1)) == 2
        ]
        parts.append("success: no" + (f" ({termination[-1]})" if termination else ""))
    reason = ": ".join(parts)
    return reason if len(reason) <= REASON_LENGTH else reason[: REASON_LENGTH - 3] + "..."


def run_job(
    job: Job, key: str, *, root: Path, cache_dir: Path, machine: dict, python: str = sys.executable
) -> dict:
    """Runs one job into a fresh cache entry (replacing the old one) and returns its
    record."""
    final = cache_dir / job.id
    work = cache_dir / f".{job.id}.tmp{os.getpid()}"
    shutil.rmtree(work, ignore_errors=True)
    (work / "out").mkdir(parents=True)
    summary_path = work / "summary.json"
    argv = [python, *job.argv(str(summary_path), str(work / "out"))]
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(root), *filter(None, [env.get("PYTHONPATH")])])
    env["MPLBACKEND"] = "Agg"
    measured_at = utc_now()
    load_average = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    t0 = time.perf_counter()
    with open(work / "stdout.txt", "w") as out, open(work / "stderr.txt", "w") as err:
        try:
            proc = subprocess.run(
                argv,
                cwd=root,
                env=env,
                stdout=out,
                stderr=err,
                stdin=subprocess.DEVNULL,
                timeout=job.timeout_s,
            )
            exit_code = proc.returncode
        except subprocess.TimeoutExpired:
            exit_code = None
    wall = time.perf_counter() - t0
    stdout = (work / "stdout.txt").read_text(errors="replace")
    stderr = (work / "stderr.txt").read_text(errors="replace")
    try:
        summary = json.loads(summary_path.read_text())
    except (OSError, ValueError):
        summary = None
    if exit_code is None:
        status, reason = "failed", f"timed out after {job.timeout_s:g} s"
    elif exit_code == 0 and summary is None:
        status, reason = "failed", "exit code 0 but no summary written"
    elif exit_code == 0:
        status, reason = "ok", None
    else:
        status, reason = "failed", failure_reason(exit_code, stdout, stderr, summary)
    record = {
        "job": job.id,
        "figure": job.figure,
        "kind": job.kind,
        "key": key,
        "command": job.command(),
        "status": status,
        "exit_code": exit_code,
        "reason": reason,
        "measured_at": measured_at,
        # Runnable processes on the machine when the run started (1-minute mean): other
        # jobs slow the timings down.
        "load_average": load_average,
        "wall_time_s": wall,
        "machine": machine,
        "cacheable": exit_code is not None and exit_code >= 0,
        "images": [name for name in job.images if (work / "out" / name).is_file()],
        "summary": summary,
    }
    _write_json(work / RECORD, record)
    old = cache_dir / f".{job.id}.old{os.getpid()}"
    if final.exists():
        os.replace(final, old)
    os.replace(work, final)
    shutil.rmtree(old, ignore_errors=True)
    return record


class Progress:
    """A progress bar on stderr: jobs done of all, cache hits, what is running."""

    def __init__(self, total: int, enabled: bool = True, stream=None) -> None:
        self.total, self.done, self.hits = total, 0, 0
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty() if hasattr(self.stream, "isatty") else False
        self.running: dict[str, float] = {}
        self.t0 = time.perf_counter()
        self._lock = threading.Lock()

    def _bar(self) -> str:
        filled = int(30 * self.done / max(self.total, 1))
        now = time.perf_counter()
        running = ", ".join(f"{job} {now - t:.0f} s" for job, t in self.running.items())
        return (
            f"[{'#' * filled}{'.' * (30 - filled)}] {self.done}/{self.total} "
            f"({self.hits} cached) {now - self.t0:.0f} s"
            + (f"  running: {running}" if running else "")
        )

    def draw(self) -> None:
        if self.enabled and self.tty:
            with self._lock:
                self.stream.write("\r\033[K" + self._bar())
                self.stream.flush()

    def start(self, job_id: str) -> None:
        self.running[job_id] = time.perf_counter()
        self.draw()

    def finish(self, record: dict, hit: bool) -> None:
        self.running.pop(record["job"], None)
        self.done += 1
        self.hits += hit
        if self.enabled and record["status"] != "not run":
            how = "cached" if hit else f"{record['wall_time_s']:.1f} s"
            line = f"{record['status']:6s} {record['job']} ({how})"
            if record.get("reason"):
                line += f": {record['reason']}"
            with self._lock:
                self.stream.write(("\r\033[K" if self.tty else "") + line + "\n")
                if not self.tty:
                    self.stream.write(self._bar() + "\n")
                self.stream.flush()
            self.draw()

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\r\033[K" + self._bar() + "\n")
            self.stream.flush()


def not_run_record(job: Job, key: str) -> dict:
    return {
        "job": job.id,
        "figure": job.figure,
        "kind": job.kind,
        "key": key,
        "command": job.command(),
        "status": "not run",
        "reason": f"no cached result; `--only {job.figure}` runs it",
        "summary": None,
        "images": [],
        "machine": None,
        "measured_at": None,
    }


def run_jobs(
    jobs: list[Job],
    *,
    root: str | Path,
    cache_dir: str | Path,
    selected: set[str] | None = None,
    force: bool = False,
    parallel: int = 1,
    progress: bool = True,
    python: str = sys.executable,
) -> list[dict]:
    """Every job's record, in the order of `jobs`, each with "from_cache" (and "stale"
    when it was not selected and its inputs changed since it ran).

    Selected jobs (all when `selected` is None) are run unless their cache entry's key
    matches (always with `force`); the others are read from the cache as they are."""
    root, cache_dir = Path(root).resolve(), Path(cache_dir).resolve()
    cache_dir.mkdir(parents=True, exist_ok=True)
    sources = source_digest(root)
    machine = machine_info(root)
    keys = {job.id: job_key(job, root, sources) for job in jobs}
    records: dict[str, dict] = {}
    todo = []
    bar = Progress(len(jobs), enabled=progress)
    for job in jobs:
        cached = load_record(cache_dir, job.id)
        chosen = selected is None or job.id in selected
        fresh = (
            cached is not None
            and cached.get("key") == keys[job.id]
            and cached.get("cacheable", True)
        )
        if chosen and (force or not fresh):
            todo.append(job)
            continue
        if cached is None:
            record = not_run_record(job, keys[job.id])
        else:
            record = dict(cached, from_cache=True, stale=cached.get("key") != keys[job.id])
        records[job.id] = record
        bar.finish(record, hit=cached is not None)

    def work(job: Job) -> dict:
        bar.start(job.id)
        try:
            return run_job(
                job, keys[job.id], root=root, cache_dir=cache_dir, machine=machine, python=python
            )
        except OSError as e:  # the run could not start or its entry not be written
            record = not_run_record(job, keys[job.id])
            record.update(
                status="failed",
                reason=f"{type(e).__name__}: {e}",
                wall_time_s=0.0,
                measured_at=utc_now(),
                machine=machine,
                cacheable=False,
            )
            return record

    with ThreadPoolExecutor(max_workers=max(1, parallel)) as pool:
        pending = {pool.submit(work, job): job for job in todo}
        while pending:
            finished, _ = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
            for future in finished:
                job = pending.pop(future)
                record = dict(future.result(), from_cache=False, stale=False)
                records[job.id] = record
                bar.finish(record, hit=False)
            bar.draw()
    bar.close()
    return [records[job.id] for job in jobs]
