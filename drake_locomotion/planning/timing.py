"""Free timing after the solve (scenario.StepTiming): flights too short to be flights
snapped to zero, and the figures of a plan's timing."""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_locomotion.gait import SNAP_FLIGHT
from drake_locomotion.planning.check import stance_knots_of_plan, step_durations
from drake_locomotion.planning.formulation import Formulation
from drake_locomotion.planning.plan import Plan
from drake_locomotion.planning.solve import SolveResult, solve
from drake_locomotion.scenario import Solver

__all__ = ["SNAP_FLIGHT", "lengthen_short_flights", "snap_short_flights", "timing_figures"]


def snap_short_flights(form: Formulation, config: Solver, result: SolveResult) -> SolveResult:
    """Holds every free aerial phase of `result` shorter than SNAP_FLIGHT at zero length
    and solves again from `result` (its solve time and iterations added on). Keeps
    `result` when there is none, or when the snapped program does not solve (its bounds
    are then restored)."""
    if (free := _free_intervals(form, result)) is None:
        return result
    phases, x, h = free
    short = [
        f
        for f, ph in enumerate(phases)
        if ph.aerial and 0.0 < ph.num_samples * h[f] < SNAP_FLIGHT and ph.interval_min == 0.0
    ]
    if not short:
        return result
    binding = form.bindings["timing"][0]
    box = binding.evaluator()
    lo, hi = box.lower_bound().copy(), box.upper_bound().copy()
    snapped_hi = hi.copy()
    snapped_hi[short] = 0.0
    box.set_bounds(lo, snapped_hi)
    z0 = result.z.copy()
    z0[[x.ih(f) for f in short]] = 0.0
    _refresh(form, config, binding)
    again = solve(form, config, initial_guess=z0)
    if not again.success:
        box.set_bounds(lo, hi)
        _refresh(form, config, binding)
        return result
    info = dict(again.info)
    info["iterations"] = int(result.info.get("iterations", 0)) + int(info.get("iterations", 0))
    info["snapped_flights"] = len(short)
    return dataclasses.replace(
        again, solve_time_s=result.solve_time_s + again.solve_time_s, info=info
    )


def lengthen_short_flights(form: Formulation, config: Solver, result: SolveResult) -> SolveResult:
    """Every free aerial phase of `result` that flies (longer than SNAP_FLIGHT) but
    shorter than its `flight_min` (StepTiming.flight_duration_min) gets that minimum as
    its lower bound, n h >= flight_min, and the program is solved again from `result`
    with those flights at their minimum (solve time and iterations added on). The
    optimizer still decides which steps fly; a step that flies is at least that long.
    Returns `result` when no flight is short; the new solve (successful or not: the
    plan's checks report it) otherwise, with the bounds kept."""
    if (free := _free_intervals(form, result)) is None:
        return result
    phases, x, h = free
    short = [
        f
        for f, ph in enumerate(phases)
        if ph.aerial
        and ph.flight_min > 0.0
        and SNAP_FLIGHT <= ph.num_samples * h[f] < ph.flight_min - 1e-9
    ]
    if not short:
        return result
    binding = form.bindings["timing"][0]
    box = binding.evaluator()
    lo, hi = box.lower_bound().copy(), box.upper_bound().copy()
    z0 = result.z.copy()
    for f in short:
        least = min(phases[f].flight_min / phases[f].num_samples, hi[f])
        lo[f] = least
        z0[x.ih(f)] = least
    box.set_bounds(lo, hi)
    _refresh(form, config, binding)
    again = solve(form, config, initial_guess=z0)
    info = dict(again.info)
    info["iterations"] = int(result.info.get("iterations", 0)) + int(info.get("iterations", 0))
    info["lengthened_flights"] = len(short)
    return dataclasses.replace(
        again, solve_time_s=result.solve_time_s + again.solve_time_s, info=info
    )


def _free_intervals(form: Formulation, result: SolveResult):
    """(the free phases, the variable layout, each phase's sample interval h in
    `result`), or None when the program has no free durations."""
    phases = form.spec.schedule.free_phases
    if not phases or not form.bindings.get("timing"):
        return None
    x = form.x
    return phases, x, result.z[[x.ih(f) for f in range(len(phases))]]


def _refresh(form: Formulation, config: Solver, binding) -> None:
    if config.name == "sqp":
        form.sqp_solver().refresh([binding])


def timing_figures(plan: Plan, nominal_leg: float) -> dict:
    """Per step its stance and aerial durations [s], the steps that fly (at least
    SNAP_FLIGHT), the plan's
    duration [s] and its largest leg compression: the nominal leg length (the nominal CoM
    height) less the shortest ||c_k - p^f_j|| over stance knots [m]."""
    stance, aerial = step_durations(plan)
    knots = stance_knots_of_plan(plan)
    legs = np.array([np.linalg.norm(plan.com_position[k] - plan.footholds[j]) for k, j in knots])
    return {
        "duration_s": plan.duration,
        "stance_duration_s": stance.tolist(),
        "aerial_duration_s": aerial.tolist(),
        # A flight shorter than SNAP_FLIGHT is not one (lengthen_short_flights' re-solve
        # may leave such; the closed loop's whole samples drop them).
        "flight_steps": [int(j) for j in np.flatnonzero(aerial >= SNAP_FLIGHT)],
        "leg_length_min": float(legs.min()) if legs.size else float("nan"),
        "leg_compression_max": float(nominal_leg - legs.min()) if legs.size else float("nan"),
    }
