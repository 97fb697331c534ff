"""Runs a robustness sweep: many variants of one scenario (push magnitude, direction
and timing, target, obstacles, terrain, solver, plant...), each a full scenario run in
closed loop as apps/simulate.py would, on a Dask cluster. Writes to the output
directory (default outputs/sweeps/<sweep>):

  results.csv               one row per case as it finishes (parameters, run summary,
                            status, error, the case's scenario); a rerun skips the
                            cases it holds (resume), --restart starts over
  success_map.png           success rate over two parameters (push direction x magnitude)
  success_vs_magnitude.png  success rate against push magnitude, per plant
  distributions.png         final position error and lateness
  timing.json               workers, cases per minute and Dask overhead of the last
                            invocation that ran cases
  summary.json              counts, rates, the magnitude at which success falls below
                            95 % per direction, timing, the worst cases with the command
                            that reruns each alone

The cluster: a LocalCluster on this machine (one single-threaded worker process per
core, on 127.0.0.1, no dashboard; --workers N to choose), or --scheduler ADDRESS for a
running one (its workers need this package installed). Exits 0 when every case has a
row, 1 when interrupted, 2 on bad input.

Examples:
  python apps/sweep.py --sweep_file scenarios/sweeps/push_point_mass.yaml
  python apps/sweep.py --sweep_file scenarios/sweeps/push_point_mass.yaml --workers 1 \\
      --max_cases 20 --output_dir outputs/sweeps/one_worker --restart
  python apps/sweep.py --sweep_file scenarios/sweeps/push_multibody.yaml --report_only
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

from drake_locomotion.cli import ArgumentParser, fail, print_table, write_json
from drake_locomotion.scenario import ScenarioError, _merge, _parse_yaml
from drake_locomotion.sweep.cases import dump_text, expand_cases, parameter_columns
from drake_locomotion.sweep.maps import sweep_summary, write_figures
from drake_locomotion.sweep.results import ResultsFile, latest_rows, read_results, results_columns
from drake_locomotion.sweep.spec import SweepError, load_sweep


def _with_base(sweep, args):
    """The sweep with --scenario_file / --scenario_name / --scenario_text applied to its
    base (the text merged over the base's own)."""
    base = sweep.base
    changes = {}
    if args.scenario_file:
        changes["scenario_file"] = args.scenario_file
        changes["scenario_name"] = args.scenario_name or ""
    elif args.scenario_name:
        changes["scenario_name"] = args.scenario_name
    if args.scenario_text:
        merged = _merge(
            _parse_yaml(base.scenario_text or "{}", "base.scenario_text") or {},
            _parse_yaml(args.scenario_text, "--scenario_text") or {},
        )
        changes["scenario_text"] = dump_text(merged)
    return dataclasses.replace(sweep, base=dataclasses.replace(base, **changes))


def main(argv=None) -> int:
    parser = ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--sweep_file", required=True, help="YAML file of named sweeps (scenarios/sweeps/)"
    )
    parser.add_argument(
        "--sweep_name",
        default=None,
        help="sweep in the file (default: the only one, or the one named after the file)",
    )
    parser.add_argument(
        "--scenario_file", default=None, help="replace the sweep's base scenario file"
    )
    parser.add_argument(
        "--scenario_name", default=None, help="replace the sweep's base scenario name"
    )
    parser.add_argument(
        "--scenario_text", default=None, help="YAML merged over the base scenario's own text"
    )
    parser.add_argument(
        "--summary_json", default=None, help="also write the summary to this JSON file"
    )
    parser.add_argument(
        "--output_dir", default=None, help="where results go (default outputs/sweeps/<sweep>)"
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        help="address of a running Dask scheduler (default: a LocalCluster)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="LocalCluster worker processes (default: the number of cores)",
    )
    parser.add_argument(
        "--max_cases", type=int, default=None, help="run only the first N cases of the sweep"
    )
    parser.add_argument(
        "--restart", action="store_true", help="discard the results file and run every case"
    )
    parser.add_argument(
        "--retry_errors",
        action="store_true",
        help="also rerun the cases that raised, timed out or lost their worker",
    )
    parser.add_argument(
        "--report_only",
        action="store_true",
        help="run nothing: figures and summary from the results file",
    )
    parser.add_argument(
        "--compare",
        action="append",
        default=[],
        metavar="RESULTS_CSV",
        help="another sweep's results.csv to draw in success_vs_magnitude.png (per plant);"
        " repeatable",
    )
    parser.add_argument(
        "--worst", type=int, default=5, help="worst cases to print with their rerun commands"
    )
    parser.add_argument("--no_progress", action="store_true", help="no progress bar on stderr")
    args = parser.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        fail(f"--workers: must be >= 1, got {args.workers}")
    if args.max_cases is not None and args.max_cases < 1:
        fail(f"--max_cases: must be >= 1, got {args.max_cases}")
    if args.scheduler and args.workers:
        fail("--workers: a running scheduler (--scheduler) has its own workers")
    try:
        sweep, name = load_sweep(args.sweep_file, args.sweep_name)
        sweep = _with_base(sweep, args)
        cases = expand_cases(sweep, f"{args.sweep_file}: {name}")
    except (SweepError, ScenarioError) as e:
        fail(str(e))
    if args.max_cases:
        cases = cases[: args.max_cases]
    out = Path(args.output_dir) if args.output_dir else Path("outputs") / "sweeps" / name
    columns = results_columns(parameter_columns(sweep))
    try:
        results = ResultsFile(
            out / "results.csv", columns, restart=args.restart, writable=not args.report_only
        )
    except SweepError as e:
        fail(str(e))
    done = results.finished_keys(retry_unfinished=args.retry_errors)
    todo = [c for c in cases if c.key not in done]
    print(
        f"sweep {name}: {len(cases)} cases, {len(cases) - len(todo)} with results, {len(todo)}"
        " to run"
    )

    timing = None
    interrupted = False
    if todo and not args.report_only:
        from drake_locomotion.sweep.runner import close_client, open_client, run_sweep

        t0 = time.perf_counter()
        client = open_client(args.scheduler, args.workers)
        cluster_start = time.perf_counter() - t0
        try:
            run = run_sweep(
                cases=todo,
                results=results,
                client=client,
                timeout=sweep.case_timeout,
                progress=not args.no_progress,
            )
        except KeyboardInterrupt:
            interrupted = True
            run = None
        finally:
            close_client(client)
        if run is not None and run.rows:
            case_times = [r["wall_time_s"] for r in run.rows if isinstance(r["wall_time_s"], float)]
            mean_case = sum(case_times) / max(len(case_times), 1)
            per_case = run.wall_time_s * run.workers / len(run.rows)
            timing = {
                "workers": run.workers,
                "cluster_start_s": cluster_start,
                "cases_run": len(run.rows),
                "sweep_wall_s": run.wall_time_s,
                "cases_per_minute": 60.0 * len(run.rows) / run.wall_time_s,
                "case_wall_mean_s": mean_case,
                # Worker time per case beyond the case's own (scheduling, transfers,
                # idle workers at the end), and its fraction of a case's time.
                "dask_overhead_per_case_s": per_case - mean_case,
                "dask_overhead_fraction": (per_case - mean_case) / mean_case if mean_case else None,
                "plans_from_cache": sum(1 for r in run.rows if r["plan_cached"] is True),
            }

    timing_path = out / "timing.json"
    if timing:
        write_json(timing_path, timing)
    elif timing_path.is_file():
        # The last invocation that ran cases.
        timing = json.loads(timing_path.read_text())
    rows = latest_rows(results.rows(), cases)
    written = {"results": results.path}
    summary = sweep_summary(rows, cases, timing)
    summary = {"sweep": name, "sweep_file": args.sweep_file, **summary}
    other_rows = []
    for path in args.compare:
        try:
            other_rows += read_results(path)
        except SweepError as e:
            fail(str(e))
    written.update(write_figures(rows, parameter_columns(sweep), out, name, other_rows))
    written["summary"] = write_json(out / "summary.json", summary)
    if args.summary_json:
        write_json(args.summary_json, summary)
        written["summary copy"] = Path(args.summary_json)
    table = [
        ("cases", summary["cases"]),
        ("cases with results", summary["cases_with_results"]),
        ("successes", summary["successes"]),
        ("success rate", summary["success_rate"] if summary["success_rate"] is not None else "-"),
        *((f"status {k}", v) for k, v in summary["statuses"].items()),
    ]
    for direction, limit in summary.get("magnitude_limits_by_direction", {}).items():
        falls = limit["falls_below_at"]
        table.append(
            (f"dir {direction} deg: < 95 % at", "never" if falls is None else f"{falls:g} m/s²")
        )
    if timing:
        table += [
            ("workers", timing["workers"]),
            ("cases per minute", timing["cases_per_minute"]),
            ("dask overhead / case", f"{timing['dask_overhead_fraction']:.1%}"),
        ]
    print_table(f"sweep {name}", table)
    worst = [w for w in summary["worst_cases"][: args.worst] if not w["success"]]
    if worst:
        print(f"worst cases ({len(worst)}):")
        for w in worst:
            why = w["error"] or w["termination"]
            print(f"  {w['case']} {w['status']} {w['parameters']} {why}")
            print(f"    {w['rerun']}")
    for what, path in written.items():
        print(f"wrote {what}: {path}")
    if interrupted:
        print("interrupted: rerun the same command to finish the sweep", file=sys.stderr)
        return 1
    missing = len(cases) - len(rows)
    return 0 if missing == 0 or args.report_only else 1


if __name__ == "__main__":
    raise SystemExit(main())
