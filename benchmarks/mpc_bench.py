"""Times the MPC (paper Sec. 4) per solve over whole closed-loop runs, per MPC solver.

For each (scenario, MPC solver configuration) the long-term plan is solved once with the
scenario's solver, then the point-mass closed loop (vector field + MPC, the scenario's
pushes) runs to the end, and every MPC solve is timed, in wall time (as the run reports
it) and in CPU time of this process (`time.process_time`, less sensitive to other load
on the machine): median, p95, p99 and max, the number of solves and failures, QPs per
solve, and whether the run reached its target. The targets of issue 9 are printed beside
the figures (median <= 5 ms, p99 <= 10 ms, 0 failures, >= 5x real time on the point
mass), never asserted.

Examples:
  python benchmarks/mpc_bench.py
  python benchmarks/mpc_bench.py --configs default,converged --scenarios walk_flat
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
import yaml

from drake_locomotion.cli import write_json
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.report.machine import machine_info, utc_now
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]

# MPC solver configurations by name: the mpc.solver section they set.
CONFIGS = {
    # The scenario's own mpc.solver (the package default unless the file sets one).
    "default": None,
    # Real-time iteration: up to 3 SQP steps per period, stopping at the first iterate
    # whose applied sample's rows hold within real_time_tolerance (the rest of the
    # horizon within real_time_horizon_tolerance); the iterate carried over.
    "rti": {
        "name": "sqp",
        "sqp": {"max_iterations": 3, "real_time": True, "hessian": "projected"},
    },
    # The converged mode: up to 5 SQP iterations, exact (augmented) Hessian.
    "converged": {
        "name": "sqp",
        "sqp": {"max_iterations": 5, "tolerance": 1e-4, "real_time": False, "hessian": "augmented"},
    },
    # One or two real-time iterations exactly.
    "rti1": {
        "name": "sqp",
        "sqp": {"max_iterations": 1, "real_time": True, "hessian": "projected"},
    },
    "rti2": {
        "name": "sqp",
        "sqp": {"max_iterations": 2, "real_time": True, "hessian": "projected"},
    },
    # The converged mode on Clarabel instead of PIQP.
    "converged_clarabel": {
        "name": "sqp",
        "sqp": {
            "max_iterations": 5,
            "tolerance": 1e-4,
            "real_time": False,
            "hessian": "augmented",
            "qp_solver": "clarabel",
        },
    },
    "snopt": {"name": "snopt", "options": {}},
    "ipopt": {"name": "ipopt", "options": {"tol": 1e-4, "acceptable_tol": 1e-3}},
}

# Targets (issue 9), printed beside the figures.
TARGETS = {"median_ms": 5.0, "p99_ms": 10.0, "failures": 0, "realtime_factor": 5.0}


def bench(scenario_file: str, config_name: str, scenario_text: str = "{}") -> dict:
    """One run; `scenario_text` (YAML) is merged over the scenario, the config over it."""
    config = CONFIGS[config_name]
    fields = yaml.safe_load(scenario_text) or {}
    if config is not None:
        fields.setdefault("mpc", {})["solver"] = config
    text = json.dumps(fields)
    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    t0 = time.perf_counter()
    mpc = Mpc(scenario, plan)  # builds every horizon structure of the plan
    prebuild = time.perf_counter() - t0
    structures = len(mpc._cache)
    cpu, qps = _instrument(mpc)
    t0, c0 = time.perf_counter(), time.process_time()
    result = run(scenario, plan, mpc=mpc, progress=False)
    wall = time.perf_counter() - t0
    cpu_run = time.process_time() - c0
    # The timing wrapper refers to the Mpc through its bound method: a reference cycle,
    # which left each scenario's Mpc (110-314 programs) to a later full garbage
    # collection, 0.2-0.7 s of freeing inside whatever ran then (a later scenario's
    # timed solve). Without the wrapper the Mpc is freed when this function returns.
    vars(mpc).pop("solve", None)
    times = np.asarray(result.solve_times, dtype=float)
    cpu = np.asarray(cpu, dtype=float)

    def pct(values, q):
        return 1e3 * float(np.percentile(values, q)) if values.size else float("nan")

    return {
        "scenario": scenario_file,
        "config": config_name,
        "solves": int(times.size),
        "structures": structures,
        "prebuild_s": prebuild,
        "median_ms": pct(times, 50),
        "p95_ms": pct(times, 95),
        "p99_ms": pct(times, 99),
        "max_ms": 1e3 * float(times.max(initial=0.0)),
        "cpu_median_ms": pct(cpu, 50),
        "cpu_p99_ms": pct(cpu, 99),
        "cpu_max_ms": 1e3 * float(cpu.max(initial=0.0)),
        "qps_per_solve": float(np.mean(qps)) if qps else float("nan"),
        "failures": result.mpc_failures,
        "success": result.success,
        "final_error_m": result.final_position_error,
        "realtime_factor": result.realtime_factor,
        # Simulated time over this process's CPU time of the whole run [-].
        "cpu_realtime_factor": float(result.times[-1]) / cpu_run if cpu_run > 0 else float("nan"),
        "wall_s": wall,
    }


def _instrument(mpc: Mpc):
    """Wraps `mpc.solve` to record each solve's CPU time [s] and, for sqp, its QPs."""
    cpu, qps = [], []
    inner = mpc.solve

    def timed(*args, **kwargs):
        t0 = time.process_time()
        state, solution = inner(*args, **kwargs)
        cpu.append(time.process_time() - t0)
        return state, solution

    mpc.solve = timed
    if mpc.solver.name == "sqp":
        from drake_locomotion.planning import sqp

        # QPs solved (second-order corrections and retries included), per MPC solve.
        count = {"n": 0}
        real_qp = sqp.SqpSolver._qp

        def counted(self, *args, **kwargs):
            count["n"] += 1
            return real_qp(self, *args, **kwargs)

        def timed_counted(*args, **kwargs):
            count["n"] = 0
            sqp.SqpSolver._qp = counted
            try:
                return timed(*args, **kwargs)
            finally:
                sqp.SqpSolver._qp = real_qp
                qps.append(count["n"])

        mpc.solve = timed_counted
    return cpu, qps


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--configs",
        default="default,converged,rti",
        help=f"comma-separated, from {', '.join(CONFIGS)}",
    )
    parser.add_argument(
        "--scenarios",
        default="push_recovery,online_obstacle,big_push,walk_flat",
        help="comma-separated scenario file stems",
    )
    parser.add_argument(
        "--scenario_text",
        default="{}",
        help="YAML merged over every scenario, e.g. '{obstacle_avoidance: {torso: true}}'",
    )
    parser.add_argument("--json", default=None, help="write the results to this JSON file")
    args = parser.parse_args(argv)
    for config in args.configs.split(","):
        if config not in CONFIGS:
            parser.error(f"unknown config '{config}' (known: {', '.join(CONFIGS)})")
    # The figures depend on the CPU (round 10's Xeon ran 20-90 % faster than round 11's
    # EPYC on the same code): the table says where and when it was measured.
    machine = machine_info(ROOT)
    machine["start"], machine["load_start"] = utc_now(), os.getloadavg()[0]
    rows = []
    for scenario_file in args.scenarios.split(","):
        for config in args.configs.split(","):
            row = bench(scenario_file, config, args.scenario_text)
            rows.append(row)
            print(
                f"{scenario_file} / {config}: median {row['median_ms']:.1f} ms wall,"
                f" {row['cpu_median_ms']:.1f} ms CPU over {row['solves']} solves",
                flush=True,
            )
    machine["end"], machine["load_end"] = utc_now(), os.getloadavg()[0]
    print_table(rows)
    print(
        f"machine: {machine['cpu']} ({machine['simd']}), {machine['cores']} cores,"
        f" commit {machine['git_commit']};"
        f" {machine['start']} (load {machine['load_start']:.1f}) to {machine['end']}"
        f" (load {machine['load_end']:.1f})"
    )
    if args.json:
        write_json(args.json, {"rows": rows, "targets": TARGETS, "machine": machine})
    return 0


