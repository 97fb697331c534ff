"""Eq. (8)'s h_min on the horizon's own predicted landings
(scenario.Mpc.predicted_landing_height_min, reactive/landing.py) and the landing's
extra SQP iterations (scenario.Mpc.landing_sqp_iterations): a CoM that the warm start
predicts to touch down falling at v_z sinks at least v_z² / (2 a_max) before Eq. (8)'s
largest upward c̈ stops it (under full physics in step_transition the horizon's second,
straddling landing was predicted at -1.53 m/s and its h_min of 0.40 m slowed the first
take-off to 0.29 m/s against the plan's 0.60)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import SCENARIOS
from test_landing_height_min import C0, FIXED, PREVIOUS, TAU, V0

from drake_locomotion.planning.formulation import build_program
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive import landing
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.reactive.mpc_structures import _QpWriter
from drake_locomotion.scenario import Robot, load_scenario


def test_the_stopping_height_is_what_a_falling_com_keeps():
    robot = Robot()
    for height, vz in ((0.45, -1.5), (0.50, -0.9), (0.60, -0.2), (0.42, 0.3)):
        low = landing.stopping_height_eq8(height, vz, robot)
        assert low <= robot.com_height_min
        # From `height` at v_z, c̈_z = a_max upward stops the CoM above the bound.
        t = max(0.0, -vz) / robot.com_acceleration_max
        least = height + vz * t + 0.5 * robot.com_acceleration_max * t * t
        assert least >= low - 1e-12
    assert landing.stopping_height_eq8(0.45, -1.5, robot) < robot.com_height_min
    assert landing.stopping_height_eq8(0.45, -1.8, robot) < landing.stopping_height_eq8(
        0.45, -1.5, robot
    )


@pytest.fixture(scope="module")
def mpcs():
    out = {}
    for on in (False, True):
        flag = "true" if on else "false"
        text = (
            "{simulation: {plant: multibody}, mpc: {predicted_landing_height_min: "
            f"{flag}, landing_sqp_iterations: 10}}}}"
        )
        scenario = load_scenario(SCENARIOS / "step_transition.yaml", scenario_text=text)
        out[on] = Mpc(scenario, plan_long_term(scenario).plan)
    return out


def _state(mpc, sample=1, measured=True, step=5):
    return replace(
        mpc.initial_state(),
        step=step,
        plan_step=step,
        sample_in_step=sample,
        foothold=FIXED.copy(),
        foothold_measured=measured,
        previous_foothold=PREVIOUS.copy(),
    )


def _spec(mpc):
    state = _state(mpc)
    steps = mpc._horizon_steps(state)
    n = sum(a + b for a, b, *_ in steps)
    dv = np.array([mpc.plan.sample(TAU + (i + 1) * mpc.dt)[1] for i in range(n)])
    return mpc._spec(state, steps, C0, V0, dv, TAU, FIXED), steps


def test_each_predicted_landing_stops_its_plan_touchdown_within_the_bound(mpcs):
    mpc = mpcs[True]
    robot = mpc.scenario.robot
    spec, steps = _spec(mpc)
    assert _spec(mpcs[False])[0].step_height_mins is None  # off: the paper's rows
    lows = spec.step_height_mins
    after = np.array([j > 0 and steps[j - 1][1] > 0 and steps[j][0] > 0 for j in range(len(steps))])
    assert after.any() and np.all(np.isnan(lows[~after]))
    # A CoM landing at the plan's touchdown v_z at robot.com_height_min + the margin,
    # pushed up at Eq. (8)'s a_max, stops no lower than its step's bound; a faster
    # touchdown needs a lower one.
    first = {}
    for k, j in build_program(spec).x.stance_knots():
        first.setdefault(j, k)
    for j in np.flatnonzero(after):
        vz = float(mpc.plan.sample(mpc._step_starts[5 + j])[1][2])
        assert vz < 0.0  # the plan's landing falls
        t_stop = -vz / robot.com_acceleration_max
        least = robot.com_height_min + vz * t_stop + 0.5 * robot.com_acceleration_max * t_stop**2
        assert least >= lows[j] + landing.LANDING_LEG_MARGIN - 1e-9
        assert lows[j] < robot.com_height_min
    faster = landing.predicted_landing_height_mins(spec, steps, np.full(len(steps), -2.0))
    assert np.all(faster[after] < lows[after])
    # The built rows carry the bound on every knot of those steps, the robot's elsewhere.
    form = build_program(spec)
    bounds = form.bindings["com_bounds_eq8"][1].evaluator().lower_bound()
    steps_of = np.array([j for _k, j in form.x.stance_knots()])
    expected = np.where(np.isnan(lows[steps_of]), robot.com_height_min, lows[steps_of])
    np.testing.assert_allclose(bounds, expected)
    # The period writer writes them into a structure built without them, and back.
    strict = replace(spec, step_height_mins=None)
    built = build_program(strict)
    writer = _QpWriter(built)
    S = built.sqp_solver().structure
    assert writer.write(built, spec)
    np.testing.assert_allclose(S.lin_lb[writer.height_rows], expected)
    assert writer.write(built, replace(spec, step_height_mins=np.full(len(steps), np.nan)))
    np.testing.assert_allclose(S.lin_lb[writer.height_rows], robot.com_height_min)


def test_more_sqp_iterations_only_in_a_measured_landings_first_periods(mpcs):
    mpc = mpcs[True]
    base = mpc.solver
    assert landing.landing_solver(mpc, _state(mpc), base).sqp.max_iterations == 10
    # Not measured yet, later in the stance, or a stance after no flight: the solver's.
    assert landing.landing_solver(mpc, _state(mpc, measured=False), base) is base
    late = _state(mpc, sample=landing.LANDING_SQP_SAMPLES)
    assert landing.landing_solver(mpc, late, base) is base
    walking = [j for j in range(1, 5) if mpc._step_layout(j - 1)[1] == 0]
    assert walking
    assert landing.landing_solver(mpc, _state(mpc, step=walking[0]), base) is base
