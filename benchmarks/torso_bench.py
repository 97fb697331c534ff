"""The torso box in obstacle avoidance (drake_locomotion/torso.py), measured: each
scenario planned with the torso rows (obstacle_avoidance.torso: true) and with the CoM
point alone (false), the same scenario otherwise; per plan the solver status, the CPU
time of plan_long_term (time.process_time: the machine is shared), the constraint rows,
the lowest CoM height and the smallest torso-box clearance from the obstacles (exact,
check.torso_clearances). Optionally the closed loop (point mass) of the first scenario,
with and without the torso rows: success, MPC failures and median solve, and the smallest torso
clearance over the logged CoM states. Writes the side-view figure of the first scenario's
two plans (visualization/torso_figure.py). No assertion on time anywhere.

Examples:
  python benchmarks/torso_bench.py
  python benchmarks/torso_bench.py --figure docs/torso_duck.png --closed_loop
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

from drake_locomotion.planning.check import torso_clearances
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.problem import scenario_torso
from drake_locomotion.scenario import load_scenario
from drake_locomotion.torso import box_clearance

ROOT = Path(__file__).resolve().parents[1]


def _with_torso(scenario, on: bool):
    avoid = dataclasses.replace(scenario.obstacle_avoidance, torso=on)
    return dataclasses.replace(scenario, obstacle_avoidance=avoid)


def measure_plan(scenario, torso) -> tuple[dict, object]:
    t0 = time.process_time()
    res = plan_long_term(scenario)
    cpu = time.process_time() - t0
    spec = dataclasses.replace(res.spec, torso=torso)
    row = {
        "success": res.success,
        "status": res.result.status,
        "cpu_s": cpu,
        "constraint_rows": res.form.num_constraint_rows,
        "com_z_min": float(res.plan.com_position[:, 2].min()),
        # None when the planner knows no obstacle (only the MPC sees them).
        "torso_clearance_min": (
            float(torso_clearances(res.plan, spec).min()) if spec.obstacles else None
        ),
        "cost": res.result.cost,
    }
    return row, res


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--scenarios",
        default="duck_under_torso,obstacle_target",
        help="comma-separated scenario file stems in scenarios/",
    )
    parser.add_argument("--figure", default="", help="write the side-view PNG here")
    parser.add_argument("--closed_loop", action="store_true", help="also run the first one")
    parser.add_argument("--json", default="", help="write the figures to this JSON file")
    args = parser.parse_args()
    out = {"load": os.getloadavg()[0], "plans": {}}
    stems = args.scenarios.split(",")
    results = {}  # the first scenario's plans, by torso on/off
    for stem in stems:
        scenario = load_scenario(ROOT / "scenarios" / f"{stem}.yaml")
        torso = scenario_torso(_with_torso(scenario, True))
        for on in (True, False):
            row, res = measure_plan(_with_torso(scenario, on), torso)
            key = f"{stem} torso={'on' if on else 'off'}"
            out["plans"][key] = row
            print(key, json.dumps(row))
            if stem == stems[0]:
                results[on] = res
    stem = stems[0]
    base = load_scenario(ROOT / "scenarios" / f"{stem}.yaml")
    torso = scenario_torso(_with_torso(base, True))
    if args.figure:
        from drake_locomotion.visualization.torso_figure import plot_torso_clearance

        plans = {
            "torso box rows": (results[True].plan, results[True].spec),
            "CoM point only (Eq. 16)": (results[False].plan, results[False].spec),
        }
        print("wrote", plot_torso_clearance(plans, torso, args.figure))
    if args.closed_loop:
        from drake_locomotion.simulation import run

        out["closed_loop"] = {}
        for on in (True, False):
            plan = results[on].plan
            t0 = time.process_time()
            result = run(_with_torso(base, on), plan, progress=False)
            clear = min(
                float(box_clearance(torso, ob, result.com_position, plan.headings[0]).min())
                for ob in base.obstacles
            )
            loop = {
                "success": result.success,
                "termination": result.termination,
                "cpu_s": time.process_time() - t0,
                "mpc_failures": result.mpc_failures,
                "mpc_solve_time_median_s": result.mpc_solve_time_median_s,
                "torso_clearance_min": clear,
                "com_z_min": float(result.com_position[:, 2].min()),
            }
            key = f"{stem} torso={'on' if on else 'off'}"
            out["closed_loop"][key] = loop
            print(f"{key} closed loop", json.dumps(loop))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
