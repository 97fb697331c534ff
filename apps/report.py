"""Regenerates the report of the paper's figures (`make paper`): runs every figure's
long-term plan and closed loops (point mass, and full physics where it runs) through
apps/plan.py and apps/simulate.py, and the solver and MPC benchmarks, each as a
subprocess whose --summary_json is all the report reads; then writes docs/report/:
report.md (paper | here | command, the timing tables, the machines), figures/*.png and
summaries/*.json.

Runs are cached by content (scenario file, name and override, the package's and the
models' sources, the script): a second run with nothing changed reads them all from
the cache. A failed run is reported as failed with its reason (and listed on stderr).
Exits 0 once the report is written (with --strict: 1 when some run failed), 2 on bad
arguments.

Examples:
  python apps/report.py                      # everything, cached where unchanged
  python apps/report.py --only walk_flat     # refresh one figure (all its runs)
  python apps/report.py --only walk_flat.plan --force   # rerun one run regardless
  python apps/report.py --only bench --jobs 2
  python apps/report.py --scenario_file scenarios/jump_slope.yaml   # its figures' runs
  python apps/report.py --summary_json report.json   # what ran, from the cache or failed
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drake_locomotion.cli import ArgumentParser, write_json
from drake_locomotion.report.make import make_report

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    parser = ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--only",
        action="append",
        default=None,
        metavar="NAME",
        help="run only this figure (e.g. walk_flat), run (walk_flat.loop) or 'bench';"
        " repeatable; the others are read from the cache",
    )
    parser.add_argument(
        "--scenario_file",
        action="append",
        default=None,
        metavar="PATH",
        help="run only the runs of the figures built from this scenario file; repeatable,"
        " adds to --only",
    )
    parser.add_argument(
        "--summary_json",
        default=None,
        metavar="PATH",
        help="also write what ran as JSON: the report's path and per run its status,"
        " reason and whether it came from the cache",
    )
    parser.add_argument(
        "--force", action="store_true", help="rerun the selected runs even when cached"
    )
    parser.add_argument(
        "--jobs", type=int, default=1, help="runs in parallel (default: %(default)s)"
    )
    parser.add_argument(
        "--report_dir",
        default=str(ROOT / "docs" / "report"),
        help="where the report goes (default: docs/report)",
    )
    parser.add_argument(
        "--cache_dir",
        default=str(ROOT / "outputs" / "report_cache"),
        help="the run cache (default: outputs/report_cache)",
    )
    parser.add_argument("--no_progress", action="store_true", help="no progress bar on stderr")
    parser.add_argument("--strict", action="store_true", help="exit 1 when some run failed")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        print(f"error: --jobs: must be at least 1, got {args.jobs}", file=sys.stderr)
        return 2
    try:
        path, records = make_report(
            root=ROOT,
            report_dir=args.report_dir,
            cache_dir=args.cache_dir,
            only=args.only,
            scenario_files=args.scenario_file,
            force=args.force,
            parallel=args.jobs,
            progress=not args.no_progress,
        )
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    failed = [r for r in records if r["status"] == "failed"]
    for record in failed:
        print(f"failed: {record['job']}: {record['reason']}", file=sys.stderr)
    if args.summary_json:
        summary = {
            "report": str(path),
            "runs": len(records),
            "failed": len(failed),
            "cached": sum(bool(r.get("from_cache")) for r in records),
            "records": [
                {
                    "job": r["job"],
                    "status": r["status"],
                    "reason": r.get("reason"),
                    "from_cache": bool(r.get("from_cache")),
                }
                for r in records
            ],
        }
        write_json(args.summary_json, summary)
        print(f"wrote summary: {args.summary_json}")
    print(f"wrote report: {path} ({len(records)} runs, {len(failed)} failed)")
    return 1 if failed and args.strict else 0


if __name__ == "__main__":
    raise SystemExit(main())
