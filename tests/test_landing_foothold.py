"""The landing solve of a flight (`reactive.landing_foothold`): the point-foot stance
has no moment about the feet's line, is the inverted pendulum across it, and the
solved line offset gives the target take-off velocity across the line; the impact of
a rigid body; a swing through a flight arcs at `flight_swing_height`."""

import types

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_locomotion.multibody_world import add_multibody_quadruped
from drake_locomotion.reactive.landing_foothold import (
    ballistic_state,
    impact_velocity_change,
    landing_line_offset,
    line_frame,
    line_moment,
    point_foot_stance,
    raibert_line_offset,
)
from drake_locomotion.scenario import load_scenario
from drake_locomotion.systems.controller_gains import ControllerGains
from drake_locomotion.systems.quadruped_controller import QuadrupedController
from drake_locomotion.terrain import TerrainModel

G = 9.81


def test_ballistic_state_is_free_fall():
    c, v = ballistic_state([0.1, 0.2, 0.6], [0.5, -0.1, 1.2], 0.3, G)
    np.testing.assert_allclose(c, [0.25, 0.17, 0.6 + 0.36 - 0.5 * G * 0.09])
    np.testing.assert_allclose(v, [0.5, -0.1, 1.2 - G * 0.3])


def test_stance_has_zero_moment_about_a_sloped_line():
    # A diagonal pair on a 5 degree slope: the feet at different heights, the plan's
    # acceleration with a part across the line that the feet cannot give.
    slope = np.tan(np.radians(5.0))
    feet = np.array([[0.3, 0.15, 0.3 * slope], [-0.1, -0.2, -0.1 * slope]])
    acc = np.array([[0.4, 0.3, 2.0], [0.2, -0.5, 4.0], [0.0, 0.1, 6.0]])
    cs, _, a = point_foot_stance([0.12, 0.02, 0.55], [0.5, 0.1, -0.6], feet, acc, 0.1, G)
    moments = [line_moment(c, ai, feet, G) for c, ai in zip(cs[:-1], a)]
    np.testing.assert_allclose(moments, 0.0, atol=1e-9)
    # The plan's acceleration along the line's horizontal direction and vertically is
    # kept; only the part across the line changes.
    _, n = line_frame(feet)
    sub = a.shape[0] // len(acc)
    planned = np.repeat(acc, sub, axis=0)
    np.testing.assert_allclose(a[:, 2], planned[:, 2])
    along = np.cross([0.0, 0.0, 1.0], n)
    np.testing.assert_allclose(a @ along, planned @ along, atol=1e-12)


def test_stance_steps_are_semi_implicit_euler():
    # The returned states are the integration's: v_{j+1} = v_j + h a_j, then
    # c_{j+1} = c_j + h v_{j+1}, with h the sample's length over its steps; no
    # acceleration gives no step (shapes (1, 3), (1, 3), (0, 3)).
    feet = np.array([[0.25, 0.15, 0.0], [-0.15, -0.15, 0.0]])
    acc = np.array([[0.3, -0.2, 1.0], [0.0, 0.4, -2.0]])
    c0, v0 = np.array([0.05, 0.02, 0.5]), np.array([0.4, 0.1, -0.3])
    cs, vs, a = point_foot_stance(c0, v0, feet, acc, 0.05, G, step=0.01, foot_radius=0.02)
    assert cs.shape == vs.shape == (11, 3) and a.shape == (10, 3)
    np.testing.assert_allclose(vs[1:], vs[:-1] + 0.01 * a, atol=1e-15)
    np.testing.assert_allclose(cs[1:], cs[:-1] + 0.01 * vs[1:], atol=1e-15)
    np.testing.assert_array_equal(cs[0], c0)
    cs, vs, a = point_foot_stance(c0, v0, feet, np.zeros((0, 3)), 0.05, G)
    assert cs.shape == vs.shape == (1, 3) and a.shape == (0, 3)


