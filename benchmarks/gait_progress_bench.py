"""The MPC's gait by progress along the plan (reactive/mpc.py, `Mpc.progress_step`),
against the gait by step count: the closed loop (point mass) of a walk -> jump -> walk
scenario with a push that makes the robot late, run once with each rule, the same plan
and pushes. Per run: success, how late it ended, and where the first flight phase began
(time, CoM x) next to where the plan's begins. `--by_count` restores the count rule
for the comparison by making every new step take the next long-term step's gait (what
the MPC did before the rule by progress). No assertion anywhere.

Examples:
  python benchmarks/gait_progress_bench.py
  python benchmarks/gait_progress_bench.py --scenario scenarios/jump_after_push.yaml --json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from unittest import mock

import numpy as np

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]


def _by_count(self, state, reference_time):
    del self, reference_time
    return state.plan_step + 1


def first_flight(aerial: np.ndarray, times: np.ndarray, x: np.ndarray):
    """(time [s], CoM x [m]) of the first sample in flight, or None."""
    k = np.flatnonzero(aerial)
    return None if not k.size else (float(times[k[0]]), float(x[k[0]]))


def measure(scenario, plan, by_count: bool) -> dict:
    t0 = time.process_time()
    if by_count:
        with mock.patch.object(Mpc, "progress_step", _by_count):
            result = run(scenario, plan, progress=False)
    else:
        result = run(scenario, plan, progress=False)
    flight = first_flight(result.support < 0, result.times, result.com_position[:, 0])
    return {
        "rule": "step count" if by_count else "progress along the plan",
        "success": result.success,
        "termination": result.termination,
        "time_shift_s": result.time_shift_s,
        "steps_taken": result.steps_taken,
        "first_flight_t_s": None if flight is None else flight[0],
        "first_flight_x_m": None if flight is None else flight[1],
        "mpc_failures": result.mpc_failures,
        "cpu_s": time.process_time() - t0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default=str(ROOT / "scenarios" / "jump_after_push.yaml"))
    parser.add_argument("--json", default="", help="write the figures to this JSON file")
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    plan = plan_long_term(scenario).plan
    flight = first_flight(plan.step_of_sample < 0, plan.times, plan.com_position[:, 0])
    out = {
        "load": os.getloadavg()[0],
        "plan_first_flight_t_s": flight[0],
        "plan_first_flight_x_m": flight[1],
        "runs": [],
    }
    print(f"plan: first flight at t = {flight[0]:.2f} s, x = {flight[1]:.3f} m")
    for by_count in (False, True):
        row = measure(scenario, plan, by_count)
        out["runs"].append(row)
        print(json.dumps(row))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
