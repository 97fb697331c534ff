"""CPU time of a deciding tick and of a torque tick (`systems/controller_torque.py`) of
the whole-body controller at fixed states of a full-physics run with the split rate,
best of `--repeats` rounds of `--ticks` calls on the same context (`time.process_time`;
the best of many rounds moves little with the machine's load, unlike a whole loop's
CPU time), and the adaptive triggers' check alone. With the decided ticks per
simulated second of a run (`split_period_probe.py`) these give the controller's cost
per simulated second. Nothing is asserted.

Example:
  python benchmarks/torque_tick_cost.py --scenario push_recovery --times 0.8,1.2,1.6
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from pydrake.systems.analysis import Simulator

import drake_locomotion
from drake_locomotion.diagrams.multibody import build_multibody_diagram
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.terrain import TerrainModel

ROOT = Path(drake_locomotion.__file__).resolve().parents[1]
TEXT = "{simulation: {force_every: 2, force_every_adaptive: true}}"


def best_of(call, ticks: int, repeats: int) -> float:
    """The best round's CPU time per call [us]."""
    best = float("inf")
    for _ in range(repeats):
        start = time.process_time()
        for _ in range(ticks):
            call()
        best = min(best, time.process_time() - start)
    return 1e6 * best / ticks


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="push_recovery")
    parser.add_argument("--times", default="0.8,1.2,1.6")
    parser.add_argument("--ticks", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)
    scenario = load_scenario(ROOT / "scenarios" / f"{args.scenario}.yaml", scenario_text=TEXT)
    scenario = dataclasses.replace(
        scenario, simulation=dataclasses.replace(scenario.simulation, plant="multibody")
    )
    plan = plan_long_term(scenario, name=args.scenario).plan
    built = build_multibody_diagram(scenario, plan, TerrainModel(scenario.terrain))
    controller = built.loop.controller
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    for t in (float(x) for x in args.times.split(",")):
        simulator.AdvanceTo(t)
        context = controller.GetMyContextFromRoot(simulator.get_context())
        scratch = context.get_discrete_state().Clone()
        decision = controller._decision
        t_next = decision.t + controller._period

        def decide(context=context, scratch=scratch):
            controller._decision = None
            controller._update(context, scratch)

        def torque_tick(context=context, scratch=scratch, t_next=t_next):
            controller._torque_tick(context, scratch, t_next)

        def check(context=context, t_next=t_next, decision=decision):
            controller._adaptive_due(context, t_next, decision)

        d = best_of(decide, args.ticks, args.repeats)
        controller._decision = decision
        tt = best_of(torque_tick, args.ticks, args.repeats)
        ck = best_of(check, args.ticks, args.repeats)
        print(
            f"t = {t:.3f} s: deciding tick {d:.0f} us, torque tick {tt:.0f} us, adaptive"
            f" check {ck:.1f} us"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
