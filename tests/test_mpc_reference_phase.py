"""The MPC's reference velocity follows its own contact clock in a horizon with flights
(reactive/mpc.py, `Mpc._clock_phase_shift_xy`): the vector field's reference is the
plan's velocity at the projection's time τ, which for a robot behind the path lags the
clock; a flying trot's planned speed dips in each stance, and unshifted the reference
asked for that dip at the push-off (jump_slope under multibody: take-off speeds 0.53,
0.36, 0.07 m/s against the plan's 0.55). The shift is made under full physics only (on
the point mass step_transition's loop falls with it)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import SCENARIOS

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario


def _mpc(name, plant="multibody"):
    scenario = load_scenario(
        SCENARIOS / f"{name}.yaml", scenario_text=f"{{simulation: {{plant: {plant}}}}}"
    )
    return Mpc(scenario, plan_long_term(scenario).plan)


@pytest.fixture(scope="module")
def jump():
    return _mpc("jump_slope")


def _reference(mpc, state, tau):
    """spec.reference_velocity of a solve at long-term time tau, with the plan's own
    velocity from tau on as the vector field's sequence (no convergence part)."""
    steps = mpc._horizon_steps(state)
    n = sum(a + b for a, b, *_ in steps)
    t_k = tau + (np.arange(n) + 1) * mpc.dt
    plan_v = np.array([mpc.plan.sample(t)[1] for t in t_k])
    c0, v0 = mpc.plan.sample(tau)[:2]
    spec = mpc._spec(state, steps, c0, v0, plan_v, tau, None)
    return np.asarray(spec.reference_velocity)


def _clock_state(mpc, step, sample):
    return replace(mpc.initial_state(), step=step, plan_step=step, sample_in_step=sample)


def test_a_late_robot_gets_the_push_off_speed_of_its_clock(jump):
    mpc = jump
    step, sample = 2, 3
    t_clock = float(mpc._step_starts[step]) + sample * mpc.dt
    state = _clock_state(mpc, step, sample)
    on_time = _reference(mpc, state, t_clock)
    late = _reference(mpc, state, t_clock - 0.15)
    # Where the clock pushes off (the end of the step's stance), the late robot is asked
    # for the plan's push-off speed, as the robot on time is, not the stance dip that
    # lies 0.15 s earlier on the plan.
    n_stance = mpc._step_layout(step)[0] - sample
    k = n_stance - 1
    np.testing.assert_allclose(late[:, :2], on_time[:, :2], atol=1e-9)
    dip = mpc.plan.sample(t_clock - 0.15 + (k + 1) * mpc.dt)[1][0]
    assert on_time[k, 0] > dip + 0.1


def test_walking_horizons_keep_the_vector_field_reference():
    mpc = _mpc("walk_flat")
    state = _clock_state(mpc, 2, 3)
    t_clock = float(mpc._step_starts[2]) + 3 * mpc.dt
    tau = t_clock - 0.15
    steps = mpc._horizon_steps(state)
    n = sum(a + b for a, b, *_ in steps)
    plan_v = np.array([mpc.plan.sample(tau + (i + 1) * mpc.dt)[1] for i in range(n)])
    np.testing.assert_allclose(_reference(mpc, state, tau)[:, :2], plan_v[:, :2], atol=1e-12)


def test_the_point_mass_keeps_the_vector_field_reference_in_flight_horizons():
    mpc = _mpc("jump_slope", plant="point_mass")
    step, sample = 2, 3
    t_clock = float(mpc._step_starts[step]) + sample * mpc.dt
    tau = t_clock - 0.15
    state = _clock_state(mpc, step, sample)
    steps = mpc._horizon_steps(state)
    assert any(n_ae > 0 for _n_st, n_ae, *_ in steps)
    n = sum(a + b for a, b, *_ in steps)
    plan_v = np.array([mpc.plan.sample(tau + (i + 1) * mpc.dt)[1] for i in range(n)])
    np.testing.assert_allclose(_reference(mpc, state, tau)[:, :2], plan_v[:, :2], atol=1e-12)
