"""A re-plan does not change what the feet are doing: the new plan starts on the support
pair that stands (`vector_field_system.from_step_with_pair`), the MPC's clock keeps the
stance in progress (`Mpc.carried_state`), and the whole-body controller puts the pair
the MPC planned on the ground (`quadruped_controller._horizon_first_pair`), also when
the re-plan's pairs alternate from an odd step of the gait."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
from helpers import WALK_FLAT, copy_plan

from drake_locomotion.reactive.mpc import Mpc, MpcState
from drake_locomotion.scenario import load_scenario
from drake_locomotion.systems.quadruped_controller import _horizon_first_pair
from drake_locomotion.systems.vector_field_system import (
    from_step_with_pair,
    stance_pair_after,
)

# walk -> jump -> walk: steps 0-3 walk, step 4 the jump, steps 5-8 walk.
_SEGMENTS = (
    "{gait: {segments: [{kind: walking_trot, steps: 4, stance_duration: 0.5},"
    " {kind: flying_trot, steps: 1, stance_duration: 0.4, aerial_duration: 0.2},"
    " {kind: walking_trot, steps: 4, stance_duration: 0.5}]}}"
)


def _clock(parity, sample, stance=10, aerial=0, step=0):
    return SimpleNamespace(
        parity=parity,
        sample_in_step=sample,
        stance_samples=stance,
        aerial_samples=aerial,
        step=step,
    )


def test_the_replan_starts_on_the_standing_pair_within_the_gait_segment():
    walk = load_scenario(WALK_FLAT)
    assert from_step_with_pair(walk, 5, None) == 5
    assert from_step_with_pair(walk, 5, 1) == 5
    # One more step of the same segment rather than a swap of the pairs mid-stride.
    assert from_step_with_pair(walk, 5, 0) == 4
    assert from_step_with_pair(walk, 0, 1) == 1
    jump = load_scenario(WALK_FLAT, scenario_text=_SEGMENTS)
    # The jump is a segment of its own: it is not repeated nor skipped for a pair.
    assert from_step_with_pair(jump, 4, 1) == 4
    # The first step after it moves forward, inside its own segment.
    assert from_step_with_pair(jump, 5, 0) == 6
    for from_step in range(9):
        for pair in (0, 1):
            moved = from_step_with_pair(jump, from_step, pair)
            assert abs(moved - from_step) <= 1
            assert moved % 2 == pair or moved == from_step


def test_the_pair_the_mpc_stands_on_when_it_takes_up_the_replan():
    assert stance_pair_after(None) is None
    assert stance_pair_after(SimpleNamespace(clock=None)) is None
    assert stance_pair_after(SimpleNamespace(clock=_clock(1, 3))) == 1
    # At the step's last sample the next period is the next step, on the other pair.
    assert stance_pair_after(SimpleNamespace(clock=_clock(1, 9))) == 0
    assert stance_pair_after(SimpleNamespace(clock=_clock(0, 7, stance=6, aerial=2))) == 1


def test_the_controller_stands_on_the_pair_the_mpc_planned():
    # A plan played back (no clock): pairs by the run's step count.
    assert _horizon_first_pair(SimpleNamespace(first_step=3, clock=None)) == 1
    # After a re-plan from an odd gait step the MPC's step 0 is pair 1.
    assert _horizon_first_pair(SimpleNamespace(first_step=0, clock=_clock(1, 0, step=0))) == 1
    # A fallback follows an older horizon (first step 3) with the clock at step 4.
    assert _horizon_first_pair(SimpleNamespace(first_step=3, clock=_clock(0, 2, step=4))) == 1


@pytest.fixture(scope="module")
def walk_mpc(walk_flat_sqp):
    scenario = load_scenario(WALK_FLAT)
    sim = dataclasses.replace(scenario.simulation, plant="multibody")
    return Mpc(dataclasses.replace(scenario, simulation=sim), walk_flat_sqp.plan)


def test_the_mpc_keeps_the_stance_in_progress_across_a_replan(walk_mpc, walk_flat_sqp):
    mpc = walk_mpc
    foothold = np.array([0.8, 0.15, 0.0])
    old = MpcState(
        step=4,
        plan_step=4,
        sample_in_step=6,
        foothold=foothold,
        previous_foothold=np.array([0.6, 0.1, 0.0]),
        foothold_measured=True,
    )
    stance = mpc.stance_of(old)
    assert stance[1] == 0  # step 4 of a plan from step 0
    same = copy_plan(walk_flat_sqp.plan)
    same.metadata["from_step"] = 4
    other = copy_plan(walk_flat_sqp.plan)
    other.metadata["from_step"] = 5
    try:
        mpc.reset(same)
        carried = mpc.carried_state(old, stance)
        assert carried.step == 0 and carried.sample_in_step == 6
        np.testing.assert_array_equal(carried.foothold, foothold)
        assert carried.foothold_measured
        # The first solve from it keeps that foothold and leaves 4 stance samples.
        _state, solution = mpc.solve(
            carried,
            np.array([0.8, 0.14, 0.54]),
            np.zeros(3),
            np.zeros((mpc.horizon_samples, 3)),
            0.0,
        )
        assert solution.success, solution.status
        np.testing.assert_allclose(solution.current_foothold, foothold, atol=1e-6)
        sos = np.asarray(solution.horizon.step_of_sample)
        assert int(np.sum(sos == 0)) == 4
        # The new plan's first step on the other pair: a fresh start.
        mpc.reset(other)
        fresh = mpc.carried_state(old, stance)
        assert fresh.sample_in_step == 0 and fresh.foothold is None
        # Not in a stance (sample 0: the step's foothold is still free): a fresh start.
        mpc.reset(same)
        assert (
            mpc.carried_state(dataclasses.replace(old, sample_in_step=0), stance).foothold is None
        )
    finally:
        mpc.reset(walk_flat_sqp.plan)
