"""A halted robot in a gait with flights cannot stop between them; with
mpc.replan_at_landing it is re-planned at its next touchdown (`landed_after`), on the
foothold it landed on (`long_term_spec(first_foothold=...)`), and the MPC's failed
periods report the clock of now (`FallbackControl._fallback`), so the rules that read
the clock see the sample the robot is at."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
from helpers import WALK_FLAT, copy_plan

from drake_locomotion.planning.check import check_plan
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.reactive.vector_field import halted_may_replan
from drake_locomotion.scenario import load_scenario
from drake_locomotion.systems.vector_field_system import (
    LANDING_SAMPLES,
    VectorFieldSystem,
    landed_after,
)

_FLYING = (
    "{gait: {segments: [{kind: flying_trot, steps: 4, stance_duration: 0.4,"
    " aerial_duration: 0.3}]}, task: {target: [1.0, 0.0]}}"
)


def _clock(sample, stance=8, aerial=6):
    return SimpleNamespace(
        sample_in_step=sample, stance_samples=stance, aerial_samples=aerial, step=1, parity=1
    )


def test_a_landed_robot_is_re_planned_whatever_its_speed():
    # Moving, halted a moment ago, no replan_moving_after: only the landing re-plans.
    assert not halted_may_replan(0.5, 0.05, 0.05, None, standing=True)
    assert halted_may_replan(0.5, 0.05, 0.05, None, standing=True, landed=True)
    # Slow enough: re-planned as before, landed or not.
    assert halted_may_replan(0.01, 0.0, 0.05, None, landed=False)


def test_landed_is_the_first_samples_of_a_stance_a_flight_follows():
    # The period after the solution's is at samples 1..LANDING_SAMPLES of the stance.
    for sample in range(LANDING_SAMPLES):
        assert landed_after(SimpleNamespace(clock=_clock(sample)))
    # Later in the stance (the CoM rises to the take-off), in the flight: not landed.
    for sample in range(LANDING_SAMPLES, 14):
        assert not landed_after(SimpleNamespace(clock=_clock(sample)))
    # A walking step (no flight follows its stance) can come to a stop: never "landed".
    assert not landed_after(SimpleNamespace(clock=_clock(0, stance=10, aerial=0)))
    assert not landed_after(SimpleNamespace(clock=None))


@pytest.fixture(scope="module")
def flying():
    scenario = load_scenario(scenario_text=_FLYING)
    return scenario, plan_long_term(scenario, name="flying_trot").plan


def test_the_replan_from_a_touchdown_stands_on_the_measured_foothold(flying):
    scenario, plan = flying
    sos = np.asarray(plan.step_of_sample)
    # The first touchdown: a stance sample after an aerial one, with the CoM falling.
    k = next(i for i in range(1, len(sos)) if sos[i] >= 0 and sos[i - 1] < 0)
    step = int(sos[k])
    c, v = plan.com_position[k].copy(), plan.com_velocity[k].copy()
    assert v[2] < -0.5
    # The robot landed 2 cm across and 1 cm behind the plan's foothold, 0.1 s late.
    foothold = plan.footholds[step] + np.array([-0.01, 0.02, 0.0])
    c[0] -= 0.05
    result = plan_long_term(
        scenario, start=c, start_velocity=v, from_step=step, first_foothold=foothold
    )
    assert result.success, result.plan.metadata
    replan = result.plan
    np.testing.assert_allclose(replan.footholds[0], foothold, atol=1e-6)
    np.testing.assert_allclose(replan.com_position[0], c, atol=1e-6)
    violations = check_plan(replan, result.spec)
    assert violations["fixed_foothold_eq11"] < 1e-6
    assert violations["leg_length_eq9"] < 1e-3, violations
    # The new plan's first stance turns the fall round on that foothold: the CoM's
    # vertical velocity is upward before the stance ends.
    first = np.flatnonzero(np.asarray(replan.step_of_sample) == 0)
    assert replan.com_velocity[first[-1], 2] > 0.0


def test_a_failed_period_reports_the_clock_of_now():
    scenario = load_scenario(WALK_FLAT)
    sim = dataclasses.replace(scenario.simulation, plant="multibody")
    scenario = dataclasses.replace(scenario, simulation=sim)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    state = mpc.initial_state()
    c, v = plan.com_position[0].copy(), np.zeros(3)
    desired = np.zeros((mpc.horizon_samples, 3))
    state, solution = mpc.solve(state, c, v, desired, 0.0)
    assert solution.success, solution.status
    state, _ = mpc.solve(state, c, v, desired, mpc.dt, t=mpc.dt)
    # Two periods later a solve fails: the fallback follows the last horizon, and its
    # clock says the sample the robot is at, not the one the last solution was made at.
    _new, failed = mpc.failure(state, "test", 0.0, 2 * mpc.dt, 2 * mpc.dt, v, c)
    assert not failed.success
    assert failed.clock.step == state.step
    assert failed.clock.sample_in_step == state.sample_in_step


@dataclasses.dataclass
class _Result:
    """What the vector field reads of a `LongTermResult`."""

    success: bool
    plan: object
    violations: dict


def _system(flying, planner):
    scenario, plan = flying
    scenario = dataclasses.replace(
        scenario, mpc=dataclasses.replace(scenario.mpc, replan_at_landing=True)
    )
    system = VectorFieldSystem(scenario, plan, 12, plan.dt, planner=planner)
    return system, system.get_state(system.CreateDefaultContext())


def test_the_landing_replan_stands_on_the_landed_and_the_take_off_feet(flying):
    _scenario, plan = flying
    calls = []

    def planner(scenario, **kwargs):
        calls.append(kwargs)
        return SimpleNamespace(success=True, plan=copy_plan(plan))

    system, state = _system(flying, planner)
    x = np.concatenate([plan.com_position[15], plan.com_velocity[15]])
    landed, took_off = np.array([0.5, 0.02, 0.0]), np.array([0.3, -0.01, 0.0])
    new = system._replan(state, x, 1.0, 1.0, 1, landed, took_off)
    assert new.mode == "track" and new.replans == 1
    np.testing.assert_array_equal(calls[0]["first_foothold"], landed)
    np.testing.assert_array_equal(calls[0]["previous_foothold"], took_off)
    assert new.plan.metadata["stance_from_landing"]
    # A re-plan that is not from a landing is the paper's: no foothold is imposed.
    system._replan(state, x, 1.0, 1.0, 1)
    assert "first_foothold" not in calls[-1]


@pytest.mark.parametrize("violation, taken", [(0.0, True), (1e-3, False)])
def test_a_feasible_landing_replan_at_the_iteration_limit_is_taken(flying, violation, taken):
    _scenario, plan = flying

    def planner(scenario, **kwargs):
        return _Result(False, copy_plan(plan), {"leg_length_eq9": violation})

    system, state = _system(flying, planner)
    x = np.concatenate([plan.com_position[15], plan.com_velocity[15]])
    new = system._replan(state, x, 1.0, 1.0, 1, np.array([0.5, 0.0, 0.0]))
    assert (new.replans == 1) == taken
    assert (new.replan_failures == 1) == (not taken)
