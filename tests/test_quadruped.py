"""The quadruped model, the feet of a point-mass plan, and the whole-body IK."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex, JointIndex

from drake_locomotion.foot_placement import feet_from_plan
from drake_locomotion.planning.plan import Plan
from drake_locomotion.quadruped import (
    FOOT_RADIUS,
    HIP_OFFSETS,
    LEG_NAMES,
    FootTrajectories,
    LegIk,
    add_quadruped,
    standing_joint_angles,
)
from drake_locomotion.scenario import Robot, Terrain
from drake_locomotion.terrain import TerrainModel

FL, FR, HL, HR = range(4)


@pytest.fixture(scope="module")
def leg_ik() -> LegIk:
    return LegIk()


def _flat(x, y):
    return TerrainModel(Terrain()).height(x, y)


def _make_plan(
    num_steps: int,
    samples_per_stance: int,
    samples_per_aerial: int = 0,
    support: str = "diagonal",
    stride: float = 0.2,
    dt: float = 0.05,
) -> Plan:
    """A straight walk along x at CoM height 0.54 m: step j on foothold (stride (j + 1/2), 0,
    0), the CoM moving at constant speed from x = 0."""
    per_step = samples_per_stance + samples_per_aerial
    n = num_steps * per_step
    times = np.arange(n + 1) * dt
    speed = stride / (per_step * dt)
    com = np.zeros((n + 1, 3))
    com[:, 0] = speed * times
    com[:, 2] = 0.54
    vel = np.zeros((n + 1, 3))
    vel[:, 0] = speed
    step_of_sample = np.concatenate(
        [[j] * samples_per_stance + [-1] * samples_per_aerial for j in range(num_steps)]
    ).astype(int)
    footholds = np.zeros((num_steps, 3))
    footholds[:, 0] = stride * (np.arange(num_steps) + 0.5)
    return Plan(
        dt=dt,
        mass=40.0,
        times=times,
        com_position=com,
        com_velocity=vel,
        com_acceleration=np.zeros((n, 3)),
        footholds=footholds,
        step_of_sample=step_of_sample,
        headings=np.zeros(num_steps),
        support_lines=np.zeros((num_steps, 3)),
        supports=[support] * num_steps,
        gait_kinds=["walking_trot" if support == "diagonal" else "pace"] * num_steps,
        initial_foothold=np.array([-0.5 * stride, 0.0, 0.0]),
    )


def _assert_within_limits(plant: MultibodyPlant, q: np.ndarray) -> None:
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    assert np.all(q >= lower - 1e-6), (q - lower).min()
    assert np.all(q <= upper + 1e-6), (upper - q).min()


def test_model_loads_strictly():
    plant = MultibodyPlant(time_step=0.0)
    parser = Parser(plant)
    parser.SetStrictParsing()  # any parser warning becomes an error
    model = add_quadruped(plant, parser)
    plant.Finalize()

    for leg in LEG_NAMES:
        assert plant.HasFrameNamed(f"{leg}_foot", model)
    joints = [plant.get_joint(JointIndex(i)) for i in range(plant.num_joints())]
    revolute = [j for j in joints if j.type_name() == "revolute"]
    assert len(revolute) == 12
    assert plant.num_actuators() == 12
    assert plant.num_positions() == 7 + 12
    actuated = set()
    for i in range(plant.num_actuators()):
        actuator = plant.get_joint_actuator(JointActuatorIndex(i))
        assert actuator.effort_limit() > 0
        actuated.add(actuator.joint().name())
    assert actuated == {j.name() for j in revolute}
    mass = plant.CalcTotalMass(plant.CreateDefaultContext())
    assert 25.0 <= mass <= 45.0

    robot = Robot()
    signs = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]])
    np.testing.assert_allclose(
        HIP_OFFSETS[:, :2], signs * [robot.hip_half_length, robot.hip_half_width]
    )
    for leg, p_BH in zip(LEG_NAMES, HIP_OFFSETS, strict=True):
        X_BH = plant.GetJointByName(f"{leg}_hip_aa", model).frame_on_parent()
        np.testing.assert_allclose(X_BH.GetFixedPoseInBodyFrame().translation(), p_BH)


def test_standing_posture(leg_ik):
    plant = leg_ik.plant
    feet = HIP_OFFSETS.copy()
    feet[:, 2] = 0.0
    q, error = leg_ik.solve([0.0, 0.0, 0.54], 0.0, feet)
    assert error < 1e-3
    _assert_within_limits(plant, q)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    for leg, target in zip(LEG_NAMES, feet, strict=True):
        hip = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(f"{leg}_hip"))
        np.testing.assert_allclose(hip.translation(), target + [0, 0, 0.54], atol=1e-9)
        foot = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(f"{leg}_foot"))
        np.testing.assert_allclose(foot.translation(), target + [0, 0, FOOT_RADIUS], atol=1e-3)
    hip_fe, knee = standing_joint_angles(0.54)
    assert knee < 0.0  # knee bent backward
    np.testing.assert_allclose(
        q[leg_ik.joint_position_indices], np.tile([0.0, hip_fe, knee], (4, 1)), atol=1e-3
    )


def test_straight_walk(leg_ik):
    robot = Robot()
    L, W = robot.hip_half_length, robot.hip_half_width
    plan = _make_plan(num_steps=4, samples_per_stance=4)
    assert plan.num_samples == 16
    traj = feet_from_plan(plan, robot, swing_height=0.08, terrain_height_fn=_flat)
    n = plan.num_samples
    assert traj.feet.shape == (n + 1, 4, 3)
    assert traj.in_stance.shape == (n + 1, 4)
    np.testing.assert_allclose(traj.torso_position, plan.com_position)
    np.testing.assert_allclose(traj.torso_yaw, 0.0)

    # Stance feet at p^f ± half the pair's offset: pair 0 = (FR, HL), pair 1 = (FL, HR).
    for k in range(n):
        j = plan.step_of_sample[k]
        p = plan.footholds[j]
        if j % 2 == 0:
            expected = {FR: p + [L, -W, 0], HL: p - [L, -W, 0]}
        else:
            expected = {FL: p + [L, W, 0], HR: p - [L, W, 0]}
        assert set(np.flatnonzero(traj.in_stance[k])) == set(expected)
        for leg, p_expected in expected.items():
            np.testing.assert_allclose(traj.feet[k, leg], p_expected, atol=1e-2)
    # Before the first step the swing pair stands under its hips around the initial
    # foothold; at the end all four feet stand.
    for leg in (FL, HR):
        np.testing.assert_allclose(
            traj.feet[0, leg], plan.initial_foothold + HIP_OFFSETS[leg] * [1, 1, 0]
        )
    assert traj.in_stance[n].all()
    np.testing.assert_allclose(traj.feet[n, :, 2], 0.0, atol=1e-12)

    # Swing feet above the terrain, lifted between touchdowns, and moving smoothly.
    swinging = ~traj.in_stance
    assert np.all(traj.feet[swinging][:, 2] >= -1e-12)
    lifted = swinging[1:-1] & swinging[:-2] & swinging[2:]
    assert np.all(traj.feet[1:-1][lifted][:, 2] > 0.03)
    assert np.max(traj.feet[:, :, 2]) <= 0.08 + 1e-9
    assert np.max(np.linalg.norm(np.diff(traj.feet, axis=0), axis=2)) < 0.2

    leg_ik.reset()
    q_traj, errors, unreachable = leg_ik.solve_trajectory(traj)
    assert q_traj.shape == (n + 1, leg_ik.plant.num_positions())
    assert unreachable == []
    assert errors.max() < 1e-2
    for q in q_traj:
        _assert_within_limits(leg_ik.plant, q)


def test_pace_and_aerial_phases():
    robot = Robot()
    L = robot.hip_half_length
    plan = _make_plan(num_steps=3, samples_per_stance=3, samples_per_aerial=2, support="same_side")
    traj = feet_from_plan(plan, robot, swing_height=0.1, terrain_height_fn=_flat)
    for k in range(plan.num_samples):
        j = plan.step_of_sample[k]
        if j < 0:
            assert not traj.in_stance[k].any()
            continue
        front, hind = (FL, HL) if j % 2 == 0 else (FR, HR)
        assert set(np.flatnonzero(traj.in_stance[k])) == {front, hind}
        np.testing.assert_allclose(traj.feet[k, front], plan.footholds[j] + [L, 0, 0])
        np.testing.assert_allclose(traj.feet[k, hind], plan.footholds[j] - [L, 0, 0])
    # Inside a flight (knots after lift-off and before touchdown) every foot is lifted.
    aerial = plan.step_of_sample < 0
    inside = np.flatnonzero(aerial[1:] & aerial[:-1]) + 1
    assert len(inside) == 3
    assert np.all(traj.feet[inside, :, 2] > 0.03)


def test_unreachable_foot_is_reported(leg_ik):
    feet = np.tile(HIP_OFFSETS * [1, 1, 0], (3, 1, 1))
    torso = np.tile([0.0, 0.0, 0.54], (3, 1))
    # Knot 1: the front-left foot 1.5 m ahead of its hip.
    feet[1, FL] = torso[1] + HIP_OFFSETS[FL] + [1.5, 0.0, 0.0]
    traj = FootTrajectories(
        times=np.array([0.0, 0.05, 0.1]),
        feet=feet,
        torso_position=torso,
        torso_yaw=np.zeros(3),
        in_stance=np.ones((3, 4), dtype=bool),
    )
    leg_ik.reset()
    q_traj, errors, unreachable = leg_ik.solve_trajectory(traj)
    assert unreachable == [(1, "front_left")]
    assert errors[1, FL] > 0.5
    assert errors[[0, 2]].max() < 1e-3
    for q in q_traj:
        _assert_within_limits(leg_ik.plant, q)
