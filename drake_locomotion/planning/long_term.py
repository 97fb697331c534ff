"""The long-term (offline) plan of a scenario: build, solve, read back, check."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_locomotion.planning.check import (
    TOLERANCE,
    check_plan,
    is_feasible,
    smallest_obstacle_clearance,
)
from drake_locomotion.planning.constraints import supporting_feet
from drake_locomotion.planning.formulation import (
    Formulation,
    build_program,
    solution_vector_to_plan,
)
from drake_locomotion.planning.plan import Plan
from drake_locomotion.planning.problem import ProblemSpec, long_term_spec
from drake_locomotion.planning.solve import SolveResult, solve
from drake_locomotion.scenario import Scenario, Solver


@dataclass
class LongTermResult:
    """A solved long-term plan with what produced it and how it checks."""

    plan: Plan
    spec: ProblemSpec
    form: Formulation
    result: SolveResult
    # Largest violation per constraint family (check.py).
    violations: dict
    # The solver succeeded and every family is within check.TOLERANCE.
    success: bool


def plan_long_term(
    scenario: Scenario,
    solver: Solver | None = None,
    start=None,
    start_velocity=None,
    name: str = "",
) -> LongTermResult:
    """Plans the whole task of `scenario` (optionally from another start), with the
    scenario's solver unless `solver` is given."""
    spec = long_term_spec(scenario, start=start, start_velocity=start_velocity)
    form = build_program(spec)
    config = solver or scenario.solver
    result = solve(form, config)
    prog = form.prog
    plan = solution_vector_to_plan(
        form,
        result.z,
        metadata={
            "scenario": name,
            "solver": result.solver,
            "solver_success": result.success,
            "status": result.status,
            "solve_time_s": result.solve_time_s,
            "num_variables": prog.num_vars(),
            "num_constraints": form.num_constraint_rows,
            "cost": result.cost,
            **{f"solver_{k}": v for k, v in result.info.items()},
        },
    )
    violations = check_plan(plan, spec)
    success = bool(result.success and is_feasible(violations))
    plan.metadata["success"] = success
    return LongTermResult(plan, spec, form, result, violations, success)


def plan_summary(res: LongTermResult) -> dict:
    """The figures of a plan, with the keys of `apps/plan.py --summary_json`."""
    plan, spec = res.plan, res.spec
    c = plan.com_position
    # Lateral sway: distance of the CoM from the straight start-target line.
    start = spec.initial_position[:2]
    target = spec.final_position if spec.final_position is not None else c[-1, :2]
    d = np.asarray(target) - start
    n = np.array([-d[1], d[0]]) / max(np.linalg.norm(d), 1e-12)
    sway = np.abs((c[:, :2] - start) @ n)
    knots = spec.schedule.stance_knots()
    heights = np.array([c[k, 2] - plan.footholds[j, 2] for k, j in knots])
    cop = plan.cop()
    cop_offset = np.linalg.norm((cop - plan.foothold_of_sample())[plan.stance, :2], axis=1)
    final_pos = float(np.linalg.norm(c[-1, :2] - target))
    return {
        "solver": res.result.solver,
        "success": res.success,
        "solver_success": res.result.success,
        "status": res.result.status,
        "solve_time_s": res.result.solve_time_s,
        "num_variables": res.form.prog.num_vars(),
        "num_constraints": res.form.num_constraint_rows,
        "num_steps": len(plan.footholds),
        "duration_s": plan.duration,
        "cost": res.result.cost,
        "com_height_min": float(heights.min()),
        "com_height_max": float(heights.max()),
        "lateral_sway_max": float(sway.max()),
        "cop_offset_max": float(cop_offset.max()) if cop_offset.size else 0.0,
        "final_position_error": final_pos,
        "final_velocity_error": float(np.linalg.norm(plan.com_velocity[-1])),
        "smallest_obstacle_clearance": (
            smallest_obstacle_clearance(
                plan.com_position,
                np.concatenate([plan.footholds, supporting_feet(plan.footholds, plan.support_lines).reshape(-1, 3)]),
                spec.obstacles,
            ) if spec.obstacles else None
        ),
        "max_violation": dict(res.violations),
        "tolerance": TOLERANCE,
    }
