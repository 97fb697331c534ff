"""Times the MPC (paper Sec. 4) per solve over whole closed-loop runs, per MPC solver.

For each (scenario, MPC solver configuration) the long-term plan is solved once with the
scenario's solver, then the point-mass closed loop (vector field + MPC, the scenario's
pushes) runs to the end, and every MPC solve's wall time is collected: median, p95, p99
and max, the number of solves and failures, and whether the run reached its target.
The targets (median < 5 ms, p99 < 20 ms) are printed beside the figures, never asserted.

Examples:
  python benchmarks/mpc_bench.py
  python benchmarks/mpc_bench.py --configs sqp,rti2,snopt --scenarios walk_flat
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from drake_locomotion.cli import write_json
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]

# MPC solver configurations by name: the mpc.solver section they set.
CONFIGS = {
    # The scenario default: up to 5 SQP iterations (converged mode) on PIQP.
    "sqp": {"name": "sqp", "sqp": {"max_iterations": 5, "tolerance": 1e-4}},
    # Real-time iteration: one or two SQP iterations per period, the iterate applied
    # when every row holds within real_time_tolerance.
    "rti1": {
        "name": "sqp",
        "sqp": {"max_iterations": 1, "real_time": True, "hessian": "projected"},
    },
    "rti2": {
        "name": "sqp",
        "sqp": {"max_iterations": 2, "real_time": True, "hessian": "projected"},
    },
    # The converged mode with the convex-by-construction Hessian.
    "sqp_projected": {
        "name": "sqp",
        "sqp": {"max_iterations": 5, "tolerance": 1e-4, "hessian": "projected"},
    },
    # The converged mode on Clarabel instead of PIQP.
    "sqp_clarabel": {
        "name": "sqp",
        "sqp": {"max_iterations": 5, "tolerance": 1e-4, "qp_solver": "clarabel"},
    },
    "snopt": {"name": "snopt", "options": {}},
    "ipopt": {"name": "ipopt", "options": {"tol": 1e-4, "acceptable_tol": 1e-3}},
}


def bench(scenario_file: str, config_name: str) -> dict:
    config = CONFIGS[config_name]
    text = json.dumps({"mpc": {"solver": config}})
    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    t0 = time.perf_counter()
    mpc = Mpc(scenario, plan)  # builds every horizon structure of the plan
    prebuild = time.perf_counter() - t0
    structures = len(mpc._cache)
    t0 = time.perf_counter()
    result = run(scenario, plan, mpc=mpc, progress=False)
    wall = time.perf_counter() - t0
    times = np.asarray(result.solve_times, dtype=float)
    pct = (lambda q: float(np.percentile(times, q))) if times.size else (lambda q: float("nan"))
    return {
        "scenario": scenario_file,
        "config": config_name,
        "solves": int(times.size),
        "structures": structures,
        "prebuild_s": prebuild,
        "median_ms": 1e3 * pct(50),
        "p95_ms": 1e3 * pct(95),
        "p99_ms": 1e3 * pct(99),
        "max_ms": 1e3 * float(times.max(initial=0.0)),
        "failures": result.mpc_failures,
        "success": result.success,
        "final_error_m": result.final_position_error,
        "realtime_factor": result.realtime_factor,
        "wall_s": wall,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--configs",
        default="sqp,rti1,rti2,snopt,ipopt",
        help=f"comma-separated, from {', '.join(CONFIGS)}",
    )
    parser.add_argument(
        "--scenarios", default="walk_flat,push_recovery", help="comma-separated scenario file stems"
    )
    parser.add_argument("--json", default=None, help="write the results to this JSON file")
    args = parser.parse_args(argv)
    rows = []
    for scenario_file in args.scenarios.split(","):
        for config in args.configs.split(","):
            if config not in CONFIGS:
                parser.error(f"unknown config '{config}' (known: {', '.join(CONFIGS)})")
            row = bench(scenario_file, config)
            rows.append(row)
            print(
                f"{scenario_file} / {config}: median {row['median_ms']:.1f} ms"
                f" over {row['solves']} solves",
                flush=True,
            )
    keys = [
        "scenario",
        "config",
        "solves",
        "median_ms",
        "p95_ms",
        "p99_ms",
        "max_ms",
        "failures",
        "success",
        "final_error_m",
        "realtime_factor",
        "structures",
        "prebuild_s",
    ]
    widths = [max(len(k), *(len(_fmt(r[k])) for r in rows)) for k in keys]
    print("  ".join(k.ljust(w) for k, w in zip(keys, widths)))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(_fmt(r[k]).ljust(w) for k, w in zip(keys, widths)))
    print(
        "targets: median <= 5 ms, p99 <= 10 ms per solve; the structures are built before the"
        " run (prebuild_s) and again at each re-plan, inside the run"
    )
    if args.json:
        write_json(args.json, {"rows": rows})
    return 0


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


if __name__ == "__main__":
    raise SystemExit(main())