def lip_offset(d_dot0, v_target, height, duration):
    """The distance d0 of the CoM from a level line at touchdown (constant height h)
    whose pendulum d'' = g d / h leaves with d'(T) = v_target."""
    w = np.sqrt(G / height)
    return (v_target - d_dot0 * np.cosh(w * duration)) / (w * np.sinh(w * duration))


@pytest.mark.parametrize("v_across", [0.15, -0.1, 0.0])
def test_solved_offset_is_the_pendulum_closed_form(v_across):
    # Level feet, the plan's acceleration with no vertical part: the stance is the
    # linear inverted pendulum across the line, whose take-off velocity has a closed
    # form. The solve must move the line to the offset that form gives.
    feet = np.array([[0.25, 0.15, 0.0], [-0.15, -0.15, 0.0]])
    _, n = line_frame(feet)
    h, duration = 0.5, 0.4
    c0 = np.array([0.06, 0.0, h])
    v0 = np.array([0.5, 0.0, 0.0]) + v_across * n
    target = np.array([0.55, 0.0, 0.0])
    acc = np.tile([0.1, 0.0, 0.0], (8, 1))
    solve = landing_line_offset(c0, v0, feet, acc, duration / 8, target, 0.2, G)
    assert solve.converged
    # The pendulum's take-off velocity across the line matches the target's.
    np.testing.assert_allclose(solve.takeoff_velocity @ n, target @ n, atol=1e-3)
    d0_line = (c0[:2] - feet[1, :2]) @ n[:2]
    d0 = lip_offset(v0 @ n, target @ n, h, duration)
    # CoM distance from the shifted line: d0_line - e (first order in the step).
    np.testing.assert_allclose(d0_line - solve.offset, d0, atol=2e-3)
    # Flying across the line faster moves the line farther ahead in that direction.
    faster = landing_line_offset(c0, v0 + 0.05 * n, feet, acc, duration / 8, target, 0.2, G)
    assert faster.offset > solve.offset


def test_offset_bound_is_kept():
    feet = np.array([[0.25, 0.15, 0.0], [-0.15, -0.15, 0.0]])
    _, n = line_frame(feet)
    acc = np.zeros((8, 3))
    solve = landing_line_offset([0.0, 0.0, 0.5], 2.0 * n, feet, acc, 0.05, [0.0, 0.0, 0.0], 0.01, G)
    assert not solve.converged
    assert abs(solve.offset) == pytest.approx(0.01)


def test_raibert_moves_the_line_with_the_velocity_error():
    feet = np.array([[0.25, 0.15, 0.0], [-0.15, -0.15, 0.0]])
    _, n = line_frame(feet)
    e, normal = raibert_line_offset(feet, 0.2 * n, np.zeros(3), 0.4, 1.0, 0.05)
    np.testing.assert_allclose(normal, n)
    assert e == pytest.approx(0.2 * 0.2)
    e, _ = raibert_line_offset(feet, -1.0 * n, np.zeros(3), 0.4, 1.0, 0.05)
    assert e == pytest.approx(-0.05)


def test_impact_of_a_rigid_body_off_its_centre():
    # A free rigid body (v = [ω, v_cm], world frame) falling at 1 m/s without rotation
    # hits the ground with a point r = 0.2 m ahead of its CoM: the sticking impact's
    # vertical impulse is m v0 / (1 + m r² / I_yy), so the CoM keeps part of its speed.
    m, inertia, r, v0 = 10.0, np.diag([0.3, 0.5, 0.4]), 0.2, 1.0
    M = np.zeros((6, 6))
    M[:3, :3] = inertia
    M[3:, 3:] = m * np.eye(3)
    offset = np.array([r, 0.0, 0.0])
    # v_p = v_cm + ω × r = v_cm - [r]× ω.
    skew = np.array(
        [[0.0, -offset[2], offset[1]], [offset[2], 0.0, -offset[0]], [-offset[1], offset[0], 0.0]]
    )
    J_c = np.hstack([-skew, np.eye(3)])
    J_com = np.hstack([np.zeros((3, 3)), np.eye(3)])
    v = np.array([0.0, 0.0, 0.0, 0.0, 0.0, -v0])
    dc = impact_velocity_change(M, J_c, J_com, v)
    impulse = m * v0 / (1.0 + m * r * r / inertia[1, 1])
    np.testing.assert_allclose(dc, [0.0, 0.0, impulse / m], atol=1e-12)
    # Through the CoM (r = 0) the impact stops the CoM.
    J_c0 = np.hstack([np.zeros((3, 3)), np.eye(3)])
    np.testing.assert_allclose(impact_velocity_change(M, J_c0, J_com, v), [0.0, 0.0, v0])


