"""Runs a scenario's reactive closed loop (paper Sec. 4, 5.3): plans long-term, then
simulates the robot driven by the vector field and the MPC, with the scenario's
pushes, until the target is reached, the robot falls or the time limit; prints the
summary table and writes a figure like the paper's Fig. 10-11 (run.png) and a
self-contained Meshcat replay (replay.html) to the output directory. Exits 0 when the
target was reached, 1 when not (or when the long-term plan fails), 2 on bad input.

The robot is `simulation.plant`: point_mass (m c̈ = f + m g), or multibody, the
quadruped as a discrete MultibodyPlant with contact (time step
simulation.multibody_time_step) under the whole-body controller, pushes as forces on
its torso; its replay shows the robot and its contact forces, and its summary adds
fell, max_roll_pitch_deg and max_torque_ratio.

Examples:
  python apps/simulate.py --scenario_file scenarios/walk_flat.yaml \\
      --scenario_text '{simulation: {pushes: [{steps: [1, 3], acceleration: [-0.3, 0, 0]}]}}'
  python apps/simulate.py --scenario_file scenarios/push_recovery.yaml \\
      --scenario_text '{simulation: {plant: multibody}}'
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

from drake_locomotion.cli import (
    ArgumentParser,
    add_scenario_arguments,
    error_line,
    fail,
    finish,
    output_dir,
    plan_failure,
    print_table,
    scenario_from_args,
)
from drake_locomotion.planning.check import step_durations
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import Simulation, check_field_value
from drake_locomotion.simulation import closed_loop_timing, run


def _pairs(pairs) -> str:
    return " ".join(f"({a:.3f}, {b:.3f})" for a, b in pairs)


def main(argv=None) -> int:
    parser = ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_scenario_arguments(parser)
    parser.add_argument(
        "--meshcat", action="store_true", help="keep a live Meshcat viewer open after the run"
    )
    parser.add_argument("--no_figures", action="store_true", help="skip run.png and replay.html")
    parser.add_argument(
        "--time_limit", type=float, default=None, help="override simulation.time_limit [s]"
    )
    parser.add_argument("--no_progress", action="store_true", help="no progress bar on stderr")
    args = parser.parse_args(argv)
    scenario, name = scenario_from_args(args)
    if args.time_limit is not None:
        # Ends the run early (or late); the pushes were checked against the scenario's.
        why = check_field_value(Simulation, "time_limit", args.time_limit)
        if why:
            fail(f"--time_limit: {why}")
        scenario = dataclasses.replace(
            scenario,
            simulation=dataclasses.replace(scenario.simulation, time_limit=args.time_limit),
        )
    out = output_dir(args, name)

    long_term = plan_long_term(scenario, name=name)
    if not long_term.success:
        print(plan_failure(f"{args.scenario_file}: {name}", long_term), file=sys.stderr)
        return 1
    free = any(seg.timing is not None for seg in scenario.gait.segments)
    scenario, timed = closed_loop_timing(scenario, long_term.plan, name=name)
    if free:
        if timed is None:
            message = (
                f"{args.scenario_file}: {name}: the plan at its solved durations did not solve"
            )
            print(error_line(message), file=sys.stderr)
            return 1
        solved = step_durations(long_term.plan)
        run_at = [(seg.stance_duration, seg.aerial_duration) for seg in scenario.gait.segments]
        print(
            f"free timing: solved (stance, aerial) per step [s]: {_pairs(zip(*solved))};"
            f" the closed loop runs them on the {timed.dt:g} s grid: {_pairs(run_at)}"
        )
        long_term = dataclasses.replace(long_term, plan=timed)
    meshcat = None
    if args.meshcat or not args.no_figures:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
        if args.meshcat:
            print(f"Meshcat is live at {meshcat.web_url()}")
    result = run(scenario, long_term.plan, meshcat=meshcat, progress=not args.no_progress)
    summary = result.summary()
    rows = [(key, value) for key, value in summary.items()]
    rows += [
        ("replan_failures", result.replan_failures),
        ("sim_time_s", result.sim_time_s),
        ("wall_time_s", result.wall_time_s),
        ("target_tolerance", result.target_tolerance),
        ("termination", result.termination),
    ]
    if result.plant == "multibody":
        rows += [
            ("max_torque_joint", f"{result.max_torque_joint} ({result.max_torque_nm:.1f} N·m)"),
            ("min_torso_height", result.min_torso_height),
        ]
        if result.min_foot_obstacle_gap is not None:
            rows.append(("min_foot_obstacle_gap", result.min_foot_obstacle_gap))
            touched = result.foot_obstacle_contact_time_s
            rows.append(("foot_touched_obstacle_at_s", "never" if touched is None else touched))
        if result.min_body_obstacle_gap is not None:
            rows.append(
                (
                    "min_body_obstacle_gap",
                    f"{result.min_body_obstacle_gap:.4f} m ({result.min_body_obstacle_gap_body})",
                )
            )
            entered = result.body_obstacle_contact_time_s
            rows.append(("body_entered_obstacle_at_s", "never" if entered is None else entered))
    print_table(f"reactive run ({result.plant}): {name}", rows)

    written = {}
    if not args.no_figures:
        from drake_locomotion.visualization.figures import plot_run
        from drake_locomotion.visualization.meshcat_draw import write_static_html

        written["figure"] = plot_run(result, scenario, out / "run.png")
        written["replay"] = write_static_html(meshcat, out / "replay.html")
    if not result.success:
        message = (
            f"{args.scenario_file}: {name}: the run did not reach the target ({result.termination})"
        )
        print(error_line(message), file=sys.stderr)
    return finish(args, written, summary, meshcat, result.success)


if __name__ == "__main__":
    raise SystemExit(main())
