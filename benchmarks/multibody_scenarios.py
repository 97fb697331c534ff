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
  python benchmarks/multibody_scenarios.py --cases jump_slope,step_transition --jobs 2 \
      --json docs/multibody/scenarios.json --update
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from drake_locomotion.cli import write_json
from drake_locomotion.gait import aerial_spans
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run
from drake_locomotion.systems.controller_gains import ControllerGains
from drake_locomotion.terrain import TerrainModel

ROOT = Path(__file__).resolve().parents[1]
SKIPPED = ("biped_walk", "examples")
# Push magnitudes beyond the paper's, applied to push_recovery's schedule [-].
PUSH_SCALES = (2.0, 3.0)


def case_names() -> list[str]:
    """Every case: each scenario file's stem (but SKIPPED) and the scaled pushes, each
    once (scenarios/push_recovery_3x.yaml's stem is the 3x case: `case_scenario` scales
    push_recovery for it)."""
    stems = sorted(p.stem for p in (ROOT / "scenarios").glob("*.yaml") if p.stem not in SKIPPED)
    return stems + [n for n in (f"push_recovery_{s:g}x" for s in PUSH_SCALES) if n not in stems]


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


def planned_flights(plan, terrain) -> list[dict]:
    """The flights of a plan: take-off and touchdown times [s], the take-off velocity
    (the CoM velocity at the first aerial knot) [m/s] and the CoM's apex above the
    terrain beneath it (ballistic, between the knots) [m]."""
    out = []
    for k, k1 in aerial_spans(plan.step_of_sample):
        v0 = np.asarray(plan.com_velocity[k], dtype=float)
        c0 = np.asarray(plan.com_position[k], dtype=float)
        ts = np.linspace(0.0, plan.times[k1] - plan.times[k], 61)
        path = c0[None, :] + ts[:, None] * v0[None, :]
        path[:, 2] -= 0.5 * 9.81 * ts**2
        apex = max(float(z - terrain.height(x, y)) for x, y, z in path)
        out.append(
            {
                "takeoff_time_s": float(plan.times[k]),
                "touchdown_time_s": float(plan.times[k1]),
                "takeoff_velocity": v0.tolist(),
                "apex_height_m": apex,
            }
        )
    return out


def run_case(name: str, text: str = "{}", force_every: int | None = None) -> dict:
    """One case: plans long-term, runs the multibody loop, returns its figures.
    `force_every`: the controller's `ControllerGains.force_every` (the built-in robot's
    gains otherwise), None for the default gains."""
    scenario = case_scenario(name, text)
    long_term = plan_long_term(scenario, name=name)
    if not long_term.success:
        return {"case": name, "error": "long-term plan failed"}
    gains = None if force_every is None else ControllerGains(force_every=force_every)
    cpu = time.process_time()
    result = run(scenario, long_term.plan, progress=False, gains=gains)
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
        min_body_obstacle_gap=result.min_body_obstacle_gap,
        min_body_obstacle_gap_body=result.min_body_obstacle_gap_body,
        target_tolerance=result.target_tolerance,
    )
    planned = planned_flights(long_term.plan, TerrainModel(scenario.terrain))
    if planned or result.flights:
        row["flights"] = result.flights
        row["planned_flights"] = planned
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


def flight_table(row: dict) -> str:
    """Per planned flight: take-off vertical velocity and apex height, planned and
    measured (the measured flight nearest in take-off time), and whether the robot was
    airborne (all four feet off the ground)."""
    lines = [
        f"{row['case']}: flights, planned vs measured",
        "| flight | take-off [s] plan / run | v_z take-off [m/s] plan / run | "
        "v_x plan / run | apex above terrain [m] plan / run | airborne [s] |",
        "|---|---|---|---|---|---|",
    ]
    measured = list(row.get("flights", []))
    for i, p in enumerate(row["planned_flights"]):
        m = min(
            measured, key=lambda f: abs(f["takeoff_time_s"] - p["takeoff_time_s"]), default=None
        )
        if m is not None and abs(m["takeoff_time_s"] - p["takeoff_time_s"]) > 0.2:
            m = None
        run_t = "-" if m is None else f"{m['takeoff_time_s']:.3f}"
        run_vz = "-" if m is None else f"{m['takeoff_velocity'][2]:.2f}"
        run_vx = "-" if m is None else f"{m['takeoff_velocity'][0]:.2f}"
        run_apex = "-" if m is None else f"{m['apex_height_m']:.3f}"
        air = "no" if m is None else f"{m['touchdown_time_s'] - m['takeoff_time_s']:.3f}"
        lines.append(
            f"| {i} | {p['takeoff_time_s']:.3f} / {run_t} | {p['takeoff_velocity'][2]:.2f} / "
            f"{run_vz} | {p['takeoff_velocity'][0]:.2f} / {run_vx} | "
            f"{p['apex_height_m']:.3f} / {run_apex} | {air} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--cases", default="", help="comma-separated (default: every case)")
    parser.add_argument("--jobs", type=int, default=1, help="cases run at once")
    parser.add_argument("--json", default=None, help="write the rows to this JSON file")
    parser.add_argument(
        "--update",
        action="store_true",
        help="with --json: replace only these cases' rows of the file's (others kept)",
    )
    parser.add_argument("--scenario_text", default="{}", help="YAML merged over every case")
    parser.add_argument(
        "--force_every",
        type=int,
        default=None,
        help="the controller decides every N ticks (ControllerGains.force_every, the"
        " built-in robot's gains; default: each robot's own gains)",
    )
    args = parser.parse_args(argv)
    if args.force_every is not None and args.force_every < 1:
        parser.error("--force_every must be >= 1")
    names = [n.strip() for n in args.cases.split(",") if n.strip()] or case_names()
    unknown = sorted(set(names) - set(case_names()))
    if unknown or args.jobs < 1:
        parser.error(f"unknown cases {unknown}" if unknown else "--jobs must be >= 1")
    print(f"load {os.getloadavg()[0]:.2f}, {len(names)} cases, {args.jobs} at once")
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(
            pool.map(
                run_case,
                names,
                [args.scenario_text] * len(names),
                [args.force_every] * len(names),
            )
        )
    print(markdown_table(rows))
    for r in rows:
        if "planned_flights" in r:
            print(flight_table(r))
    if args.json:
        new = [{k: _jsonable(v) for k, v in r.items()} for r in rows]
        document = {"machine": platform.platform(), "load_average": list(os.getloadavg())}
        if args.update and Path(args.json).exists():
            document = json.loads(Path(args.json).read_text())
            fresh = {r["case"]: r for r in new}
            old = document.get("rows", [])
            seen = {r.get("case") for r in old}
            new = [fresh.get(r.get("case"), r) for r in old]
            new += [r for r in fresh.values() if r["case"] not in seen]
            done = set(fresh)
            document["updated"] = {
                "cases": sorted(done),
                "machine": platform.platform(),
                "load_average": list(os.getloadavg()),
            }
        document["rows"] = new
        path = write_json(args.json, document)
        print(f"wrote {path}")
    return 0


def _jsonable(v):
    if isinstance(v, np.generic):
        return v.item()
    return v


if __name__ == "__main__":
    raise SystemExit(main())
