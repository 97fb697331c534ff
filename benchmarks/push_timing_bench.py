"""Push recovery with and without the MPC's online timing adaptation (scenario.MpcTiming,
reactive/timing.py; issue 13's target: at 3x the paper's push, success with adaptation
higher than without, same pushes). No assertion on anything.

The cases are those of the push_levels sweep (scenarios/sweeps/push_levels.yaml: one
push starting in step 2 of a 10-step walk, 6 horizontal directions, lasting 1, 2 or 3
steps, its window on the nominal step clock so every variant gets the same push), at
the magnitudes asked for (0.9 m/s² is 3x the paper's 0.3). Each case runs three ways
on the point mass, from the same long-term plan:
  realtime   the default MPC (real-time sqp iteration), no timing adaptation
  converged  the solver the adaptation runs (converged sqp, at most 5 iterations),
             no timing adaptation: what the solver change alone does
  timing     converged sqp with mpc.timing (the step in progress and the next one
             shortened or lengthened by whole samples)
Success is the scenario's (target within 5 cm and stopped before the 10 s limit).
Per variant: successes, MPC fallbacks (failed solves), re-plans, largest deviation,
and for `timing` the steps whose stance ran shorter or longer than planned.

  PYTHONPATH=$PWD python benchmarks/push_timing_bench.py --magnitudes 0.9 --jobs 2 \\
      --json docs/push_timing/m09.json
  PYTHONPATH=$PWD python benchmarks/push_timing_bench.py --tables docs/push_timing/m09.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from drake_locomotion.cli import write_json
from drake_locomotion.diagrams.reactive_planner import nominal_step_duration
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import MpcTiming, Push, load_scenario
from drake_locomotion.simulation import run
from drake_locomotion.sweep.cases import expand_cases
from drake_locomotion.sweep.spec import load_sweep
from drake_locomotion.systems.perturbation import resolve_push

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT / "scenarios" / "sweeps" / "push_levels.yaml"
VARIANTS = ("realtime", "converged", "timing")
# Logs of the timing variant before the real-time rescue (commit 13a6e37) name it so.
LOGGED_VARIANTS = (*VARIANTS, "pre_rescue")
_PLANS: dict = {}
# The run summary's fields every row keeps.
SUMMARY_KEYS = (
    "success",
    "steps_taken",
    "max_deviation",
    "final_position_error",
    "replans",
    "mpc_failures",
    "termination",
)


def variant(scenario, name: str):
    """`scenario` with the MPC of variant `name` (see the module docstring)."""
    mpc = scenario.mpc
    if name == "converged":
        sqp = dataclasses.replace(
            mpc.solver.sqp, real_time=False, hessian="augmented", max_iterations=5
        )
        mpc = dataclasses.replace(mpc, solver=dataclasses.replace(mpc.solver, sqp=sqp))
    elif name == "timing":
        mpc = dataclasses.replace(mpc, timing=MpcTiming())
    return dataclasses.replace(scenario, mpc=mpc)


def stance_runs(result) -> list[int]:
    """Control periods each foothold the run stood on supported it, in order [-]."""
    support = np.asarray(result.support)
    runs, count, last = [], 0, None
    for s in support:
        if s >= 0 and s == last:
            count += 1
        else:
            if last is not None and last >= 0:
                runs.append(count)
            count, last = (1, s) if s >= 0 else (0, s)
    return runs


def run_case(job):
    case, name = job
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    scenario = case.load()
    key = case.scenario_file + case.scenario_name
    if key not in _PLANS:  # every case shares the walk; only its push differs
        _PLANS[key] = plan_long_term(scenario).plan
    plan = _PLANS[key]
    t0 = time.process_time()
    result = run(variant(scenario, name), plan, meshcat=None, progress=False)
    cpu = time.process_time() - t0
    n_stance = int(round(scenario.gait.segments[0].stance_duration / plan.dt))
    # The first and the last foothold stand longer than a step (start and stop).
    runs = stance_runs(result)[1:-1]
    summary = result.summary()
    return {
        "case": case.case_id,
        **{k.split(".")[-1]: v for k, v in case.parameters.items()},
        "variant": name,
        "cpu_s": cpu,
        "steps_shortened": sum(1 for n in runs if n < n_stance),
        "steps_lengthened": sum(1 for n in runs if n > n_stance),
        **{k: summary[k] for k in SUMMARY_KEYS},
    }


def _scaled_pushes(base, factor: float) -> list:
    return [
        dataclasses.replace(p, acceleration=[factor * a for a in p.acceleration])
        for p in base.simulation.pushes
    ]


def _shifted_pushes(base, plan, factor: float, offset: float, mirror: bool) -> list:
    """push_recovery's pushes scaled by `factor`, each window moved `offset` [s] later on
    the nominal clock (the same push arriving at another phase of the step), the lateral
    component's sign flipped when `mirror` (Fig. 11's +/- marks read the other way)."""
    out = []
    for p in base.simulation.pushes:
        w = resolve_push(p, plan.step_start_times(), nominal_step_duration(base.gait))
        a = factor * np.asarray(w.acceleration, dtype=float)
        if mirror:
            a[1] = -a[1]
        out.append(Push(time_window=[w.t0 + offset, w.t1 + offset], acceleration=a.tolist()))
    return out


def _run_push_recovery(job):
    label, scaled, name = job
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    key = "push_recovery"
    if key not in _PLANS:
        _PLANS[key] = plan_long_term(scaled).plan
    t0 = time.process_time()
    summary = run(variant(scaled, name), _PLANS[key], meshcat=None, progress=False).summary()
    return {
        "case": label,
        "variant": name,
        "cpu_s": time.process_time() - t0,
        **{k: summary[k] for k in SUMMARY_KEYS},
    }


def push_recovery_cases(cases: list[tuple[str, list]], jobs: int, json_path) -> int:
    """push_recovery (the paper's Sec. 5.3: 30 planned steps, pushes in steps 1-3, 10,
    20, 30, 35-36) with each case's pushes, without and with the adaptation; prints one
    line per run and the successes of each variant."""
    base = load_scenario(ROOT / "scenarios" / "push_recovery.yaml")
    print(f"load average {os.getloadavg()[0]:.2f} (2 cores, shared); {len(cases)} cases")
    work = [
        (
            label,
            dataclasses.replace(base, simulation=dataclasses.replace(base.simulation, pushes=p)),
            n,
        )
        for label, p in cases
        for n in ("realtime", "timing")
    ]
    rows = []
    with Pool(jobs) as pool:
        for r in pool.imap_unordered(_run_push_recovery, work):
            rows.append(r)
            print(
                f"{r['case']:>24} {r['variant']:>8} ok={r['success']!s:5}"
                f" steps={r['steps_taken']} dev={r['max_deviation']:.3f}"
                f" replans={r['replans']} fallbacks={r['mpc_failures']}"
                f" cpu={r['cpu_s']:.1f} ({r['termination']})",
                flush=True,
            )
    for n in ("realtime", "timing"):
        sel = [r for r in rows if r["variant"] == n]
        print(
            f"{n:>8}: {sum(bool(r['success']) for r in sel)}/{len(sel)} reached,"
            f" {sum(bool(r['success']) and r['replans'] == 0 for r in sel)}/{len(sel)}"
            f" without a re-plan, {sum(r['mpc_failures'] for r in sel)} failed MPC periods"
        )
    if json_path:
        write_json(json_path, {"load_average": os.getloadavg()[0], "runs": rows})
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--magnitudes", default="0.9,1.2,1.5", help="push magnitudes [m/s²]")
    parser.add_argument("--durations", default="0.5,1.0,1.5", help="push durations [s]")
    parser.add_argument("--directions", default="30,90,150,210,270,330", help="[deg]")
    parser.add_argument("--variants", default=",".join(VARIANTS))
    parser.add_argument("--jobs", type=int, default=1, help="worker processes")
    parser.add_argument("--json", help="write every run's figures to this JSON file")
    parser.add_argument(
        "--tables",
        help="comma-separated JSON files of earlier runs, or their printed logs (a run cut"
        " short writes no JSON): print their table, run none",
    )
    parser.add_argument(
        "--push_recovery_scales",
        help="comma-separated factors: instead of the sweep's cases, push_recovery (30"
        " steps) with all its pushes scaled by each, realtime and timing",
    )
    parser.add_argument(
        "--push_recovery_phases",
        help="a factor: push_recovery with its pushes scaled by it, every window moved"
        " 0, 0.1, ..., 0.4 s later (each push at five phases of its step), and the same"
        " with the lateral pushes' signs flipped: 10 cases, realtime and timing",
    )
    args = parser.parse_args(argv)
    if args.push_recovery_scales:
        base = load_scenario(ROOT / "scenarios" / "push_recovery.yaml")
        cases = [
            (f"scale {f:4.2f}", _scaled_pushes(base, f))
            for f in (float(v) for v in args.push_recovery_scales.split(","))
        ]
        return push_recovery_cases(cases, args.jobs, args.json)
    if args.push_recovery_phases:
        base = load_scenario(ROOT / "scenarios" / "push_recovery.yaml")
        plan = plan_long_term(base).plan
        factor = float(args.push_recovery_phases)
        cases = [
            (
                f"x{factor:g} +{offset:.1f}s{' mirrored' if mirror else ''}",
                _shifted_pushes(base, plan, factor, offset, mirror),
            )
            for mirror in (False, True)
            for offset in (0.0, 0.1, 0.2, 0.3, 0.4)
        ]
        return push_recovery_cases(cases, args.jobs, args.json)
    if args.tables:
        rows, seen = [], set()
        for r in (r for f in args.tables.split(",") for r in read_rows(Path(f))):
            # One run per case and variant: the first file that has it.
            key = (r["magnitude"], r["duration"], r["direction_deg"], r["variant"])
            if key not in seen:
                seen.add(key)
                rows.append(r)
        print_table(
            summarize(rows, [n for n in LOGGED_VARIANTS if any(r["variant"] == n for r in rows)])
        )
        return 0
    sweep, _ = load_sweep(SWEEP)
    # The sweep's axes, with the values asked for.
    values = {
        "push.magnitude": args.magnitudes,
        "push.duration": args.durations,
        "push.direction_deg": args.directions,
    }
    axes = [
        dataclasses.replace(a, values=[float(v) for v in values[a.path].split(",")])
        if a.path in values
        else a
        for a in sweep.axes
    ]
    cases = expand_cases(dataclasses.replace(sweep, axes=axes), str(SWEEP))
    names = args.variants.split(",")
    print(f"load average {os.getloadavg()[0]:.2f} (2 cores, shared); {len(cases)} cases")
    jobs = [(c, n) for c in cases for n in names]
    with Pool(args.jobs) as pool:
        rows = []
        for row in pool.imap_unordered(run_case, jobs):
            rows.append(row)
            print(
                f"{row['case']} a={row['magnitude']:.2f} T={row['duration']:.1f}"
                f" dir={row['direction_deg']:5.0f} {row['variant']:>9}"
                f" ok={row['success']!s:5} fallbacks={row['mpc_failures']:4d}"
                f" replans={row['replans']} dev={row['max_deviation']:.3f}"
                f" short/long={row['steps_shortened']}/{row['steps_lengthened']}"
                f" cpu={row['cpu_s']:.1f}",
                flush=True,
            )
    table = summarize(rows, names)
    print()
    print_table(table)
    if args.json:
        write_json(args.json, {"load_average": os.getloadavg()[0], "runs": rows, "table": table})
    return 0


LINE = re.compile(
    r"(?P<case>c\d+) a=(?P<magnitude>[\d.]+) T=(?P<duration>[\d.]+) dir=\s*(?P<direction_deg>\d+)"
    r"\s+(?P<variant>\w+) ok=(?P<success>\w+)\s+fallbacks=\s*(?P<mpc_failures>\d+)"
    r" replans=(?P<replans>\d+) dev=(?P<max_deviation>[\d.]+)"
    r" short/long=(?P<steps_shortened>\d+)/(?P<steps_lengthened>\d+) cpu=(?P<cpu_s>[\d.]+)"
)


def read_rows(path: Path) -> list[dict]:
    """The runs of a JSON file this benchmark wrote, or of the lines it printed."""
    if path.suffix == ".json":
        return json.loads(path.read_text())["runs"]
    rows = []
    for m in LINE.finditer(path.read_text()):
        r = m.groupdict()
        for k in ("magnitude", "duration", "direction_deg", "max_deviation", "cpu_s"):
            r[k] = float(r[k])
        for k in ("mpc_failures", "replans", "steps_shortened", "steps_lengthened"):
            r[k] = int(r[k])
        r["success"] = r["success"] == "True"
        rows.append(r)
    return rows


def print_table(table: list[dict]) -> None:
    print(
        f"{'magnitude':>9} {'variant':>9} {'success':>8} {'no replan':>9} {'fallbacks':>9}"
        f" {'replans':>7} {'dev med':>7} {'dev max':>7} {'short':>5} {'long':>5}"
    )
    for r in table:
        print(
            f"{r['magnitude']:9.2f} {r['variant']:>9} {r['successes']:>3}/{r['cases']:<4}"
            f" {r['without_replan']:>5}/{r['cases']:<3} {r['fallbacks']:9d}"
            f" {r['replans']:7d} {r['deviation_median']:7.3f} {r['deviation_max']:7.3f}"
            f" {r['steps_shortened']:5d} {r['steps_lengthened']:5d}"
        )


def summarize(rows: list[dict], names: list[str]) -> list[dict]:
    """Per magnitude and variant: successes of cases (and those without a re-plan),
    fallbacks and re-plans summed, the median and largest of the runs' largest
    deviations, stances shorter and longer than planned summed."""
    out = []
    for m in sorted({r["magnitude"] for r in rows}):
        for n in names:
            sel = [r for r in rows if r["magnitude"] == m and r["variant"] == n]
            if not sel:
                continue
            dev = np.array([r["max_deviation"] for r in sel], dtype=float)
            out.append(
                {
                    "magnitude": m,
                    "variant": n,
                    "cases": len(sel),
                    "successes": sum(bool(r["success"]) for r in sel),
                    # Reached without a halt and re-plan: recovered by the MPC alone.
                    "without_replan": sum(bool(r["success"]) and r["replans"] == 0 for r in sel),
                    "fallbacks": int(sum(r["mpc_failures"] for r in sel)),
                    "replans": int(sum(r["replans"] for r in sel)),
                    "deviation_median": float(np.median(dev)),
                    "deviation_max": float(np.max(dev)),
                    "steps_shortened": int(sum(r["steps_shortened"] for r in sel)),
                    "steps_lengthened": int(sum(r["steps_lengthened"] for r in sel)),
                }
            )
    return out


if __name__ == "__main__":
    raise SystemExit(main())
