"""A whole-task plan on a step terrain from a start 1 mm off the target's line (round 19,
helper planfix): with the guess's one straddling pair the rows of Eq. (10) and the
edge's boxes of Eq. (15) leave no room at heading 0, and at the small heading a shifted
start gives they are infeasible; the retry with one more straddling pair
(`long_term.extra_straddle_spec_eq15`) has room and plans."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from helpers import ROOT
from scipy.optimize import linprog

from drake_locomotion.planning.check import TOLERANCE
from drake_locomotion.planning.constraints import pair_pieces, step_length_bounds
from drake_locomotion.planning.long_term import (
    _solve_spec,
    extra_straddle_spec_eq15,
    plan_long_term,
)
from drake_locomotion.planning.problem import long_term_spec
from drake_locomotion.point_mass import heading_frame
from drake_locomotion.scenario import load_scenario

SHIFTED = "{task: {start: [0.0, -0.001]}}"


def _spec(name: str, text: str):
    scenario = load_scenario(ROOT / "scenarios" / f"{name}.yaml", name, text)
    return scenario, long_term_spec(scenario)


def _room_eq10_eq15(spec) -> float:
    """The largest s such that the footholds' xy meet Eq. (10)'s rows and Eq. (15)'s
    edge boxes with every bound tightened by s [m] (an LP over the footholds' x, y and
    s; negative: the rows are infeasible by that much)."""
    n = len(spec.schedule.steps)
    lbs, ubs = step_length_bounds(SimpleNamespace(num_steps=n), spec)
    half = 0.5 * np.asarray(spec.support_lines)
    a_ub, b_ub, i = [], [], 0

    def row(coef, bound):
        a_ub.append(np.append(coef, 1.0))
        b_ub.append(bound)

    for j in range(n):
        for e in heading_frame(spec.headings[j]):
            coef = np.zeros(2 * n)
            coef[2 * j : 2 * j + 2] = e
            if j > 0:
                coef[2 * j - 2 : 2 * j] = -e
            row(coef, ubs[i])
            row(-coef, -lbs[i])
            i += 1
        p_plus, p_minus = pair_pieces(spec)[j]
        lo = max(p_plus.x_min - half[j, 0], p_minus.x_min + half[j, 0])
        hi = min(p_plus.x_max - half[j, 0], p_minus.x_max + half[j, 0])
        coef = np.zeros(2 * n)
        coef[2 * j] = 1.0
        if np.isfinite(hi):
            row(coef, hi)
        if np.isfinite(lo):
            row(-coef, -lo)
    cost = np.zeros(2 * n + 1)
    cost[-1] = -1.0
    bounds = [(None, None)] * (2 * n) + [(None, 1.0)]
    res = linprog(cost, A_ub=np.array(a_ub), b_ub=np.array(b_ub), bounds=bounds)
    assert res.status == 0, res.message
    return float(res.x[-1])


@pytest.mark.parametrize("name", ["step_transition", "step_walk"])
def test_one_straddle_is_infeasible_at_a_1mm_shift_and_two_have_room(name):
    _, spec = _spec(name, SHIFTED)
    assert spec.headings[0] > 0.0  # toward the target, 1 mm to the left
    # The guess's pieces: one straddling pair between the levels; Eq. (10)'s forward
    # bound and the edge's boxes are exactly tight at heading 0, infeasible by ~4e-5 m
    # at the shifted start's heading (4.2e-4 rad).
    room = _room_eq10_eq15(spec)
    assert -1e-4 < room < -TOLERANCE, room
    retry = extra_straddle_spec_eq15(spec)
    assert retry is not None
    straddles = [
        j
        for j, (a, b) in enumerate(pair_pieces(retry))
        if np.isfinite(a.x_min) != np.isfinite(b.x_min)
    ]
    assert len(straddles) == 2 and straddles[1] == straddles[0] + 1, straddles
    assert _room_eq10_eq15(retry) > 0.01


def test_no_retry_spec_off_a_step_terrain():
    _, spec = _spec("step_walk", "{terrain: {kind: flat}}")
    assert extra_straddle_spec_eq15(spec) is None


@pytest.mark.slow
def test_step_walk_plans_from_a_1mm_shifted_start():
    scenario, spec = _spec("step_walk", SHIFTED)
    first = _solve_spec(spec, scenario.solver, "first")
    assert not first.success  # the guess's pieces alone: Eq. (10) violated
    assert first.violations["step_length_eq10"] > TOLERANCE
    res = plan_long_term(scenario)
    assert res.success, res.result.status
    assert res.plan.metadata.get("extra_straddle_retry")
    assert max(res.violations.values()) <= TOLERANCE, res.violations