def test_rolling_feet_pendulum_closed_form():
    # Feet of radius r under legs of length h roll with the CoM: the line moves by
    # rho = r / h of the CoM's motion across it, so y'' = w^2 ((1 - rho) y + rho y0),
    # a pendulum with w'^2 = w^2 (1 - rho): y'(T) = w' y0 sinh(w' T) / (1 - rho)
    # + y'0 cosh(w' T) (y across the line, the line at y = 0 at touchdown).
    feet = np.array([[0.25, 0.15, 0.0], [-0.15, -0.15, 0.0]])
    _, n = line_frame(feet)
    h, r, y0, vy0, duration = 0.5, 0.02, 0.015, -0.1, 0.4
    c0 = np.array([0.05, 0.0, h]) + y0 * n - ((np.array([0.05, 0.0, 0.0]) - feet[1]) @ n) * n
    acc = np.zeros((10, 3))
    _, vs, _ = point_foot_stance(c0, vy0 * n, feet, acc, duration / 10, G, 1e-4, foot_radius=r)
    rho = r / h
    w = np.sqrt(G / h * (1.0 - rho))
    expected = w * y0 * np.sinh(w * duration) / (1.0 - rho) + vy0 * np.cosh(w * duration)
    np.testing.assert_allclose(vs[-1] @ n, expected, rtol=2e-3)


def test_late_touchdown_skips_the_start_of_the_stance():
    feet = np.array([[0.25, 0.15, 0.0], [-0.15, -0.15, 0.0]])
    acc = np.array([[0.0, 0.0, 9.0], [0.3, 0.1, 2.0], [0.1, 0.0, -1.0], [0.0, 0.2, 5.0]])
    c0, v0 = np.array([0.05, 0.02, 0.5]), np.array([0.4, 0.1, -1.0])
    late, _, _ = point_foot_stance(c0, v0, feet, acc, 0.05, G, skip=0.05)
    dropped, _, _ = point_foot_stance(c0, v0, feet, acc[1:], 0.05, G)
    np.testing.assert_allclose(late, dropped)
    # Part of a sample: the stance is shorter by the skip.
    _, vs, _ = point_foot_stance(c0, v0, feet, acc, 0.05, G, step=0.005, skip=0.02)
    assert len(vs) - 1 == 4 * 10 - 4


def _flat_controller(gains):
    scenario = load_scenario(scenario_text="{}")
    builder = DiagramBuilder()
    plant, _, _ = add_multibody_quadruped(builder, scenario)
    terrain = TerrainModel(scenario.terrain)
    return QuadrupedController(plant, scenario.robot, terrain, gains=gains)


def test_a_swing_through_a_flight_arcs_higher():
    controller = _flat_controller(ControllerGains(flight_swing_height=0.14))
    walking = np.ones((10, 4), dtype=bool)
    walking[:, :2] = False
    flying = walking.copy()
    flying[4:6] = False  # a flight before the swing's touchdown at sample 8
    for stance, expected in ((walking, controller._swing_height), (flying, 0.14)):
        info = types.SimpleNamespace(stance=stance)
        assert controller._swing_apex(info, 0, 8) == pytest.approx(expected)
    # Off: the scenario's height in a flight too.
    off = _flat_controller(ControllerGains(flight_swing_height=0.0))
    assert off._swing_apex(types.SimpleNamespace(stance=flying), 0, 8) == off._swing_height
