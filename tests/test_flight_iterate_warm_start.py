"""The MPC's warm start through a jump's periods (opt-in, `scenario.Mpc`):
`flight_elastic_iterate_warm_start` (a failed real-time period of a horizon with a
flight, its QPs elastic, leaves its iterate as the next period's warm start, not the
last applied solution, which grows older by one period at each failure),
`flight_elastic_carry` (a flight horizon keeps the solver's elastic carry) and
`guess_step_after_flight_from_plan` (the landing's foothold after the horizon's flight
guessed on the long-term plan's p_j, not the solves' own). Under full physics
step_transition lands its first flight on a straddle (2.75 s) and the solves' guess of
the next landing (step 6) stayed on a second straddle at the step box's end, 1.36-1.45
m, where the plan has it on the top at 1.55 m."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from helpers import SCENARIOS, spy_mpc_sqp_options

from drake_locomotion.planning.constraints import pair_pieces
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.reactive.mpc_spec import first_step_after_flight
from drake_locomotion.scenario import load_scenario

# step_transition under full physics at 2.75 s (main 56e08e7): the straddling landing's
# second sample, FL on the top and HR below the edge, the reference time 0.15 s behind.
FIXED, C0, V0, TAU = [1.107, 0.038, 0.115], [1.064, 0.034, 0.581], [0.394, 0.055, -1.266], 2.601


@pytest.fixture(scope="module")
def plan_and_scenario():
    scenario = load_scenario(
        SCENARIOS / "step_transition.yaml", scenario_text="{simulation: {plant: multibody}}"
    )
    return scenario, plan_long_term(scenario).plan


def _mpc(scenario, plan, **options) -> Mpc:
    return Mpc(replace(scenario, mpc=replace(scenario.mpc, **options)), plan)


def _landed(mpc, last=None, fixed=FIXED):
    state = replace(
        mpc.initial_state(),
        step=5,
        plan_step=5,
        sample_in_step=1,
        foothold=np.array(fixed),
        foothold_measured=True,
        last=last,
    )
    steps = mpc._horizon_steps(state)
    n = sum(a + b for a, b, *_ in steps)
    desired = np.array([mpc.plan.sample(TAU + (i + 1) * mpc.dt)[1] for i in range(n)])
    return state, steps, desired


def test_the_step_after_a_flight_is_the_one_that_follows_the_first_aerial_step():
    assert first_step_after_flight([(7, 6), (8, 6), (3, 0)]) == 1
    assert first_step_after_flight([(0, 4), (8, 0), (3, 0)]) == 1
    assert first_step_after_flight([(5, 0), (8, 6), (3, 0)]) == 2
    assert first_step_after_flight([(5, 0), (8, 0), (3, 0)]) is None
    assert first_step_after_flight([(5, 0), (8, 0), (3, 6)]) is None  # no step after it


def test_the_landing_after_the_flight_is_guessed_on_the_plans_top(plan_and_scenario):
    scenario, plan = plan_and_scenario
    top = plan.footholds[6][2]
    assert top > plan.footholds[5][2] > 0  # step 5 straddles the edge, step 6 is on the top
    # A straddle landed 5 cm past the plan's step 5. (At 2.75 s it landed 9 cm short of
    # it, 1.107 m: Eq. (10)'s box, 0.35 m ahead, and the edge band then hold no foothold
    # with both feet on the top, and every guess of step 6 straddles; from the plan's
    # own step 5 the plan's step 6 is at the box's end and on the band's border.) The
    # last applied solution (the long-term plan's arrays standing in for one) has step
    # 6 on a second straddle.
    fixed = np.array(plan.footholds[5], dtype=float) + (0.05, 0.0, 0.0)
    straddle = np.array(plan.footholds, dtype=float)
    straddle[6] = (1.45, 0.12, 0.115)
    horizon = SimpleNamespace(
        footholds=straddle, accelerations_at=plan.accelerations_at, metadata={}
    )
    last = SimpleNamespace(horizon=horizon, first_step=0, time=TAU)
    guesses, pieces = {}, {}
    for on in (False, True):
        mpc = _mpc(scenario, plan, guess_step_after_flight_from_plan=on)
        state, steps, desired = _landed(mpc, last)
        assert [s[:2] for s in steps] == [(7, 6), (8, 6), (3, 0)]
        spec = mpc._spec(state, steps, np.array(C0), np.array(V0), desired, TAU, fixed)
        guesses[on] = np.asarray(spec.guess_footholds)
        pieces[on] = [(a.z0, b.z0) for a, b in pair_pieces(spec)][1]
    # Off: the solution's straddle (its pair across the edge, half the top's height).
    assert min(pieces[False]) < top == pytest.approx(max(pieces[False]))
    # On: the plan's step 6 offset to the measured CoM, both feet on the top (Eq. 15).
    offset = np.asarray(C0) - plan.sample(TAU)[0]
    assert pieces[True] == pytest.approx((top, top))
    assert guesses[True][1, 0] > guesses[False][1, 0]
    assert abs(guesses[True][1, 1] - (plan.footholds[6][1] + offset[1])) < 1e-9
    # The measured foothold and the step after the landing are the solution's either way
    # (within the mm Eq. (10)'s lateral bound moves the last one by from the new landing).
    np.testing.assert_allclose(guesses[True][[0, 2]], guesses[False][[0, 2]], atol=1e-3)


def test_a_failed_elastic_flight_period_leaves_its_iterate_as_the_warm_start(
    plan_and_scenario,
):
    scenario, plan = plan_and_scenario
    kept = {}
    for on in (False, True):
        mpc = _mpc(scenario, plan, flight_elastic_iterate_warm_start=on)
        state, steps, desired = _landed(mpc)
        out, solution = mpc.solve(state, np.array(C0), np.array(V0), desired, TAU, t=2.75)
        # Six real-time iterations from the flight do not reach the landed program.
        assert not solution.success and out.consecutive_failures == 1
        kept[on] = out.iterate
    assert kept[False] is None  # the next period shifts the last applied solution
    iterate = kept[True]
    assert iterate is not None and not iterate.success
    # The iterate starts at the measured CoM, stands on the measured foothold and
    # has the horizon's flight (a physical warm start for the next period).
    np.testing.assert_allclose(iterate.horizon.com_position[0], C0, atol=1e-6)
    np.testing.assert_allclose(iterate.horizon.footholds[0], FIXED, atol=1e-6)
    assert (iterate.horizon.step_of_sample < 0).any()


def test_a_flight_horizon_keeps_the_elastic_carry_only_with_the_option(
    plan_and_scenario, monkeypatch
):

    scenario, plan = plan_and_scenario
    assert scenario.mpc.solver.sqp.real_time_elastic_carry > 0  # the MPC's default carries
    used = spy_mpc_sqp_options(monkeypatch)
    for on in (False, True):
        mpc = _mpc(scenario, plan, flight_elastic_carry=on)
        state, _steps, desired = _landed(mpc)
        mpc.solve(state, np.array(C0), np.array(V0), desired, TAU, t=2.75)
    off, on = used
    # A horizon with a flight starts its QPs at the hard rows either way.
    assert not off.elastic_start and not on.elastic_start
    assert off.real_time_elastic_carry == 0
    assert on.real_time_elastic_carry == scenario.mpc.solver.sqp.real_time_elastic_carry
