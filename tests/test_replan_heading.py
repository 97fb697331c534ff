"""A long-term re-plan from a robot halted beside a post (issue 12): the plan's heading
turns from the direction to the target toward the robot's yaw when the body envelope
turned to the target would start inside the post's torso rows (Eq. 16 for the body,
`problem.start_clear_heading_eq16`), and the re-plan from such a state succeeds."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest
from helpers import SCENARIOS

from drake_locomotion.planning.check import TOLERANCE, torso_clearances
from drake_locomotion.planning.long_term import plan_remaining
from drake_locomotion.planning.problem import (
    START_ROW_MARGIN,
    long_term_spec,
    scenario_torso,
    start_clear_heading_eq16,
)
from drake_locomotion.scenario import Obstacle, load_scenario
from drake_locomotion.systems.vector_field_system import heading_at
from drake_locomotion.torso import box_clearance, row_clearance, sample_offsets

# The CoM state obstacle_target's multibody run with mpc.last_step_guess_full_middle
# halted in beside the post at (1.0, 0.25), 8.4 s in (benchmarks/replan_halted_probe.py):
# every re-plan turned to the target from there ran into the SQP's iteration limit and
# the run gave up. The robot's yaw is the first plan's heading, start (0, 0) to target.
HALTED = np.array([0.9393, -0.223, 0.5405])
HALTED_VELOCITY = np.array([0.014, 0.0221, -0.004])
ROBOT_HEADING = math.atan2(0.5, 3.5)
# Where main's run of the same case halted and re-planned, 20 cm farther from the post.
HALTED_FAR = np.array([0.926, -0.43, 0.5404])


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(
        SCENARIOS / "obstacle_target.yaml", scenario_text="{simulation: {plant: multibody}}"
    )


def _plan_torso(scenario):
    torso = scenario_torso(scenario)
    margin = scenario.obstacle_avoidance.torso_plan_margin
    return dataclasses.replace(torso, post_margin=margin)


def _direction(start, scenario) -> float:
    d = np.asarray(scenario.task.target, dtype=float) - start[:2]
    return math.atan2(d[1], d[0])


def test_row_clearance_is_the_programs_rows(scenario):
    """Non-negative exactly where every sampled row of the box holds, and there the
    whole box is clear (the rows imply the exact clearance)."""
    torso = _plan_torso(scenario)
    post = scenario.obstacles[0]
    P = np.asarray(post.center)
    rng = np.random.default_rng(3)
    for psi in (0.0, 0.14, 0.9):
        offsets, radius = sample_offsets(torso, post, psi)
        for c in P + rng.uniform(-0.7, 0.7, size=(300, 2)):
            rows_hold = bool(np.all(np.linalg.norm(P - offsets - c, axis=1) >= radius))
            value = row_clearance(torso, post, c, psi)
            assert (value >= 0.0) == rows_hold
            exact = box_clearance(torso, post, np.array([[c[0], c[1], 0.5]]), psi)[0]
            if value >= 0.0:
                assert exact >= -1e-12


def test_the_halted_robot_turned_to_the_target_starts_inside_the_post_rows(scenario):
    """The cause: at the direction to the target the box's side is inside the rows at
    the start, which the first knot, one sample later, cannot leave; the heading chosen
    lies between that direction and the robot's yaw and clears them by the margin, at
    the start and one sample on at the start velocity."""
    torso = _plan_torso(scenario)
    post = scenario.obstacles[0]
    direction = _direction(HALTED, scenario)
    assert row_clearance(torso, post, HALTED, direction) < 0.0
    dt = scenario.planner.sample_interval
    psi = start_clear_heading_eq16(
        torso, [post], HALTED, HALTED_VELOCITY, dt, direction, ROBOT_HEADING
    )
    assert ROBOT_HEADING <= psi < direction
    for q in (HALTED, HALTED + dt * HALTED_VELOCITY):
        assert row_clearance(torso, post, q, psi) >= START_ROW_MARGIN


def test_a_clear_start_keeps_the_direction_to_the_target(scenario):
    """Away from the post, without the robot's yaw or without a body box (a point
    mass's plan), the heading is the direction to the target, bit for bit."""
    torso = _plan_torso(scenario)
    post = scenario.obstacles[0]
    v = np.zeros(3)
    far = _direction(HALTED_FAR, scenario)
    assert start_clear_heading_eq16(torso, [post], HALTED_FAR, v, 0.05, far, ROBOT_HEADING) == far
    near = _direction(HALTED, scenario)
    assert start_clear_heading_eq16(torso, [post], HALTED, v, 0.05, near, None) == near
    assert start_clear_heading_eq16(None, [post], HALTED, v, 0.05, near, ROBOT_HEADING) == near
    bar = Obstacle(kind="horizontal", center=[1.0, 0.6], radius=0.05, security_radius=0.1)
    assert start_clear_heading_eq16(torso, [bar], HALTED, v, 0.05, near, ROBOT_HEADING) == near
    spec = long_term_spec(
        scenario, start=HALTED_FAR, start_velocity=v, from_step=5, start_heading=ROBOT_HEADING
    )
    assert np.all(spec.headings == far)


def test_a_replan_from_the_robot_halted_beside_the_post_succeeds(scenario):
    """The remaining task from the halted state: solved, every family within the
    check's tolerance (the body box clear of the post at every knot included), from the
    measured CoM, ending at the target."""
    res = plan_remaining(
        scenario, 4, HALTED, HALTED_VELOCITY, start_heading=ROBOT_HEADING, name="halted"
    )
    assert res.success, res.violations
    assert np.all(torso_clearances(res.plan, res.spec) >= -TOLERANCE)
    np.testing.assert_allclose(res.plan.com_position[0], HALTED)
    np.testing.assert_allclose(res.plan.com_velocity[0], HALTED_VELOCITY)
    end = res.plan.com_position[-1, :2] - np.asarray(scenario.task.target)
    assert np.all(np.abs(end) <= scenario.task.final_position_tolerance + TOLERANCE)  # a box
    assert ROBOT_HEADING <= res.plan.headings[0] < _direction(HALTED, scenario)


def test_heading_at_reads_the_old_plans_step_in_progress():
    """The yaw handed to the re-plan: the heading of the step the robot is on, in a
    flight the step's before it."""
    sos = np.array([0, 0, 0, -1, 1, 1, 1, -1, -1, 2, 2])
    plan = SimpleNamespace(dt=0.05, step_of_sample=sos, headings=np.array([0.1, 0.2, 0.3]))
    for k in range(len(sos)):
        last = max(sos[: k + 1])
        assert heading_at(plan, (k + 0.5) * plan.dt) == [0.1, 0.2, 0.3][last]
