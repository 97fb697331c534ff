"""Real-time factor of the full-physics run (discrete MultibodyPlant with contact, 1 kHz
whole-body controller) on walk_flat, median over a few runs.

Two configurations, each simulated for the same span of time from the plan's start:

- plant_controller: the plant, the StateEstimator, the QuadrupedController and the
  push converter, the controller driven by the long-term plan played back
  (`PlanSource`): the cost of the physics and of the Python controller alone;
- full_loop: the reactive loop of apps/simulate.py (`build_multibody_diagram`): the same
  plus the VectorFieldSystem and the MPC solving every control period.

Real-time factor = simulated time / wall time of `Simulator.AdvanceTo` (building the
Diagram and the long-term plan are not timed), and the same over this process's CPU
time (`time.process_time`, which other processes on the machine lower less). Figures
are printed beside the target of issue 9 (>= 1x real time with the MPC), never
asserted.

Examples:
  python benchmarks/multibody_bench.py
  python benchmarks/multibody_bench.py --runs 2 --duration 3 --json outputs/multibody_bench.json
  python benchmarks/multibody_bench.py --scenario push_recovery --runs 1 --duration 6 \
      --configs full_loop --scenario_text '{simulation: {controller_period: 0.002}}'
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_locomotion.cli import write_json
from drake_locomotion.diagrams.multibody import add_multibody_loop, build_multibody_diagram
from drake_locomotion.multibody_world import standing_positions_for_plan
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.systems.plan_source import PlanSource
from drake_locomotion.systems.quadruped_controller import ControllerGains
from drake_locomotion.terrain import TerrainModel

ROOT = Path(__file__).resolve().parents[1]


def plant_controller_diagram(scenario, plan, gains=None):
    """Plant + estimator + controller + push converter, the plan played back."""
    builder = DiagramBuilder()
    terrain = TerrainModel(scenario.terrain)
    loop = add_multibody_loop(builder, scenario, terrain, gains=gains)
    loop.plant.SetDefaultPositions(standing_positions_for_plan(loop.plant, plan, scenario, terrain))
    source = builder.AddNamedSystem("plan_source", PlanSource(plan))
    builder.Connect(source.mpc_solution_output, loop.controller.mpc_solution_input)
    push = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    builder.Connect(push.get_output_port(), loop.perturbation.disturbance_input)
    return builder.Build(), None


def full_loop_diagram(scenario, plan, gains=None):
    built = build_multibody_diagram(scenario, plan, TerrainModel(scenario.terrain), gains=gains)
    return built.diagram, built.planner.mpc


CONFIGS = {"plant_controller": plant_controller_diagram, "full_loop": full_loop_diagram}


def time_run(make, scenario, plan, duration: float, gains=None) -> dict:
    diagram, mpc = make(scenario, plan, gains)
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(0.0)
    simulator.Initialize()
    start, cpu_start = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - start
    cpu = time.process_time() - cpu_start
    out = {
        "sim_time_s": duration,
        "wall_time_s": wall,
        "realtime_factor": duration / wall,
        "cpu_time_s": cpu,
        "cpu_realtime_factor": duration / cpu,
    }
    if mpc is not None:
        stats = mpc.get_stats(mpc.GetMyContextFromRoot(simulator.get_context()))
        solve = np.asarray(stats.solve_times, dtype=float)
        out["mpc_solves"] = int(solve.size)
        out["mpc_solve_time_total_s"] = float(solve.sum())
        out["mpc_solve_time_median_s"] = float(np.median(solve)) if solve.size else 0.0
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="walk_flat", help="scenario file in scenarios/")
    parser.add_argument("--runs", type=int, default=3, help="runs per configuration")
    parser.add_argument(
        "--duration", type=float, default=None, help="simulated time [s] (default: the plan's)"
    )
    parser.add_argument(
        "--configs", default=",".join(CONFIGS), help=f"comma-separated, of {', '.join(CONFIGS)}"
    )
    parser.add_argument("--json", default=None, help="write the figures to this JSON file")
    parser.add_argument(
        "--scenario_text",
        default="{}",
        help="YAML merged over the scenario, e.g. '{simulation: {controller_period: 0.002}}'",
    )
    parser.add_argument(
        "--qp_shortcut",
        action="store_true",
        help="the stance QP's interior shortcut on (ControllerGains.qp_shortcut; the"
        " built-in robot's gains)",
    )
    parser.add_argument(
        "--force_every",
        type=int,
        default=None,
        help="the controller decides every N ticks, torques at every tick"
        " (ControllerGains.force_every; default: the gains' own)",
    )
    args = parser.parse_args(argv)
    options = {}
    if args.qp_shortcut:
        options["qp_shortcut"] = True
    if args.force_every is not None:
        if args.force_every < 1:
            parser.error("--force_every must be >= 1")
        options["force_every"] = args.force_every
    gains = ControllerGains(**options) if options else None
    names = [n.strip() for n in args.configs.split(",") if n.strip()]
    unknown = [n for n in names if n not in CONFIGS]
    if unknown or args.runs < 1:
        parser.error(f"unknown configs {unknown}" if unknown else "--runs must be >= 1")

    scenario = load_scenario(
        ROOT / "scenarios" / f"{args.scenario}.yaml", scenario_text=args.scenario_text
    )
    scenario = dataclasses.replace(
        scenario, simulation=dataclasses.replace(scenario.simulation, plant="multibody")
    )
    plan = plan_long_term(scenario, name=args.scenario).plan
    duration = float(args.duration or plan.duration)
    print(
        f"{args.scenario}: {duration:.2f} s simulated, plant time step "
        f"{scenario.simulation.multibody_time_step * 1e3:.1f} ms, controller period "
        f"{scenario.simulation.controller_period * 1e3:.1f} ms, {args.runs} runs each"
    )
    results = {}
    for name in names:
        runs = [time_run(CONFIGS[name], scenario, plan, duration, gains) for _ in range(args.runs)]
        rtf = [r["realtime_factor"] for r in runs]
        entry = {
            "realtime_factor_median": float(np.median(rtf)),
            "realtime_factor_runs": rtf,
            "wall_time_median_s": float(np.median([r["wall_time_s"] for r in runs])),
            "cpu_realtime_factor_median": float(
                np.median([r["cpu_realtime_factor"] for r in runs])
            ),
        }
        if "mpc_solve_time_total_s" in runs[0]:
            share = [r["mpc_solve_time_total_s"] / r["wall_time_s"] for r in runs]
            entry["mpc_share_of_wall_median"] = float(np.median(share))
            entry["mpc_solve_time_median_s"] = float(
                np.median([r["mpc_solve_time_median_s"] for r in runs])
            )
        results[name] = entry
        extra = (
            f", MPC {100 * entry['mpc_share_of_wall_median']:.0f} % of the wall time "
            f"(median solve {1e3 * entry['mpc_solve_time_median_s']:.0f} ms)"
            if "mpc_share_of_wall_median" in entry
            else ""
        )
        target = " (target >= 1.0)" if name == "full_loop" else ""
        print(
            f"  {name:17s} real-time factor {entry['realtime_factor_median']:.2f}{target}"
            f" (runs: {', '.join(f'{x:.2f}' for x in rtf)}), over CPU time"
            f" {entry['cpu_realtime_factor_median']:.2f}{extra}"
        )
    if args.json:
        path = write_json(
            args.json,
            {
                "scenario": args.scenario,
                "duration_s": duration,
                "runs": args.runs,
                "time_step_s": scenario.simulation.multibody_time_step,
                "machine": platform.platform(),
                "results": results,
            },
        )
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
