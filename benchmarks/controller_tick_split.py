"""Where each millisecond of a simulated second of the full-physics loop goes, down to
the whole-body controller's parts: CPU timers (`time.process_time`, exclusive: a part's
time excludes the timed parts it calls) around the controller's update and its phases
(the contact events, the attitude moment, the stance QP, the walking landing line, the
swing targets, the measured foothold, the swing torque limit), every Drake call the
controller makes (through a timing proxy of its plant), the MPC's update, the vector
field's guidance; the rest of the run's CPU is the plant's step and Drake's framework.

The same loop as `benchmarks/multibody_bench.py --configs full_loop` (apps/simulate.py's
diagram); the timers cost about 1-2 us each, so the controller reads a little high.
Nothing is asserted.

Examples:
  python benchmarks/controller_tick_split.py --scenario push_recovery --duration 6
  python benchmarks/controller_tick_split.py --scenario walk_flat --duration 4

Prints, per simulated second, the ms of CPU of every part, largest first, and the
counts of its calls.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from pydrake.systems.analysis import Simulator

import drake_locomotion
from drake_locomotion.control import whole_body_qp
from drake_locomotion.diagrams.multibody import build_multibody_diagram
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.systems import quadruped_controller
from drake_locomotion.systems.mpc_system import MpcSystem
from drake_locomotion.systems.perturbation import MultibodyPerturbation
from drake_locomotion.systems.quadruped_controller import QuadrupedController
from drake_locomotion.systems.state_estimator import StateEstimator
from drake_locomotion.systems.vector_field_system import VectorFieldSystem
from drake_locomotion.terrain import TerrainModel

# The scenarios of the tree whose package runs (a copy of this script can time another
# tree's code).
ROOT = Path(drake_locomotion.__file__).resolve().parents[1]
# The timed methods: (owner, name, label).
TIMED = (
    (QuadrupedController, "_update", "controller: the rest of the update (Python glue)"),
    (QuadrupedController, "_contact_stance", "controller: contact events"),
    (QuadrupedController, "_attitude_moment", "controller: attitude moment"),
    (QuadrupedController, "_solve_stance_qp", "controller: stance QP (Python)"),
    (QuadrupedController, "_walking_line_offset", "controller: walking landing line"),
    (QuadrupedController, "_swing_target", "controller: swing targets"),
    (QuadrupedController, "_measure_foothold", "controller: measured foothold"),
    (QuadrupedController, "_horizon_info", "controller: horizon schedule"),
    (QuadrupedController, "_landing_cop_shift", "controller: landing CoP shift"),
    (QuadrupedController, "_touchdown_posture", "controller: touchdown posture"),
    (QuadrupedController, "_terrain_pitch", "controller: terrain pitch"),
    (quadruped_controller, "limit_swing_forces", "controller: swing torque limit"),
    (whole_body_qp.StanceQp, "_solve_piqp", "controller: stance QP (PIQP set-up and solve)"),
    (MpcSystem, "_update", "MPC update"),
    (MpcSystem, "_calc_force", "MPC force output"),
    (StateEstimator, "_calc_com_state", "state estimator: CoM state"),
    (StateEstimator, "_calc_torso_pose", "state estimator: torso pose"),
    (MultibodyPerturbation, "_calc_force", "push force output"),
    (VectorFieldSystem, "_update", "vector field update"),
    (VectorFieldSystem, "_calc_deviation", "vector field deviation"),
    (VectorFieldSystem, "_calc_guidance", "vector field guidance"),
)


class Timers:
    """Exclusive CPU time and call count per label."""

    def __init__(self):
        self.total: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self._children = [0.0]

    def wrap(self, function, label: str):
        def timed(*args, **kwargs):
            self._children.append(0.0)
            start = time.process_time()
            try:
                return function(*args, **kwargs)
            finally:
                spent = time.process_time() - start
                inner = self._children.pop()
                self._children[-1] += spent
                self.total[label] = self.total.get(label, 0.0) + spent - inner
                self.calls[label] = self.calls.get(label, 0) + 1

        return timed


class TimedPlant:
    """The controller's plant with every method call timed as "drake: <name>"."""

    def __init__(self, plant, timers: Timers):
        self._plant_ = plant
        self._timers_ = timers
        self._cache_ = {}

    def __getattr__(self, name):
        cached = self._cache_.get(name)
        if cached is None:
            value = getattr(self._plant_, name)
            if not callable(value):
                return value
            cached = self._cache_[name] = self._timers_.wrap(value, f"drake: {name}")
        return cached


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="push_recovery", help="scenario file in scenarios/")
    parser.add_argument("--duration", type=float, default=6.0, help="simulated time [s]")
    parser.add_argument("--scenario_text", default="{}", help="YAML merged over the scenario")
    args = parser.parse_args(argv)

    timers = Timers()
    for owner, name, label in TIMED:
        setattr(owner, name, timers.wrap(getattr(owner, name), label))
    scenario = load_scenario(
        ROOT / "scenarios" / f"{args.scenario}.yaml", scenario_text=args.scenario_text
    )
    scenario = dataclasses.replace(
        scenario, simulation=dataclasses.replace(scenario.simulation, plant="multibody")
    )
    plan = plan_long_term(scenario, name=args.scenario).plan
    built = build_multibody_diagram(scenario, plan, TerrainModel(scenario.terrain))
    controller = built.loop.controller
    controller._plant = TimedPlant(controller._plant, timers)
    simulator = Simulator(built.diagram)
    simulator.set_target_realtime_rate(0.0)
    simulator.Initialize()
    start = time.process_time()
    simulator.AdvanceTo(args.duration)
    cpu = time.process_time() - start
    per_s = 1e3 / args.duration
    parts = sorted(timers.total.items(), key=lambda item: -item[1])
    rest = cpu - sum(timers.total.values())
    print(
        f"{args.scenario}: {args.duration:.1f} s simulated in {cpu:.2f} s of CPU (real time"
        f" x{args.duration / cpu:.2f}); per simulated second [ms of CPU]:"
    )
    print(f"  {cpu * per_s:7.1f}  all")
    print(f"  {rest * per_s:7.1f}  the plant's step and Drake's framework (the rest)")
    controller_total = sum(
        v for k, v in timers.total.items() if k.startswith(("controller", "drake"))
    )
    print(f"  {controller_total * per_s:7.1f}  the controller, all its parts:")
    for label, spent in parts:
        print(f"  {spent * per_s:7.1f}  {label} ({timers.calls[label]} calls)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