def print_table(rows) -> None:
    """The rows, each figure with a target followed by `ok` or `MISSED`."""
    keys = [
        "scenario",
        "config",
        "solves",
        "qps_per_solve",
        "median_ms",
        "p95_ms",
        "p99_ms",
        "max_ms",
        "cpu_median_ms",
        "cpu_p99_ms",
        "failures",
        "success",
        "final_error_m",
        "realtime_factor",
        "cpu_realtime_factor",
        "structures",
        "prebuild_s",
    ]
    target_of = {
        "median_ms": "median_ms",
        "cpu_median_ms": "median_ms",
        "p99_ms": "p99_ms",
        "cpu_p99_ms": "p99_ms",
        "failures": "failures",
        "realtime_factor": "realtime_factor",
        "cpu_realtime_factor": "realtime_factor",
    }

    def cell(r, k):
        text = _fmt(r[k])
        if k in target_of:
            limit = TARGETS[target_of[k]]
            met = r[k] >= limit if k.endswith("realtime_factor") else r[k] <= limit
            text += " ok" if met else " MISSED"
        return text

    def head(k):
        if k not in target_of:
            return k
        sign = ">=" if k.endswith("realtime_factor") else "<="
        return f"{k}({sign}{_fmt(TARGETS[target_of[k]])})"

    widths = [max(len(head(k)), *(len(cell(r, k)) for r in rows)) for k in keys]
    print("  ".join(head(k).ljust(w) for k, w in zip(keys, widths)))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(cell(r, k).ljust(w) for k, w in zip(keys, widths)))
    print(
        "targets (issue 9): per solve median <= 5 ms, p99 <= 10 ms, 0 MPC failures,"
        " point-mass loop >= 5x real time; cpu_* are this process's CPU time."
        " Structures are built before the run (prebuild_s) and again at each re-plan,"
        " inside the run."
    )


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


if __name__ == "__main__":
    raise SystemExit(main())
