"""Checks a sweep's results against running its cases one by one, and times both.

Runs the first --cases cases of a sweep alone, in this process and without Dask (each
its own long-term plan and closed loop, as apps/simulate.py would), compares each run's
summary with the sweep's row in results.csv (bit for bit, timing figures left out) and
prints the time per case. Nothing is asserted on time.

  python benchmarks/sweep_bench.py --sweep_file scenarios/sweeps/push_point_mass.yaml \\
      --results outputs/sweeps/push_point_mass/results.csv --cases 8
"""

from __future__ import annotations

import argparse
import json
import os
import time

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.sweep.cases import expand_cases
from drake_locomotion.sweep.results import read_results
from drake_locomotion.sweep.runner import deterministic_summary, run_case
from drake_locomotion.sweep.spec import load_sweep


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--sweep_file", required=True)
    parser.add_argument("--sweep_name", default=None)
    parser.add_argument("--results", required=True, help="the sweep's results.csv")
    parser.add_argument(
        "--cases", type=int, default=8, help="how many cases (those with a row, in sweep order)"
    )
    parser.add_argument("--stride", type=int, default=1, help="take every STRIDE-th case")
    parser.add_argument("--json", default=None, help="write the figures to this JSON file")
    args = parser.parse_args(argv)
    sweep, _ = load_sweep(args.sweep_file, args.sweep_name)
    rows = {r["key"]: r for r in read_results(args.results)}
    cases = [
        c
        for c in expand_cases(sweep)[:: args.stride]
        if c.key in rows and rows[c.key]["status"] == "ok"
    ]
    cases = cases[: args.cases]
    equal, times = 0, []
    for case in cases:
        start = time.perf_counter()
        scenario = case.load()
        alone = run_case(scenario, plan_long_term(scenario).plan)["summary"]
        times.append(time.perf_counter() - start)
        same = deterministic_summary(
            json.loads(rows[case.key]["summary_json"])
        ) == deterministic_summary(alone)
        equal += same
        print(
            f"{case.case_id} {'equal' if same else 'DIFFERENT'} {times[-1]:.1f} s "
            f" {case.parameters}"
        )
    figures = {
        "cases": len(cases),
        "equal_summaries": equal,
        "serial_seconds_per_case": sum(times) / max(len(times), 1),
        "load_average_1min": os.getloadavg()[0],
    }
    print(json.dumps(figures, indent=2))
    if args.json:
        from drake_locomotion.cli import write_json

        write_json(args.json, figures)
    return 0 if equal == len(cases) else 1


if __name__ == "__main__":
    raise SystemExit(main())
