"""A plan whose step durations were decisions (scenario.StepTiming), made ready for the
closed loop: the MPC samples at the fixed interval T, so the plan is solved again with
fixed timing at its solved durations rounded to whole samples of T, warm-started from
the free plan at the same phase of each step."""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_locomotion.planning.check import step_durations
from drake_locomotion.planning.long_term import LongTermResult, _solve_spec
from drake_locomotion.planning.plan import Plan
from drake_locomotion.planning.problem import ProblemSpec, long_term_spec
from drake_locomotion.scenario import Gait, GaitSegment, Scenario


def solved_timing_gait(gait: Gait, plan: Plan, dt: float) -> Gait:
    """The gait of `plan`'s solved durations with fixed timing: one segment per step,
    its stance and aerial durations those of the plan (`check.step_durations`) rounded
    to whole samples of `dt` (a stance at least one sample), its kind the plan's, and
    flying_trot for a walking_trot step the optimizer made fly (a walking_trot step with
    a flight is a flying trot step). Raises ValueError when the plan's steps are not the
    gait's."""
    stance, aerial = step_durations(plan)
    total = sum(seg.steps for seg in gait.segments)
    if len(stance) != total:
        raise ValueError(f"the plan has {len(stance)} steps, the gait {total}")
    segments = []
    for j, kind in enumerate(plan.gait_kinds):
        n_stance = max(1, int(round(stance[j] / dt)))
        n_aerial = int(round(aerial[j] / dt))
        if n_aerial and kind == "walking_trot":
            kind = "flying_trot"
        segments.append(
            GaitSegment(
                kind=kind, steps=1, stance_duration=n_stance * dt, aerial_duration=n_aerial * dt
            )
        )
    return dataclasses.replace(gait, segments=segments)


def phase_bounds(times: np.ndarray, step_of_sample: np.ndarray) -> np.ndarray:
    """The knot times at which each step's stance begins, ends and its flight ends, in
    order (a schedule's or a plan's), shape (3 S,) [s]."""
    t = np.asarray(times, dtype=float)
    sos = np.asarray(step_of_sample, dtype=int)
    out = []
    for j in range(int(sos.max()) + 1):
        ks = np.flatnonzero(sos == j)
        nxt = np.flatnonzero(sos == j + 1)
        out += [t[ks[0]], t[ks[-1] + 1], t[nxt[0]] if nxt.size else t[ks[-1] + 1]]
    return np.array(out)


def warm_start_at_phase(spec: ProblemSpec, plan: Plan) -> ProblemSpec:
    """`spec` with its guess from `plan` at the same phase of each step: a knot a
    fraction of the way through a stance or flight of `spec`'s schedule takes the CoM
    position the plan has the same fraction through the same phase; footholds the
    plan's. Same number of steps."""
    new_t = spec.schedule.times
    new_b = phase_bounds(new_t, spec.schedule.step_of_sample)
    old_b = phase_bounds(plan.times, plan.step_of_sample)
    # Piecewise-linear in each phase; a zero-length phase maps to its instant.
    old_t = np.interp(new_t, new_b, old_b)
    guess = np.column_stack(
        [np.interp(old_t, plan.times, plan.com_position[:, i]) for i in range(3)]
    )
    guess[0] = spec.initial_position
    feet = np.asarray(plan.footholds, dtype=float).copy()
    return dataclasses.replace(spec, guess_positions=guess, guess_footholds=feet)


def plan_at_solved_timing(scenario: Scenario, plan: Plan, name: str = "") -> tuple:
    """(the scenario with `solved_timing_gait`, its LongTermResult): the long-term
    program with fixed timing at `plan`'s solved durations, from the same start, warm
    started from `plan` (`warm_start_at_phase`)."""
    fixed = dataclasses.replace(scenario, gait=solved_timing_gait(scenario.gait, plan, plan.dt))
    spec = warm_start_at_phase(long_term_spec(fixed), plan)
    result: LongTermResult = _solve_spec(spec, fixed.solver, name)
    return fixed, result
