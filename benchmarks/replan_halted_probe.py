"""Why does a long-term re-plan from a halted robot fail? Runs one case of
benchmarks/multibody_scenarios.py (a YAML text merged over it) with the vector field's
planner wrapped: every re-plan call's arguments (measured CoM state, from_step, first
foothold, extra obstacles) and its result (solver status and iterations, cost, every
constraint family over check.TOLERANCE with its largest violation) are printed as the
run goes, and with `--pickle F` the calls are saved so that they can be solved again
offline (`--replay F`, no simulation: each saved call re-planned with this tree's
planner, printed the same way). No assertion on anything.

  PYTHONPATH=$PWD python benchmarks/replan_halted_probe.py --case obstacle_target \\
      --text '{mpc: {last_step_guess_full_middle: true}}' --pickle /tmp/replans.pkl
  PYTHONPATH=$PWD python benchmarks/replan_halted_probe.py --replay /tmp/replans.pkl

Prints one block per call: `t`, the CoM state, from_step, the solver's status,
iterations, success and the violated families; then the run's outcome.
"""

from __future__ import annotations

import argparse
import os
import pickle
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from multibody_scenarios import case_scenario  # noqa: E402

from drake_locomotion.planning.check import TOLERANCE  # noqa: E402
from drake_locomotion.planning.long_term import plan_long_term  # noqa: E402
from drake_locomotion.simulation import run  # noqa: E402


def describe(result, seconds: float) -> str:
    """One plan's status line and its violated families."""
    info = result.result.info
    bad = {k: v for k, v in result.violations.items() if not v <= TOLERANCE}
    lines = [
        f"  status {result.result.status!r} solver_success {result.result.success}"
        f" success {result.success} iterations {info.get('iterations')}"
        f" total {result.plan.metadata.get('iterations_total')}"
        f" cost {result.result.cost:.4g} detour {result.plan.metadata.get('detour_sides')}"
        f" heading {float(result.spec.headings[0]):.4f}"
        f" ({seconds:.2f} s)"
    ]
    lines += [f"    {k}: {v:.3e}" for k, v in sorted(bad.items(), key=lambda kv: -kv[1])]
    return "\n".join(lines)


def describe_call(call: dict) -> str:
    kw = call["kwargs"]
    foot = kw.get("first_foothold")
    return (
        f"call from_step {kw['from_step']} start {np.round(kw['start'], 4).tolist()}"
        f" velocity {np.round(kw['start_velocity'], 4).tolist()}"
        f" first_foothold {None if foot is None else np.round(foot, 4).tolist()}"
        f" extra obstacles {len(kw.get('extra_obstacles', ()))}"
        f" start_heading {kw.get('start_heading')}"
    )


def recording_planner(calls: list):
    def planner(scenario, **kwargs):
        t0 = time.process_time()
        result = plan_long_term(scenario, **kwargs)
        seconds = time.process_time() - t0
        call = {"kwargs": kwargs, "scenario": scenario}
        calls.append(call)
        print(describe_call(call), flush=True)
        print(describe(result, seconds), flush=True)
        return result

    return planner


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--case", default="obstacle_target")
    parser.add_argument("--text", default="{}")
    parser.add_argument("--shift", default="0:0", help="dx:dy added to task.start [m]")
    parser.add_argument("--pickle", type=Path, help="save the re-plan calls here")
    parser.add_argument("--replay", type=Path, help="solve the saved calls again, no run")
    parser.add_argument(
        "--start_heading",
        type=float,
        help="with --replay: the calls' start_heading [rad] (calls saved before it existed)",
    )
    args = parser.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if args.replay:
        for call in pickle.loads(args.replay.read_bytes()):
            if args.start_heading is not None:
                call["kwargs"]["start_heading"] = args.start_heading
            print(describe_call(call))
            t0 = time.process_time()
            result = plan_long_term(call["scenario"], **call["kwargs"])
            print(describe(result, time.process_time() - t0))
        return
    from start_shift_sample import shifted_text

    dx, dy = (float(s) for s in args.shift.split(":"))
    scenario = case_scenario(args.case, shifted_text(args.case, args.text, dx, dy))
    long_term = plan_long_term(scenario, name=args.case)
    print(f"long-term plan: success {long_term.success}")
    calls: list = []
    result = run(scenario, long_term.plan, progress=False, planner=recording_planner(calls))
    summary = result.summary()
    print(
        f"outcome: {result.termination} success {summary['success']}"
        f" final error {summary['final_position_error']:.4f} m"
        f" failed periods {summary['mpc_failures']} re-plans {summary['replans']}"
    )
    if args.pickle:
        args.pickle.write_bytes(pickle.dumps(calls))


if __name__ == "__main__":
    main()
