"""The MPC's warm-start footholds from the long-term plan by step
(`scenario.Mpc.guess_foothold_of_step`, `warm_footholds.plan_foothold_of_step`): in a
horizon with a flight each foothold the guess takes from the plan is the plan's p_j of
the same step j, not the one in use at the reference time of the step's middle. Under
full physics step_transition's reference time lagged 0.15 s behind the MPC's clock at
the straddling landing (2.75 s), the middle of the horizon's last step fell in the
plan's flight before it, and that step was guessed on the foothold of the step before:
a 0.10 m flight where the plan flies 0.23 m; the real-time SQP failed there."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import SCENARIOS

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.reactive.warm_footholds import plan_foothold_of_step, reference_foothold
from drake_locomotion.scenario import load_scenario


@pytest.fixture(scope="module")
def plan_and_scenario():
    scenario = load_scenario(
        SCENARIOS / "step_transition.yaml", scenario_text="{simulation: {plant: multibody}}"
    )
    return scenario, plan_long_term(scenario).plan


def _mpc(scenario, plan, on: bool) -> Mpc:
    mpc_options = replace(scenario.mpc, guess_foothold_of_step=on)
    return Mpc(replace(scenario, mpc=mpc_options), plan)


def _spec(mpc, step, sample, fixed, c0, v0, tau):
    state = replace(
        mpc.initial_state(),
        step=step,
        plan_step=step,
        sample_in_step=sample,
        foothold=np.array(fixed, dtype=float),
        foothold_measured=True,
    )
    steps = mpc._horizon_steps(state)
    n = sum(a + b for a, b, *_ in steps)
    dv = np.array([mpc.plan.sample(tau + (i + 1) * mpc.dt)[1] for i in range(n)])
    return steps, mpc._spec(state, steps, np.array(c0), np.array(v0), dv, tau, np.array(fixed))


def test_the_plans_foothold_of_a_step_is_its_own_even_in_the_flight_before_it(
    plan_and_scenario,
):
    _scenario, plan = plan_and_scenario
    # A time in the flight before step 7: the foothold in use is step 6's.
    starts = np.flatnonzero(np.diff(plan.step_of_sample) != 0) + 1
    first_of_7 = int(np.flatnonzero(plan.step_of_sample == 7)[0])
    t = (first_of_7 - 1) * plan.dt
    assert plan.step_of_sample[first_of_7 - 1] < 0 and starts.size
    np.testing.assert_allclose(reference_foothold(plan, t), plan.footholds[6])
    np.testing.assert_allclose(plan_foothold_of_step(plan, 7, t), plan.footholds[7])
    # Past the plan's last step: the reference time's foothold.
    last = len(plan.footholds)
    np.testing.assert_allclose(plan_foothold_of_step(plan, last, t), reference_foothold(plan, t))


def test_the_straddling_landings_last_step_is_guessed_one_flight_ahead(plan_and_scenario):
    scenario, plan = plan_and_scenario
    # step_transition under full physics at 2.75 s (main 56e08e7): the straddling
    # landing's second sample, the reference time 0.15 s behind the clock.
    fixed, c0, v0, tau = [1.107, 0.038, 0.115], [1.064, 0.034, 0.581], [0.394, 0.055, -1.266], 2.601
    guesses = {}
    for on in (False, True):
        steps, spec = _spec(_mpc(scenario, plan, on), 5, 1, fixed, c0, v0, tau)
        assert [s[:2] for s in steps] == [(7, 6), (8, 6), (3, 0)]
        guesses[on] = np.asarray(spec.guess_footholds)
    robot = scenario.robot
    plan_flight = plan.footholds[7][0] - plan.footholds[6][0]
    assert plan_flight > 0.2
    # Off: the last step (7) guessed on the plan's step 6, far short of a flight.
    off = guesses[False][2, 0] - guesses[False][1, 0]
    assert off < 0.5 * plan_flight
    # On: the plan's own step 7, offset to the measured CoM (the step before's guess
    # is held 0.35 m from the landing, short of the plan's): at least the plan's flight
    # length from the step before's guess, within Eq. (10)'s forward bound.
    offset = np.asarray(c0) - plan.sample(tau)[0]
    np.testing.assert_allclose(guesses[True][2, :2], plan.footholds[7][:2] + offset[:2])
    on = guesses[True][2, 0] - guesses[True][1, 0]
    assert plan_flight <= on <= robot.step_forward_max + 1e-9
    # The steps before are the same either way.
    np.testing.assert_allclose(guesses[True][:2], guesses[False][:2])


def test_a_walking_horizon_is_unchanged(plan_and_scenario):
    scenario, plan = plan_and_scenario
    # A walking stance early in the run (step 1): no flight in the horizon.
    foothold = plan.footholds[1]
    c0 = plan.sample(0.7)[0]
    v0 = plan.sample(0.7)[1]
    out = []
    for on in (False, True):
        steps, spec = _spec(_mpc(scenario, plan, on), 1, 2, foothold, c0, v0, 0.7)
        assert all(s[1] == 0 for s in steps)
        out.append(np.asarray(spec.guess_footholds))
    np.testing.assert_array_equal(out[0], out[1])
