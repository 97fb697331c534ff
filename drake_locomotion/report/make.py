"""One call behind `apps/report.py`: select, run (or read from the cache), export."""

from __future__ import annotations

import shlex
import sys
import time
from pathlib import Path

from drake_locomotion.report.export import export_report
from drake_locomotion.report.figures import (
    BENCHMARKS,
    FIGURES,
    all_jobs,
    jobs_of_scenario_file,
    select_jobs,
)
from drake_locomotion.report.machine import machine_info, utc_now
from drake_locomotion.report.runner import run_jobs


def make_report(
    *,
    root: str | Path,
    report_dir: str | Path,
    cache_dir: str | Path,
    figures=FIGURES,
    benchmarks=BENCHMARKS,
    only: list[str] | None = None,
    scenario_files: list[str] | None = None,
    force: bool = False,
    parallel: int = 1,
    progress: bool = True,
    command: str | None = None,
    python: str = sys.executable,
) -> tuple[Path, list[dict]]:
    """Runs what `only` and `scenario_files` select (every job when both are None) unless
    cached, then writes the report from every job's record; returns report.md's path
    and the records. Raises ValueError for an unknown name in `only` or a scenario file
    no job runs."""
    t0 = time.perf_counter()
    root = Path(root).resolve()
    figures = list(figures)
    jobs = all_jobs(figures, benchmarks)
    selected = select_jobs(jobs, only) if only else None
    for scenario_file in scenario_files or ():
        hits = jobs_of_scenario_file(jobs, scenario_file, root)
        selected = hits if selected is None else selected | hits
    records = run_jobs(
        jobs,
        root=root,
        cache_dir=cache_dir,
        selected=selected,
        force=force,
        parallel=parallel,
        progress=progress,
        python=python,
    )
    meta = {
        "command": command or shlex.join(["python", "apps/report.py", *sys.argv[1:]]),
        "generated_at": utc_now(),
        "machine": machine_info(root),
        "runs": len(records),
        "cached": sum(bool(r.get("from_cache")) for r in records),
        "failed": sum(r["status"] == "failed" for r in records),
        "run_wall_time_s": time.perf_counter() - t0,
    }
    path = export_report(records, figures, Path(report_dir), Path(cache_dir), meta)
    return path, records
