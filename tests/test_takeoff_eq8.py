"""Eq. (8) per phase (`planner.takeoff_rows.acceleration_eq8`, `..._in_mpc`,
`takeoff_rows.takeoff_upper_eq8`): on the samples of a stance that ends in a flight from
a pair across two levels, c̈_z's upper bound is the legs' a_leg instead of Eq. (8)'s
a_max; every other bound of Eq. (8) is the paper's. With it, the paper's 0.3 s flights
of step_transition plan with the take-off rows (the lower leg within reach at the
take-off), by pushing harder than a_max on the straddle."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from helpers import ROOT, STEP_TOP, StepTerrainStub, takeoff_then_top_steps

from drake_locomotion.gait import aerial_spans
from drake_locomotion.planning import takeoff_rows
from drake_locomotion.planning.check import check_plan
from drake_locomotion.planning.constraints import acceleration_bounds_eq8
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.scenario import Robot, TakeoffRows, load_scenario

STEP_FILE = ROOT / "scenarios" / "step_transition.yaml"
L = Robot().hip_half_length
HALF = np.array([L, 0.1, 0.0])
TOP = STEP_TOP
A_LEG = 27.0
# The paper's timing (0.3 s flights), round 9's straddle rows, the take-off rows.
PAPER_ROWS = "terrain: {straddle_leg_rows: true}, planner: {takeoff_rows: {acceleration: %s%s}}"


def _horizon(rows, first_on_top: bool = False):
    """A stub horizon: a straddling (or, `first_on_top`, level) take-off stance at samples
    0-2, 2 aerial samples, then a stance on the top at samples 4-8 with no flight after."""

    steps = takeoff_then_top_steps()
    stance = np.array([True, True, False, False, True, True, True, True])
    first = [1.2 + (0.6 if first_on_top else 0.0), 0.0, 0.5 * TOP]
    return SimpleNamespace(
        takeoff_rows=None,
        takeoff_eq8=rows,
        terrain=StepTerrainStub(),
        schedule=SimpleNamespace(steps=steps, stance=stance, num_samples=8),
        guess_footholds=np.array([first, [1.9, 0.0, TOP]]),
        support_lines=np.array([2 * HALF, 2 * HALF]),
        headings=np.zeros(2),
        robot=Robot(),
    )


def test_only_the_straddling_takeoff_stance_gets_a_leg():
    rows = TakeoffRows(acceleration=A_LEG, acceleration_eq8=True)
    spec = _horizon(rows)
    amax = spec.robot.com_acceleration_max
    lb, ub = acceleration_bounds_eq8(spec, takeoff_rows.takeoff_upper_eq8(spec))
    np.testing.assert_array_equal(ub[:2, 2], A_LEG)  # the push
    np.testing.assert_array_equal(ub[4:, 2], amax)  # the landing stance keeps Eq. (8)
    np.testing.assert_array_equal(ub[[0, 1, 4, 5, 6, 7], :2], amax)  # horizontal: Eq. (8)
    np.testing.assert_array_equal(lb[[0, 1], 2], GRAVITY[2])  # f_z >= 0
    np.testing.assert_array_equal(lb[2:4], [GRAVITY, GRAVITY])  # aloft: c̈ = g
    np.testing.assert_array_equal(ub[2:4], [GRAVITY, GRAVITY])
    # Off (None), and a take-off from a level pair with straddle_only: the paper's bounds.
    plain = acceleration_bounds_eq8(spec)
    assert plain[1][0, 2] == amax
    for other in (_horizon(None), _horizon(rows, first_on_top=True)):
        bounds = acceleration_bounds_eq8(other, takeoff_rows.takeoff_upper_eq8(other))
        np.testing.assert_array_equal(bounds[0], plain[0])
        np.testing.assert_array_equal(bounds[1], plain[1])


def _straddling(res):
    """Per straddling take-off: (stance samples, take-off knot, hind leg at take-off with
    the rows' 2° pitch, from the robot's geometry)."""
    plan, terrain = res.plan, res.spec.terrain
    sos = np.asarray(plan.step_of_sample)
    out = []
    for k_to, _end in aerial_spans(sos):
        j = int(sos[k_to - 1])
        feet = plan.footholds[j] + np.array([[1.0, 1.0, 0.0], [-1.0, -1.0, 0.0]]) * (
            0.5 * plan.support_lines[j]
        )
        feet[:, 2] = terrain.height(feet[:, 0], feet[:, 1])
        if abs(feet[0, 2] - feet[1, 2]) < 1e-6:
            continue
        pitch = np.radians(TakeoffRows().torso_pitch_deg)
        hip = plan.com_position[k_to] - np.array(
            [L * np.cos(pitch), 0.5 * (feet[0, 1] - feet[1, 1]), L * np.sin(pitch)]
        )
        out.append((np.flatnonzero(sos == j), k_to, float(np.linalg.norm(hip - feet[1]))))
    return out


@pytest.fixture(scope="module")
def paper_plan():
    text = "{" + PAPER_ROWS % (A_LEG, ", acceleration_eq8: true") + "}"
    return plan_long_term(load_scenario(STEP_FILE, "step_transition", text))


def test_the_papers_flights_plan_within_reach_by_pushing_at_a_leg(paper_plan):
    res = paper_plan
    assert res.success, res.violations
    plan, amax = res.plan, res.spec.robot.com_acceleration_max
    takeoffs = _straddling(res)
    assert takeoffs, "the plan crosses the edge on a straddling pair"
    a, c, v = plan.com_acceleration, plan.com_position, plan.com_velocity
    pushed = np.zeros(len(a), dtype=bool)
    for samples, k_to, hind in takeoffs:
        assert hind <= TakeoffRows().reach + 1e-3  # the lower leg within reach
        assert plan.times[k_to + 1] - plan.times[k_to] > 0  # a flight follows
        assert a[samples, 2].max() <= A_LEG + 1e-6
        assert a[samples, 2].max() > amax + 1.0  # the push beyond Eq. (8)'s a_max
        knots = np.append(samples, k_to)
        low = knots[np.argmin(c[knots, 2])]
        # The stroke from the stance's lowest CoM at a_leg gives the take-off's v_z.
        assert v[k_to, 2] ** 2 <= v[low, 2] ** 2 + 2 * A_LEG * (c[k_to, 2] - c[low, 2]) + 1e-6
        pushed[samples] = True
    stance = plan.stance & ~pushed
    assert np.abs(a[stance]).max() <= amax + 1e-6  # Eq. (8) everywhere else
    assert res.violations["acceleration_eq8"] <= 1e-6
    # The check measures against the same bound: without it the push is a violation.
    res.spec.takeoff_eq8 = None
    try:
        assert check_plan(plan, res.spec)["acceleration_eq8"] > 1.0
    finally:
        res.spec.takeoff_eq8 = TakeoffRows(acceleration=A_LEG, acceleration_eq8=True)


def test_off_by_default():
    scenario = load_scenario(STEP_FILE, "step_transition", "{planner: {takeoff_rows: {}}}")
    rows = scenario.planner.takeoff_rows
    assert not rows.acceleration_eq8 and not rows.acceleration_eq8_in_mpc
    from drake_locomotion.planning.problem import takeoff_eq8_rows

    assert takeoff_eq8_rows(rows, in_mpc=False) is None
    assert takeoff_eq8_rows(rows, in_mpc=True) is None


@pytest.mark.slow
def test_the_mpcs_takeoff_horizons_get_a_leg_without_the_reach_rows():
    """acceleration_eq8_in_mpc: every MPC horizon whose straddling take-off stance is in
    it has c̈_z <= a_leg on that stance's samples in its built program, a_max on every
    other stance sample, and no reach rows (those come with in_mpc only)."""
    from drake_locomotion.reactive.mpc import Mpc

    text = (
        "{" + PAPER_ROWS % (A_LEG, ", acceleration_eq8: true, acceleration_eq8_in_mpc: true") + "}"
    )
    scenario = load_scenario(STEP_FILE, "step_transition", text)
    mpc = Mpc(scenario, plan_long_term(scenario).plan)
    raised = 0
    for form in mpc._cache.values():
        assert not form.bindings.get("takeoff_reach_eq9")
        spec = form.spec
        amax = spec.robot.com_acceleration_max
        ub = form.bindings["acceleration_eq8"][0].evaluator().upper_bound().reshape(-1, 3)
        stance = spec.schedule.stance
        pushed = np.zeros(len(stance), dtype=bool)
        for s in takeoff_rows.takeoff_stances(spec, spec.takeoff_eq8):
            pushed[s.first_sample : s.end_sample] = True
            assert abs(s.rise) > 0.1  # a straddle
        np.testing.assert_array_equal(ub[pushed, 2], A_LEG)
        np.testing.assert_array_equal(ub[stance & ~pushed, 2], amax)
        raised += int(pushed.any())
    assert raised > 0
