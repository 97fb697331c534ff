"""Every scenario of scenarios/ under full physics (`simulation: {plant: multibody}`):
the reactive loop of apps/simulate.py (`simulation.run`), one run per case, and a table
of what each did: reached, fell, final error, largest roll/pitch, torque ratio,
real-time factor, and for the jumps the flight figures (`flight_figures`).

Cases: each scenario file's scenario (biped_walk left out: a quadruped has no biped
gait), and push_recovery with the paper's push schedule at 2x and 3x its magnitude
(push_recovery_2x, push_recovery_3x). Real-time factor = simulated time / wall time of
the simulation (other processes on the machine lower it; nothing is asserted).

Examples:
  python benchmarks/multibody_scenarios.py --jobs 2 --json outputs/multibody_scenarios.json
  python benchmarks/multibody_scenarios.py --cases jump_slope,step_transition
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from drake_locomotion.cli import write_json
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]
SKIPPED = ("biped_walk", "examples")
# Push magnitudes beyond the paper's, applied to push_recovery's schedule [-].
PUSH_SCALES = (2.0, 3.0)


def case_names() -> list[str]:
    """Every case: each scenario file's stem (but SKIPPED) and the scaled pushes."""
    stems = sorted(p.stem for p in (ROOT / "scenarios").glob("*.yaml") if p.stem not in SKIPPED)
    return stems + [f"push_recovery_{s:g}x" for s in PUSH_SCALES]


def case_scenario(name: str, text: str = "{}"):
    """The scenario of case `name` under multibody (`text` merged over it)."""
    stem, scale = name, 1.0
    if name.startswith("push_recovery_") and name.endswith("x"):
        stem, scale = "push_recovery", float(name[len("push_recovery_") : -1])
    scenario = load_scenario(ROOT / "scenarios" / f"{stem}.yaml", scenario_text=text)
    sim = dataclasses.replace(scenario.simulation, plant="multibody")
    if scale != 1.0:
        pushes = [
            dataclasses.replace(p, acceleration=[scale * a for a in p.acceleration])
            for p in sim.pushes
        ]
        sim = dataclasses.replace(sim, pushes=pushes)
    return dataclasses.replace(scenario, simulation=sim)


def run_case(name: str, text: str = "{}") -> dict:
    """One case: plans long-term, runs the multibody loop, returns its figures."""
    scenario = case_scenario(name, text)
    long_term = plan_long_term(scenario, name=name)
    if not long_term.success:
        return {"case": name, "error": "long-term plan failed"}
    cpu = time.process_time()
    result = run(scenario, long_term.plan, progress=False)
    cpu = time.process_time() - cpu
    row = {"case": name, **result.summary()}
    row.update(
        termination=result.termination,
        sim_time_s=result.sim_time_s,
        wall_time_s=result.wall_time_s,
        cpu_time_s=cpu,
        realtime_factor_cpu=result.sim_time_s / max(cpu, 1e-9),
        max_torque_joint=result.max_torque_joint,
        min_torso_height=result.min_torso_height,
        min_foot_obstacle_gap=result.min_foot_obstacle_gap,
        target_tolerance=result.target_tolerance,
    )
    flights = getattr(result, "flights", None)
    if flights:
        row["flights"] = flights
    return row


def _fmt(value, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def markdown_table(rows: list[dict]) -> str:
    """The README table of the cases' figures."""
    lines = [
        "| scenario | reached | fell | final error [cm] | max roll/pitch [deg] | "
        "torque ratio | RTF (CPU) | end |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['case']} | - | - | - | - | - | - | {r['error']} |")
            continue
        lines.append(
            f"| {r['case']} | {'yes' if r['success'] else 'no'} | "
            f"{'yes' if r['fell'] else 'no'} | {100 * r['final_position_error']:.1f} | "
            f"{r['max_roll_pitch_deg']:.1f} | {r['max_torque_ratio']:.2f} | "
            f"{_fmt(r.get('realtime_factor_cpu'), '.2f')} | {r['termination']} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--cases", default="", help="comma-separated (default: every case)")
    parser.add_argument("--jobs", type=int, default=1, help="cases run at once")
    parser.add_argument("--json", default=None, help="write the rows to this JSON file")
    parser.add_argument("--scenario_text", default="{}", help="YAML merged over every case")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.cases.split(",") if n.strip()] or case_names()
    unknown = sorted(set(names) - set(case_names()))
    if unknown or args.jobs < 1:
        parser.error(f"unknown cases {unknown}" if unknown else "--jobs must be >= 1")
    print(f"load {os.getloadavg()[0]:.2f}, {len(names)} cases, {args.jobs} at once")
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(run_case, names, [args.scenario_text] * len(names)))
    print(markdown_table(rows))
    for r in rows:
        for k, f in enumerate(r.get("flights", [])):
            print(f"  {r['case']} flight {k}: {f}")
    if args.json:
        path = write_json(
            args.json,
            {
                "machine": platform.platform(),
                "load_average": list(os.getloadavg()),
                "rows": [{k: _jsonable(v) for k, v in r.items()} for r in rows],
            },
        )
        print(f"wrote {path}")
    return 0


def _jsonable(v):
    if isinstance(v, np.generic):
        return v.item()
    return v


if __name__ == "__main__":
    raise SystemExit(main())
