"""The MPC takes each step's gait from where the robot is along the long-term plan, not
from how many steps it has taken (reactive/mpc.py, `Mpc.progress_step`): a robot late
by more than half a step repeats the gait of the step it is on, and one pushed far back
before a planned jump walks on to the jump's place instead of jumping early."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import SCENARIOS

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario

JUMP = SCENARIOS / "jump_after_push.yaml"


@pytest.fixture(scope="module")
def jump():
    scenario = load_scenario(JUMP)
    return scenario, plan_long_term(scenario).plan


def _first_flight(support, times, positions):
    """(time, CoM x) of the first sample in flight."""
    k = int(np.flatnonzero(np.asarray(support) < 0)[0])
    return float(times[k]), float(positions[k, 0])


def test_a_late_robot_repeats_the_gait_of_the_step_it_is_on(jump):
    scenario, plan = jump
    mpc = Mpc(scenario, plan)
    kinds = plan.gait_kinds
    last_walk = kinds.index("flying_trot") - 1
    start = float(np.flatnonzero(plan.step_of_sample == last_walk + 1)[0] * plan.dt)
    dt = plan.dt
    # Step `last_walk + 1` of the run ends the walking steps by count, but the robot's
    # place along the plan decides: on time it jumps, late it walks one more step.
    state = replace(mpc.initial_state(), step=last_walk, plan_step=last_walk)
    assert mpc.progress_step(state, start - dt) == last_walk + 1
    assert mpc.progress_step(state, start - 0.4) == last_walk
    # Ahead of the plan it does not skip a planned step.
    assert mpc.progress_step(state, start + 1.0) == last_walk + 1
    # The horizon of a late robot: a walking step now, the jump after it.
    late = replace(state, step=last_walk + 1, plan_step=last_walk)
    steps = mpc._horizon_steps(late)
    assert steps[0][2] == "walking_trot" and steps[0][1] == 0
    assert steps[1][2] == "flying_trot" and steps[1][1] > 0
    # Pairs keep alternating by count.
    assert steps[0][4] == (last_walk + 1) % 2


@pytest.mark.slow
def test_a_robot_delayed_by_a_push_jumps_where_the_plan_jumps(jump):
    from drake_locomotion.simulation import run

    scenario, plan = jump
    result = run(scenario, plan, progress=False)
    assert result.success, result.termination
    k = int(np.flatnonzero(plan.step_of_sample < 0)[0])
    t_plan, x_plan = float(plan.times[k]), float(plan.com_position[k, 0])
    t_run, x_run = _first_flight(result.support, result.times, result.com_position)
    step = scenario.robot.step_forward_max
    # The push made it late by more than a step at the planned jump ...
    assert t_run - t_plan > 0.5
    # ... and it took off where the plan does, not a step or more before.
    assert abs(x_run - x_plan) < 0.25 * step, (x_run, x_plan)
