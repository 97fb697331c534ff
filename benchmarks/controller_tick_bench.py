"""CPU time of one whole-body controller tick (`QuadrupedController`'s periodic update)
at fixed states of a full-physics run, and optionally where it goes (cProfile).

The reactive loop of apps/simulate.py (`build_multibody_diagram`) is simulated to each
of `--times`; there the controller's update is called `--ticks` times on the same
context (the same plant state and MPC solution: what a tick costs when nothing else
runs between ticks, a lower bound of its cost inside the loop, where the plant's step
and the MPC share the caches), best of `--repeats` rounds, CPU time
(`time.process_time`). The torques are printed so that two versions of the
controller can be compared at the same states. Nothing is asserted.

Examples:
  python benchmarks/controller_tick_bench.py
  python benchmarks/controller_tick_bench.py --scenario jump_slope --times 0.3,0.6 --profile
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import pstats
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_locomotion.cli import write_json
from drake_locomotion.diagrams.multibody import build_multibody_diagram
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.terrain import TerrainModel

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="push_recovery", help="scenario file in scenarios/")
    parser.add_argument("--times", default="0.8,1.2,1.6,2.0", help="states, simulated time [s]")
    parser.add_argument("--ticks", type=int, default=1000, help="ticks per round")
    parser.add_argument("--repeats", type=int, default=7, help="rounds per state (best kept)")
    parser.add_argument("--profile", action="store_true", help="cProfile the last state's ticks")
    parser.add_argument("--json", default=None, help="write the figures to this JSON file")
    args = parser.parse_args(argv)
    try:
        times = sorted(float(s) for s in args.times.split(",") if s.strip())
    except ValueError:
        parser.error(f"--times: expected comma-separated numbers, got {args.times!r}")
    if not times or times[0] < 0.0 or args.ticks < 1 or args.repeats < 1:
        parser.error("--times must be >= 0, --ticks and --repeats >= 1")

    scenario = load_scenario(ROOT / "scenarios" / f"{args.scenario}.yaml")
    scenario = dataclasses.replace(
        scenario, simulation=dataclasses.replace(scenario.simulation, plant="multibody")
    )
    plan = plan_long_term(scenario, name=args.scenario).plan
    built = build_multibody_diagram(scenario, plan, TerrainModel(scenario.terrain))
    simulator = Simulator(built.diagram)
    simulator.set_target_realtime_rate(0.0)
    controller = built.loop.controller
    root = simulator.get_mutable_context()
    simulator.Initialize()
    rows = []
    for t in times:
        simulator.AdvanceTo(t)
        context = controller.GetMyContextFromRoot(root)
        values = controller.AllocateDiscreteVariables()
        best = np.inf
        for _ in range(args.repeats):
            start = time.process_time()
            for _ in range(args.ticks):
                controller._update(context, values)
            best = min(best, (time.process_time() - start) / args.ticks)
        torques = values.get_vector(controller._actuation_group).CopyToVector()
        rows.append({"t": t, "tick_cpu_s": best, "torques": torques.tolist()})
        print(
            f"t = {t:.3f} s: {1e6 * best:.0f} us per tick (CPU, best of {args.repeats} x"
            f" {args.ticks}); torques {np.array2string(torques[:6], precision=6)} ..."
        )
    if args.profile:
        profile = cProfile.Profile()
        profile.enable()
        for _ in range(args.ticks):
            controller._update(context, values)
        profile.disable()
        pstats.Stats(profile).sort_stats("tottime").print_stats(25)
    if args.json:
        path = write_json(args.json, {"scenario": args.scenario, "ticks": rows})
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
