"""Where the full-physics loop's CPU time goes, window by window: timers (CPU,
`time.process_time`) around the whole-body controller's update, the MPC's update and the
vector field's guidance, the rest being the plant's step and Drake's framework; and the
MPC's solves in each window (count, failures so far, wall time). The diagram's build
(the MPC's structure prebuild among it) is timed apart. Nothing is asserted.

Examples:
  python benchmarks/multibody_loop_split.py --scenario push_recovery --windows 1,2,3
  python benchmarks/multibody_loop_split.py --scenario jump_slope --windows 1,2,3,4.3
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_locomotion.diagrams.multibody import build_multibody_diagram
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.systems.mpc_system import MpcSystem
from drake_locomotion.systems.quadruped_controller import QuadrupedController
from drake_locomotion.systems.vector_field_system import VectorFieldSystem
from drake_locomotion.terrain import TerrainModel

ROOT = Path(__file__).resolve().parents[1]
# The timed methods: (class, method, label).
TIMED = (
    (QuadrupedController, "_update", "controller"),
    (MpcSystem, "_update", "mpc"),
    (VectorFieldSystem, "_calc_guidance", "vector field"),
)


def _timed(method, label: str, totals: dict):
    def wrapper(self, *args, **kwargs):
        start = time.process_time()
        try:
            return method(self, *args, **kwargs)
        finally:
            totals[label] = totals.get(label, 0.0) + time.process_time() - start

    return wrapper


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="push_recovery", help="scenario file in scenarios/")
    parser.add_argument("--windows", default="1,2,3", help="window ends, simulated time [s]")
    args = parser.parse_args(argv)
    try:
        ends = [float(s) for s in args.windows.split(",") if s.strip()]
    except ValueError:
        parser.error(f"--windows: expected comma-separated numbers, got {args.windows!r}")
    if not ends or any(b <= a for a, b in zip([0.0, *ends], ends)):
        parser.error("--windows: expected increasing times > 0")

    totals: dict[str, float] = {}
    for cls, name, label in TIMED:
        setattr(cls, name, _timed(getattr(cls, name), label, totals))
    scenario = load_scenario(ROOT / "scenarios" / f"{args.scenario}.yaml")
    scenario = dataclasses.replace(
        scenario, simulation=dataclasses.replace(scenario.simulation, plant="multibody")
    )
    plan = plan_long_term(scenario, name=args.scenario).plan
    start = time.process_time()
    built = build_multibody_diagram(scenario, plan, TerrainModel(scenario.terrain))
    print(f"{args.scenario}: diagram built in {time.process_time() - start:.2f} s of CPU")
    simulator = Simulator(built.diagram)
    simulator.set_target_realtime_rate(0.0)
    simulator.Initialize()
    mpc = built.planner.mpc
    solves, t0 = 0, 0.0
    for t1 in ends:
        before = dict(totals)
        start = time.process_time()
        simulator.AdvanceTo(t1)
        cpu = time.process_time() - start
        stats = mpc.get_stats(mpc.GetMyContextFromRoot(simulator.get_context()))
        wall = 1e3 * np.asarray(stats.solve_times[solves:], dtype=float)
        parts = {k: v - before.get(k, 0.0) for k, v in totals.items()}
        ticks = max(round((t1 - t0) / built.loop.plant.time_step()), 1)
        shares = ", ".join(f"{k} {1e6 * v / ticks:.0f} us" for k, v in parts.items())
        rest = cpu - sum(parts.values())
        mpc_text = (
            f"{wall.size} MPC solves (wall median {np.median(wall):.1f}, max {wall.max():.1f}"
            f" ms), {stats.failures} failed so far"
            if wall.size
            else "no MPC solve"
        )
        print(
            f"  [{t0:.2f}, {t1:.2f}] s: {cpu:.2f} s of CPU, real time x{(t1 - t0) / cpu:.2f};"
            f" per plant step {shares}, rest {1e6 * rest / ticks:.0f} us; {mpc_text}"
        )
        solves, t0 = len(stats.solve_times), t1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
