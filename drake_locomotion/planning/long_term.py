"""The long-term (offline) plan of a scenario: build, solve, read back, check."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from drake_locomotion.planning.check import (
    TOLERANCE,
    check_plan,
    cop_diagnostics,
    is_feasible,
    smallest_obstacle_clearance,
    stance_knots_of_plan,
    torso_clearances,
)
from drake_locomotion.planning.constraints import pair_pieces, supporting_feet
from drake_locomotion.planning.formulation import (
    Formulation,
    build_program,
    solution_vector_to_plan,
)
from drake_locomotion.planning.plan import Plan
from drake_locomotion.planning.problem import ProblemSpec, long_term_spec
from drake_locomotion.planning.solve import SolveResult, solve
from drake_locomotion.planning.timing import (
    lengthen_short_flights,
    snap_short_flights,
    timing_figures,
)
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
    *,
    from_step: int = 0,
    extra_obstacles=(),
    previous_foothold=None,
    first_foothold=None,
    start_heading=None,
) -> LongTermResult:
    """Plans the task of `scenario` with the scenario's solver unless `solver` is given:
    the whole task by default, or the remaining one (see `long_term_spec`, also for
    `first_foothold` and `start_heading`).

    With vertical cylinders near the start-target line, the initial guess detours around
    each on the side away from its center (`problem.detour_sides`), and
    the guess that passes every such cylinder on the other side is planned too and the
    better plan is kept (`_solve_both_sides`). Both, because the two ways round are not
    mirror images even for a cylinder on the line: the diagonal pair in support while
    passing is fixed by the schedule, and on obstacle_dead_ahead one side costs 40 %
    more than the other and takes the SQP several times the iterations."""
    config = solver or scenario.solver
    kwargs = dict(
        from_step=from_step,
        extra_obstacles=extra_obstacles,
        previous_foothold=previous_foothold,
        first_foothold=first_foothold,
        start_heading=start_heading,
    )
    spec = long_term_spec(scenario, start=start, start_velocity=start_velocity, **kwargs)
    sides = spec.extras["detour_sides"]
    if not any(sides):
        res = _solve_spec(spec, config, name)
        # The retry is the whole task's plan's alone: a closed loop's re-plans (from a
        # measured start) fail or not as before.
        fresh = start is None and from_step == 0 and previous_foothold is None
        if res.success or not fresh or first_foothold is not None:
            return res
        return _retry_with_extra_straddle(res, config, name)
    mirrored = long_term_spec(
        scenario,
        start=start,
        start_velocity=start_velocity,
        sides=[-side for side in sides],
        **kwargs,
    )
    return _solve_both_sides([spec, mirrored], config, name)


def extra_straddle_spec_eq15(spec: ProblemSpec) -> ProblemSpec | None:
    """`spec` with Eq. (15)'s pieces assigned to one more pair straddling a step
    terrain's edge, or None (not a step terrain, or no step whose two feet are both
    guessed on the top). The pieces follow the guessed footholds
    (`constraints.pair_pieces`): the first step guessed with both feet on the top is
    guessed instead at the farthest foothold that still straddles the edge (x = step_x
    - margin + |r_trot,x| / 2, the straddle's box end; halfway from the step before,
    step_transition's retry stalled at 1 mm).

    Why: with the default boxes the guess's one straddling step leaves no room. Its
    neighbours' pairs are held x <= step_x - margin - |r_x| / 2 below and x >= step_x +
    margin + |r_x| / 2 on the top, and Eq. (10) gives two steps l_upp = 0.35 m each:
    0.85 + 2 (0.35) = 1.55 m on step_transition, exactly tight. A heading ψ ≠ 0 (a
    start 1 mm off the target's line) turns the pair's r_trot and Eq. (10)'s frame, and
    for ψ > 0 with pair 0 on both sides the rows are infeasible by 4.2e-5 m (round 19,
    docs/notes/full_physics.md). Two straddling steps have the straddle's 0.5 m box."""
    if spec.terrain.kind != "step" or spec.guess_footholds is None:
        return None
    t = spec.terrain.config
    pieces = pair_pieces(spec)
    on_top = [j for j, pair in enumerate(pieces) if all(np.isfinite(p.x_min) for p in pair)]
    if not on_top or on_top[0] == 0:
        return None
    j = on_top[0]
    half_x = 0.5 * abs(float(spec.support_lines[j][0]))
    guess = np.array(spec.guess_footholds, dtype=float)
    guess[j, 0] = t.step_x - t.step_edge_margin + half_x
    out = dataclasses.replace(spec, guess_footholds=guess)
    if any(np.isfinite(p.x_min) for p in pair_pieces(out)[j]) and any(
        np.isfinite(p.x_max) for p in pair_pieces(out)[j]
    ):
        return out
    return None


def _retry_with_extra_straddle(res: LongTermResult, config: Solver, name: str) -> LongTermResult:
    """A failed whole-task plan on a step terrain planned again with one more pair
    straddling the edge (`extra_straddle_spec_eq15`); the retry is kept if it succeeds,
    else the first result. A plan that succeeds the first time is never retried."""
    spec = extra_straddle_spec_eq15(res.spec)
    if spec is None:
        return res
    retry = _solve_spec(spec, config, name)
    retry.plan.metadata["solve_time_s"] += res.result.solve_time_s
    retry.plan.metadata["extra_straddle_retry"] = True
    return retry if retry.success else res


# SQP iterations each detour guess gets before the better one is chosen [-]: by then
# the two ways round a cylinder have settled into their local optima (their costs
# differ by tens of percent where they differ at all; see plan_long_term).
SCREEN_ITERATIONS = 4


def _solve_both_sides(specs: list[ProblemSpec], config: Solver, name: str) -> LongTermResult:
    """Plans each detour guess of `specs` (two sides round the blocking cylinders) and
    keeps the better: with the sqp solver, each for SCREEN_ITERATIONS iterations, then
    the one with the lower cost among the feasible iterates (the lower violation if
    neither is) is solved on from its iterate (if that fails, a guess that converged in
    the screen is kept); snopt and ipopt solve each in full."""
    if config.name != "sqp":
        results = [_solve_spec(spec, config, name) for spec in specs]
        best = min(results, key=_rank)
        best.plan.metadata["solve_time_s"] = sum(r.result.solve_time_s for r in results)
        best.plan.metadata["detour_attempts"] = len(results)
        return best
    screen = dataclasses.replace(
        config, sqp=dataclasses.replace(config.sqp, max_iterations=SCREEN_ITERATIONS)
    )
    screened = [_solve_spec(spec, screen, name) for spec in specs]
    elapsed = sum(r.result.solve_time_s for r in screened)
    iterations = sum(int(r.result.info.get("iterations", 0)) for r in screened)
    best = min(screened, key=_rank)
    if not best.success:
        lead = best
        best = _solve_spec(lead.spec, config, name, form=lead.form, initial_guess=lead.result.z)
        elapsed += best.result.solve_time_s
        iterations += int(best.result.info.get("iterations", 0))
        done = [r for r in screened if r.success]
        if not best.success and done:
            best = min(done, key=_rank)
    best.plan.metadata.update(
        {"solve_time_s": elapsed, "iterations_total": iterations, "detour_attempts": len(specs)}
    )
    return best


# An iterate this close to feasible is ranked by its cost [family units].
NEARLY_FEASIBLE = 1e-3


def _rank(res: LongTermResult):
    """Nearly feasible (every family within NEARLY_FEASIBLE) before the rest, then the
    lower cost; the rest by their largest violation."""
    worst = max(res.violations.values())
    if np.isfinite(worst) and worst <= NEARLY_FEASIBLE:
        return (0, res.result.cost)
    return (1, worst if np.isfinite(worst) else np.inf)


def plan_remaining(
    scenario: Scenario,
    from_step: int,
    com_position,
    com_velocity,
    extra_obstacles=(),
    previous_foothold=None,
    solver: Solver | None = None,
    name: str = "",
    start_heading=None,
) -> LongTermResult:
    """A re-plan of the remaining task: from the measured CoM position (x, y, z) and
    velocity, over the gait's steps from `from_step` on (a walk -> jump -> walk schedule
    re-planned after step k keeps the jump where it falls in the remaining steps; the
    support pairs keep alternating as in the whole plan), clear of the obstacles the
    planner knows and of `extra_obstacles` (e.g. the ones the MPC has seen). The first
    step's length is measured from `previous_foothold` (by default the ground under the
    CoM). With `start_heading` (the robot's yaw now [rad]) the plan's heading turns
    toward it where the body would start inside a post's rows (`long_term_spec`).
    Step indices of the result count from 0 at `from_step`."""
    return plan_long_term(
        scenario,
        solver=solver,
        start=np.asarray(com_position, dtype=float)[:3],
        start_velocity=np.asarray(com_velocity, dtype=float)[:3],
        name=name,
        from_step=from_step,
        extra_obstacles=extra_obstacles,
        previous_foothold=previous_foothold,
        start_heading=start_heading,
    )


def _solve_spec(
    spec: ProblemSpec, config: Solver, name: str, form=None, initial_guess=None
) -> LongTermResult:
    form = build_program(spec) if form is None else form
    result = solve(form, config, initial_guess=initial_guess)
    if spec.schedule.is_timed:
        result = lengthen_short_flights(form, config, snap_short_flights(form, config, result))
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
            "detour_sides": list(spec.extras.get("detour_sides", [])),
            "from_step": int(spec.extras.get("from_step", 0)),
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
    knots = stance_knots_of_plan(plan)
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
                np.concatenate(
                    [
                        plan.footholds,
                        supporting_feet(plan.footholds, plan.support_lines).reshape(-1, 3),
                    ]
                ),
                spec.obstacles,
            )
            if spec.obstacles
            else None
        ),
        # The torso box's smallest clearance from the obstacles (torso.py), when the
        # scenario keeps it clear (obstacle_avoidance.torso) [m].
        "smallest_torso_clearance": (
            float(torso_clearances(plan, spec).min())
            if spec.torso is not None and spec.obstacles
            else None
        ),
        "max_violation": dict(res.violations),
        **cop_diagnostics(plan, spec),
        "tolerance": TOLERANCE,
        **(
            {"step_timing": timing_figures(plan, spec.robot.nominal_com_height)}
            if spec.schedule.is_timed
            else {}
        ),
    }
