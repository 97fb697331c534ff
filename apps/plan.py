"""Plans a scenario long-term (paper Sec. 3): solves the point-mass program, checks every
constraint family, prints the summary table, and writes the plan (.npz), a figure like
the paper's Fig. 7 (.png) and a self-contained Meshcat replay (.html).

Exits 0 when the plan is feasible, 1 when it is not (stderr says which constraint
family is violated and by how much; the plan is still written), 2 on bad input.

With --fewest_steps the number of steps of the last gait segment is searched too
(planning/step_count.py): the plan written is the one with the fewest steps that plans,
and the summary lists every try ("step_count_search", with the total time).

Example:
  python apps/plan.py --scenario_file scenarios/walk_flat.yaml --solver snopt
  python apps/plan.py --scenario_file scenarios/walk_flat.yaml --fewest_steps
"""

from __future__ import annotations

import argparse
import sys

from drake_locomotion.cli import (
    ArgumentParser,
    add_scenario_arguments,
    finish,
    output_dir,
    plan_failure,
    print_table,
    scenario_from_args,
)
from drake_locomotion.planning.long_term import plan_long_term, plan_summary
from drake_locomotion.planning.plan import save_plan
from drake_locomotion.planning.step_count import fewest_steps


def main(argv=None) -> int:
    parser = ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_scenario_arguments(parser)
    parser.add_argument(
        "--meshcat", action="store_true", help="keep a live Meshcat viewer open after planning"
    )
    parser.add_argument(
        "--no_figures", action="store_true", help="skip the PNG figure and the HTML replay"
    )
    parser.add_argument(
        "--fewest_steps",
        action="store_true",
        help="search the fewest steps of the last gait segment for which the task plans",
    )
    args = parser.parse_args(argv)
    scenario, name = scenario_from_args(args)
    out = output_dir(args, name)

    search = None
    if args.fewest_steps:
        search = fewest_steps(scenario, name=name)
        res = search.best if search.best is not None else search.failed
        scenario = search.scenario if search.scenario is not None else scenario
    else:
        res = plan_long_term(scenario, name=name)
    summary = plan_summary(res)
    summary["scenario"] = name
    if search is not None:
        summary["step_count_search"] = search.summary()
    rows = [
        (k, summary[k])
        for k in (
            "solver",
            "success",
            "status",
            "solve_time_s",
            "num_variables",
            "num_constraints",
            "num_steps",
            "duration_s",
            "cost",
            "com_height_min",
            "com_height_max",
            "lateral_sway_max",
            "cop_offset_max",
            "final_position_error",
            "final_velocity_error",
        )
    ]
    if summary["smallest_obstacle_clearance"] is not None:
        rows.append(("smallest_obstacle_clearance", summary["smallest_obstacle_clearance"]))
    if summary.get("smallest_torso_clearance") is not None:
        rows.append(("smallest_torso_clearance", summary["smallest_torso_clearance"]))
    if search is not None:
        rows += [(f"search {k}", v) for k, v in search.summary().items() if k != "tries"]
    rows += [(f"violation {family}", value) for family, value in summary["max_violation"].items()]
    print_table(f"long-term plan: {name}", rows)
    if not res.success:
        print(plan_failure(f"{args.scenario_file}: {name}", res), file=sys.stderr)

    written = {"plan": save_plan(res.plan, out / "plan.npz")}
    meshcat = None
    if not args.no_figures or args.meshcat:
        from pydrake.geometry import Meshcat

        from drake_locomotion.visualization.replay import write_plan_outputs

        meshcat = Meshcat()
        outputs = write_plan_outputs(res.plan, scenario, out, meshcat=meshcat)
        written.update(outputs)
        for key, value in outputs.robot.items():
            summary[f"robot_{key}"] = value
            print(f"robot replay {key}: {value}")
    return finish(args, written, summary, meshcat, res.success)


if __name__ == "__main__":
    raise SystemExit(main())
