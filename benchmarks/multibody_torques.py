"""Bit-equality check of the full-physics loop: the whole-body controller's torques at
every tick, the measured foothold it outputs and the plant state at every tick of a
multibody run (apps/simulate.py's diagram, `build_multibody_diagram`), written to an
.npz file; `--compare A B` says whether two such files are equal to the bit and, if not,
at which tick they part and by how much.

Run it on main's tree and on a branch (each with its own PYTHONPATH) and compare: the
same torques to the bit mean the same run. Nothing is asserted.

Examples:
  python benchmarks/multibody_torques.py --scenario push_recovery --duration 3 --output /tmp/a.npz
  python benchmarks/multibody_torques.py --compare /tmp/a.npz /tmp/b.npz

Prints the ticks recorded and the CPU time (`--output`), or "equal to the bit" / the first
differing tick, its time and the largest difference per field (`--compare`; exit 1 when
they differ).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

import drake_locomotion
from drake_locomotion.diagrams.multibody import build_multibody_diagram
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.systems.quadruped_controller import QuadrupedController
from drake_locomotion.terrain import TerrainModel

# The scenarios of the tree whose package runs (a copy of this script run against
# another tree reads that tree's scenarios).
ROOT = Path(drake_locomotion.__file__).resolve().parents[1]
FIELDS = ("time", "actuation", "foothold", "plant_state")


def multibody_case(name: str, scenario_text: str = "{}"):
    """(scenario, long-term plan) of scenarios/`name`.yaml with `scenario_text` merged
    over it, under full physics (`simulation.plant: multibody`)."""
    scenario = load_scenario(ROOT / "scenarios" / f"{name}.yaml", scenario_text=scenario_text)
    scenario = dataclasses.replace(
        scenario, simulation=dataclasses.replace(scenario.simulation, plant="multibody")
    )
    return scenario, plan_long_term(scenario, name=name).plan


def advance_multibody(scenario, plan, duration: float):
    """(the built multibody diagram, the CPU time [s] of its simulation to `duration`):
    apps/simulate.py's diagram, simulated as fast as it can."""
    built = build_multibody_diagram(scenario, plan, TerrainModel(scenario.terrain))
    simulator = Simulator(built.diagram)
    simulator.set_target_realtime_rate(0.0)
    simulator.Initialize()
    start = time.process_time()
    simulator.AdvanceTo(duration)
    return built, time.process_time() - start


def record(scenario_name: str, duration: float, scenario_text: str = "{}") -> dict:
    """Every controller tick's (time, actuation, measured foothold, plant state read)."""
    rows: dict[str, list] = {name: [] for name in FIELDS}
    update = QuadrupedController._update

    def recorded(self, context, discrete_state):
        update(self, context, discrete_state)
        rows["time"].append(context.get_time())
        rows["actuation"].append(discrete_state.get_value(self._actuation_group).copy())
        rows["foothold"].append(discrete_state.get_value(self._foothold_group).copy())
        rows["plant_state"].append(np.array(self.plant_state_input.Eval(context)))

    scenario, plan = multibody_case(scenario_name, scenario_text)
    # The controller binds its update when it is built: patched before the build.
    QuadrupedController._update = recorded
    try:
        _built, cpu = advance_multibody(scenario, plan, duration)
    finally:
        QuadrupedController._update = update
    out = {name: np.array(rows[name]) for name in FIELDS}
    out["cpu_s"] = np.array(cpu)
    return out


def compare(a: dict, b: dict) -> bool:
    """Print whether a and b are equal to the bit; True when they are."""
    n = min(len(a["time"]), len(b["time"]))
    if n == 0:
        print("no tick recorded")
        return False
    if len(a["time"]) != len(b["time"]):
        print(f"tick counts differ: {len(a['time'])} and {len(b['time'])}")
    first = None
    for name in FIELDS:
        x, y = a[name][:n], b[name][:n]
        differ = np.nonzero(np.any((x != y).reshape(n, -1), axis=1))[0]
        if differ.size:
            i = int(differ[0])
            first = i if first is None else min(first, i)
            print(
                f"  {name}: {differ.size} of {n} ticks differ, first at tick {i}"
                f" (t = {a['time'][i]:.3f} s), largest difference"
                f" {float(np.max(np.abs(x - y))):.3g}"
            )
    if first is None and len(a["time"]) == len(b["time"]):
        cpu = f"{float(a['cpu_s']):.2f} s and {float(b['cpu_s']):.2f} s"
        print(f"equal to the bit: {n} ticks (CPU {cpu})")
        return True
    return False


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="push_recovery", help="scenario file in scenarios/")
    parser.add_argument("--duration", type=float, default=3.0, help="simulated time [s]")
    parser.add_argument("--scenario_text", default="{}", help="YAML merged over the scenario")
    parser.add_argument("--output", default=None, help="write the record to this .npz file")
    parser.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two records")
    args = parser.parse_args(argv)
    if args.compare:
        a, b = (dict(np.load(path)) for path in args.compare)
        return 0 if compare(a, b) else 1
    if not args.output:
        parser.error("give --output PATH or --compare A B")
    out = record(args.scenario, args.duration, args.scenario_text)
    np.savez(args.output, **out)
    print(
        f"{args.scenario}: {len(out['time'])} ticks to {args.duration} s recorded in"
        f" {args.output} (CPU {float(out['cpu_s']):.2f} s)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
