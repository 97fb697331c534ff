"""Eq. (9) for a pair on two levels (planning/leg_rows.py): measured from d below the
pair's foothold, the same rows as before for a pair on one level, the same leg in
planning/check.py, and the long-term step_transition plan's straddling take-off within
the lower leg's reach."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import SCENARIOS, WALK_FLAT

from drake_locomotion.planning import leg_rows
from drake_locomotion.planning.check import check_plan
from drake_locomotion.planning.constraints import pair_pieces
from drake_locomotion.planning.formulation import build_program
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.problem import long_term_spec
from drake_locomotion.reactive.vector_field import halted_may_replan
from drake_locomotion.scenario import load_scenario


def _straddle_scenario():
    """step_transition under multibody with Eq. 9 for straddling pairs on."""
    return load_scenario(
        SCENARIOS / "step_transition.yaml",
        scenario_text="{simulation: {plant: multibody}, terrain: {straddle_leg_rows: true}}",
    )


def test_the_shift_is_half_the_rise_less_what_the_pitch_lowers_the_hip():
    L = 0.3
    assert leg_rows.level_leg_shift(0.0, L) == 0.0
    # A small rise: the pitch that levels the hips takes it all.
    np.testing.assert_allclose(
        leg_rows.level_leg_shift(0.02, L), 0.01 - L * np.sin(np.arctan2(0.01, L))
    )
    # The step's 0.23 m: the pitch is clipped at the controller's largest.
    d = leg_rows.level_leg_shift(-0.23, L)
    pitch = leg_rows.STRADDLE_TORSO_PITCH
    np.testing.assert_allclose(d, 0.115 - L * np.sin(pitch))
    # The lower hip of a torso at that pitch (the hind one, L behind the CoM) is that
    # much higher above its foot, 0.115 m below the pair's midpoint p, than c above p.
    c, p = np.array([1.2, 0.0, 0.7]), np.array([1.2, 0.0, 0.115])
    hip_z = c[2] - L * np.sin(pitch)
    np.testing.assert_allclose(hip_z - (p[2] - 0.115), (c[2] - p[2]) + d, atol=1e-12)


def test_pairs_on_one_level_keep_the_level_rows():
    spec = long_term_spec(load_scenario(WALK_FLAT))
    form = build_program(spec)
    r = spec.robot
    for binding in form.bindings["leg_length_eq9"]:
        e = binding.evaluator()
        assert not np.any(e.b())
        assert e.lower_bound()[0] == r.leg_length_min**2
        assert e.upper_bound()[0] == r.leg_length_max**2
    assert not np.any(leg_rows.pair_leg_shifts(spec, pair_pieces))


@pytest.fixture(scope="module")
def step_plan():
    scenario = _straddle_scenario()
    result = plan_long_term(scenario)
    assert result.success
    return long_term_spec(scenario), result.plan


def test_a_straddling_pair_row_is_the_leg_from_d_below_its_foothold(step_plan):
    spec, plan = step_plan
    form = build_program(spec)
    d = leg_rows.pair_leg_shifts(spec, pair_pieces)
    straddling = np.flatnonzero(d > 0)
    assert straddling.size == 1  # the pair across the edge (front foot up, hind down)
    rng = np.random.default_rng(3)
    for binding, (_k, j) in zip(form.bindings["leg_length_eq9"], form.x.stance_knots()):
        e = binding.evaluator()
        z = rng.normal(size=6)
        value = 0.5 * z @ e.Q() @ z + e.b() @ z
        leg = leg_rows.leg_vector(z[:3], z[3:], d[j])
        np.testing.assert_allclose(value + d[j] ** 2, leg @ leg, atol=1e-12)
        np.testing.assert_allclose(
            e.upper_bound()[0] + d[j] ** 2, spec.robot.leg_length_max**2, atol=1e-12
        )


def test_the_straddling_take_off_is_within_the_lower_leg_s_reach(step_plan):
    spec, plan = step_plan
    violations = check_plan(plan, spec)
    assert violations["leg_length_eq9"] <= 1e-4
    d = leg_rows.pair_leg_shifts(spec, pair_pieces)
    j = int(np.flatnonzero(d > 0)[0])
    knots = np.flatnonzero(plan.step_of_sample == j)
    k = int(knots[-1]) + 1  # the take-off knot
    c, p = plan.com_position[k], plan.footholds[j]
    lower = np.linalg.norm(leg_rows.leg_vector(c, p, d[j]))
    assert lower <= spec.robot.leg_length_max + 1e-4
    # ... which the level row did not see: from the foothold it is d shorter.
    assert np.linalg.norm(c - p) < lower - 0.5 * d[j]


def test_a_halted_robot_is_re_planned_when_slow_or_halted_long_enough():
    assert halted_may_replan(0.01, 0.0, 0.05, None)
    assert not halted_may_replan(0.5, 10.0, 0.05, None)
    assert not halted_may_replan(0.5, 0.05, 0.05, 0.1)
    assert halted_may_replan(0.5, 0.1, 0.05, 0.1)


def test_off_by_default_every_pair_keeps_the_paper_s_row():
    scenario = load_scenario(SCENARIOS / "step_transition.yaml")
    assert not scenario.terrain.straddle_leg_rows
    spec = long_term_spec(scenario)
    assert not np.any(leg_rows.pair_leg_shifts(spec, pair_pieces))


@pytest.fixture(scope="module")
def straddle_mpc():
    from drake_locomotion.reactive.mpc import Mpc

    scenario = _straddle_scenario()
    return Mpc(scenario, plan_long_term(scenario).plan)


def test_a_straddling_landing_relaxes_the_leg_measured_from_below_the_foothold(straddle_mpc):
    from dataclasses import replace

    mpc = straddle_mpc
    robot = mpc.scenario.robot
    # Standing on the pair straddling the edge (step 5) in its first sample, the
    # feet's midpoint at half the step's height, the CoM low and falling.
    fixed = np.array([1.038, 0.076, 0.115])
    state = replace(
        mpc.initial_state(),
        step=5,
        plan_step=5,
        sample_in_step=1,
        foothold=fixed,
        foothold_measured=True,
    )
    c0, v0 = np.array([1.012, 0.053, 0.504]), np.array([0.286, 0.056, -1.089])
    steps = mpc._horizon_steps(state)
    n = sum(a + b for a, b, *_ in steps)
    dv = np.array([mpc.plan.sample(2.72 + (i + 1) * mpc.dt)[1] for i in range(n)])
    spec = mpc._spec(state, steps, c0, v0, dv, 2.72, fixed)
    d = leg_rows.pair_leg_shifts(spec, pair_pieces)
    assert d[0] > 0.0
    r_first = spec.first_step_leg_length_min
    # The relaxed r_low is what the shifted leg keeps (less the sink and the margin),
    # so the measured CoM meets it at the first knot; from the foothold it would not.
    leg = np.linalg.norm(leg_rows.leg_vector(c0, fixed, d[0]))
    assert r_first < robot.leg_length_min and leg >= r_first
    assert np.linalg.norm(c0 - fixed) < r_first
    form = build_program(spec)
    knots = form.x.stance_knots()
    lows = np.array([b.evaluator().lower_bound()[0] for b in form.bindings["leg_length_eq9"]])
    consts = leg_rows.row_constants(d, knots)
    first = np.array([j == 0 for _k, j in knots])
    np.testing.assert_allclose(lows[first], r_first**2 - consts[first])
    np.testing.assert_allclose(lows[~first], robot.leg_length_min**2 - consts[~first])
    # The MPC's period writes (`_QpWriter`) the same bounds into its QP structure.
    spec.first_step_leg_length_min = 0.9 * r_first
    assert straddle_mpc._write(form, spec)
    writer = form._qp_writer
    lb = form.sqp_solver().structure.quad.lb[writer.first_leg_rows]
    np.testing.assert_allclose(lb, (0.9 * r_first) ** 2 - consts[first])
