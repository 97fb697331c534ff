"""control.takeoff: the push-off's reach, energy-equivalent take-off velocity and
acceleration against their closed forms, and the landing posture."""

import numpy as np
import pytest

from drake_locomotion.control.takeoff import (
    attitude_error,
    common_landing_gap,
    contact_point_velocity,
    energy_takeoff_velocity,
    flight_attitude_torques,
    landing_line_shift,
    landing_posture,
    lowest_reach_gap,
    pushoff_acceleration,
    reach_rise,
    single_foot_force,
    slip_damping_force,
)

G = 9.81


def test_reach_rise_straight_down_is_the_reach_left():
    hip = np.array([0.0, 0.0, 0.5])
    foot = np.zeros(3)
    np.testing.assert_allclose(reach_rise(hip, foot, 0.58), 0.08, atol=1e-12)


@pytest.mark.parametrize("d", [(0.1, 0.05, 0.45), (-0.2, 0.0, 0.4), (0.0, 0.1, 0.3)])
def test_reach_rise_ends_on_the_reach_sphere(d):
    foot = np.array([0.3, -0.1, 0.02])
    hip = foot + np.asarray(d)
    reach = 0.6
    rise = reach_rise(hip, foot, reach)
    assert rise > 0.0
    np.testing.assert_allclose(np.linalg.norm(hip + (0.0, 0.0, rise) - foot), reach, atol=1e-12)


def test_reach_rise_is_zero_past_the_reach():
    assert reach_rise(np.array([0.0, 0.0, 0.7]), np.zeros(3), 0.6) == 0.0
    # Sideways so far that no vertical motion reaches the sphere.
    assert reach_rise(np.array([0.7, 0.0, 0.0]), np.zeros(3), 0.6) == 0.0


@pytest.mark.parametrize("z_max", [0.50, 0.55, 0.58])
def test_energy_takeoff_velocity_keeps_the_plans_apex(z_max):
    z_to, v_to = 0.58, 1.44
    v = energy_takeoff_velocity(z_to, v_to, z_max, G)
    np.testing.assert_allclose(z_max + v * v / (2 * G), z_to + v_to * v_to / (2 * G), atol=1e-12)
    assert v >= v_to


def test_energy_takeoff_velocity_is_the_plans_above_its_height():
    assert energy_takeoff_velocity(0.58, 1.44, 0.60, G) == 1.44


def test_pushoff_acceleration_reaches_the_velocity_over_the_rise():
    v0, v_req, rise = 0.8, 1.5, 0.04
    a = pushoff_acceleration(v0, v_req, rise)
    # Constant acceleration over the rise: integrate and compare at the top.
    dt, z, v = 1e-6, 0.0, v0
    while z < rise:
        z += v * dt + 0.5 * a * dt * dt
        v += a * dt
    np.testing.assert_allclose(v, v_req, atol=1e-3)


def test_pushoff_acceleration_off_when_falling_or_fast_enough():
    assert pushoff_acceleration(-0.1, 1.5, 0.05) == 0.0
    assert pushoff_acceleration(1.6, 1.5, 0.05) == 0.0


def test_landing_posture_holds_the_foot_within_reach():
    hip = np.array([0.3, 0.15, 0.6])
    near = hip + (0.05, 0.0, -0.4)
    same, held = landing_posture(hip, near, 0.5)
    assert not held
    np.testing.assert_array_equal(same, near)
    far = hip + (0.2, 0.0, -0.6)
    p, held = landing_posture(hip, far, 0.5)
    assert held
    np.testing.assert_allclose(np.linalg.norm(p - hip), 0.5, atol=1e-12)
    # Raised straight up: it still lands on its foothold's vertical.
    np.testing.assert_allclose(p[:2], far[:2], atol=1e-12)
    assert p[2] > far[2]


def test_pushoff_acceleration_meets_the_plans_take_off_time():
    v0, v_req, rise, time_left = 1.0, 1.5, 0.2, 0.02
    a = pushoff_acceleration(v0, v_req, rise, time_left)
    # The rise is ample: the time left sets it, v0 + a T = v_req.
    np.testing.assert_allclose(v0 + a * time_left, v_req, atol=1e-12)
    assert a >= pushoff_acceleration(v0, v_req, rise)


def test_common_landing_gap_lands_two_levels_together():
    reach = 0.55
    hips = [np.array([1.5, 0.15, 0.75]), np.array([0.9, -0.15, 0.75])]
    feet_xy = [np.array([1.5, 0.15]), np.array([0.9, -0.15])]
    grounds = [0.23, 0.0]  # the front foot over a step's top, the hind one below
    gaps = [lowest_reach_gap(h, f, g, reach) for h, f, g in zip(hips, feet_xy, grounds)]
    np.testing.assert_allclose(gaps, [0.75 - 0.55 - 0.23, 0.75 - 0.55], atol=1e-12)
    gap = common_landing_gap(gaps)
    # Held at the common gap above their own ground, both feet are within reach and
    # equally far from touching down.
    for h, f, g in zip(hips, feet_xy, grounds):
        p = np.array([f[0], f[1], g + gap])
        assert np.linalg.norm(p - h) <= reach + 1e-12
    assert common_landing_gap([-0.1, np.inf]) == 0.0


def test_single_foot_force_has_no_moment_about_the_com():
    com = np.array([0.1, 0.0, 0.55])
    contact = np.array([0.3, 0.15, 0.0])
    f = single_foot_force(np.array([20.0, -10.0, 400.0]), contact, com)
    np.testing.assert_allclose(np.cross(contact - com, f), 0.0, atol=1e-9)
    assert f[2] > 0.0
    # A pull toward the ground is not a force a foot can push with.
    np.testing.assert_allclose(single_foot_force(np.array([0, 0, -50.0]), contact, com), 0.0)


@pytest.mark.slow
def test_first_jump_of_jump_slope_flies_the_plans_arc():
    """The plan played back (no MPC) on the multibody robot: the first flight of
    jump_slope is airborne (all four feet off), leaves with the plan's flight energy
    (apex within 3 cm of the plan's) and lands within 30 ms of the plan's touchdown."""
    import dataclasses
    import sys

    from helpers import ROOT

    from drake_locomotion.planning.long_term import plan_long_term
    from drake_locomotion.scenario import load_scenario
    from drake_locomotion.terrain import TerrainModel

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from jump_diagnosis import record, report

    scenario = load_scenario(ROOT / "scenarios" / "jump_slope.yaml")
    scenario = dataclasses.replace(
        scenario, simulation=dataclasses.replace(scenario.simulation, plant="multibody")
    )
    plan = plan_long_term(scenario, name="jump_slope").plan
    log = record(scenario, plan, 0.8, playback=True)
    assert not log["fell"]
    first = report(plan, log, TerrainModel(scenario.terrain))[0]
    assert "takeoff_t" in first, "no flight with all four feet off the ground"
    c0, v0 = first["plan_c"], first["plan_v"]
    terrain = TerrainModel(scenario.terrain)
    # The plan's ballistic apex above the terrain under it, from its take-off knot.
    ts = np.linspace(0.0, first["plan_touchdown_t"] - first["plan_takeoff_t"], 301)
    path = c0[None, :] + ts[:, None] * v0[None, :]
    path[:, 2] -= 0.5 * G * ts**2
    apex = max(z - float(terrain.height(x, y)) for x, y, z in path)
    np.testing.assert_allclose(first["apex"], apex, atol=0.03)
    np.testing.assert_allclose(first["touchdown_t"], first["plan_touchdown_t"], atol=0.03)


@pytest.mark.parametrize("a", [(0.0, 0.0, 0.0), (-2.8, 0.4, 14.2), (1.5, -1.0, 5.0)])
def test_landing_line_shift_puts_the_line_through_the_cop(a):
    feet = np.array([[0.3, -0.12, 0.01], [-0.3, 0.14, -0.02]])
    com = np.array([0.02, 0.01, 0.55])
    a = np.asarray(a)
    shift = landing_line_shift(feet, com, a, G, max_shift=1.0)
    assert shift[2] == 0.0
    moved = feet + shift
    # The force m (c̈ + g ẑ) through the CoM then has no moment about the moved line
    # (Eq. 13 on the real feet), up to the feet's height difference.
    f = a + (0.0, 0.0, G)
    z = feet[:, 2].mean()
    cop = com - f * (com[2] - z) / f[2]
    d = moved[0, :2] - moved[1, :2]
    r = cop[:2] - moved[1, :2]
    np.testing.assert_allclose(d[0] * r[1] - d[1] * r[0], 0.0, atol=1e-12)
    # The shift is across the line, and clipped.
    np.testing.assert_allclose(shift[:2] @ d, 0.0, atol=1e-12)
    small = landing_line_shift(feet, com, a, G, max_shift=0.001)
    assert np.linalg.norm(small) <= 0.001 + 1e-12


def _rotation(axis, angle):
    """Rodrigues' rotation about a unit axis."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0.3, -0.5, 0.8)])
def test_attitude_error_is_the_small_rotation_back_to_the_target(axis):
    # The torso turned by 0.05 rad about `axis` from yaw 0.4, pitch -0.08: the error
    # turns it back (its direction, about sin of the angle in size).
    R_d = _rotation((0, 0, 1), 0.4) @ _rotation((0, 1, 0), -0.08)
    R = _rotation(axis, 0.05) @ R_d
    e = attitude_error(R, 0.4, -0.08)
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    np.testing.assert_allclose(e, -np.sin(0.05) * k, atol=1e-12)
    np.testing.assert_allclose(attitude_error(R_d, 0.4, -0.08), 0.0, atol=1e-12)


def test_flight_attitude_torques_give_the_acceleration_with_the_light_joints():
    rng = np.random.default_rng(3)
    G = rng.normal(size=(3, 12))
    e = np.array([0.7, -1.2, 0.3])
    w = np.ones(12)
    w[:6] = 100.0  # a landing pair's joints
    du = flight_attitude_torques(G, e, w, regularization=0.0)
    np.testing.assert_allclose(G @ du, e, atol=1e-9)
    # The least weighted change: no other Δu that meets G Δu = e costs less.
    null = np.linalg.svd(G)[2][3:].T
    cost = du @ (w * du)
    for _ in range(20):
        other = du + null @ rng.normal(size=9) * 0.1
        assert other @ (w * other) >= cost - 1e-9
    # The heavy joints move less than the light ones.
    assert np.abs(du[:6]).max() < np.abs(du[6:]).max()
    # One axis alone (the landing pair's diagonal).
    d = np.array([0.8, 0.6, 0.0])
    du1 = flight_attitude_torques(d[None, :] @ G, np.array([0.5]), w, regularization=0.0)
    assert float(d @ G @ du1) == pytest.approx(0.5)


def test_slip_damping_force_opposes_the_slide_along_the_ground():
    n = np.array([-np.sin(0.087), 0.0, np.cos(0.087)])
    v = np.array([-0.4, 0.3, -0.2])
    f = slip_damping_force(v, n, 0.1, 200.0)
    v_t = v - (v @ n) * n
    np.testing.assert_allclose(f, -200.0 * v_t)
    assert abs(f @ n) < 1e-9  # nothing along the normal
    assert not slip_damping_force(0.05 * v_t / np.linalg.norm(v_t) + 2.0 * n, n, 0.1, 200.0).any()


@pytest.mark.parametrize("normal", [(0.0, 0.0, 1.0), (-np.sin(0.087), 0.0, np.cos(0.087))])
def test_a_rolling_foot_does_not_slide_and_is_not_damped(normal):
    n = np.asarray(normal)
    r = 0.02
    omega = np.array([0.3, 6.0, -0.5])  # a shank turning as the leg extends
    # Rolling without slipping: the contact point C = F - r n is at rest,
    # v_F + ω × (-r n) = 0.
    v_centre = r * np.cross(omega, n)
    assert np.linalg.norm(v_centre - (v_centre @ n) * n) > 0.1  # the centre moves
    np.testing.assert_allclose(contact_point_velocity(v_centre, omega, n, r), 0.0, atol=1e-15)
    v_c = contact_point_velocity(v_centre, omega, n, r)
    np.testing.assert_array_equal(slip_damping_force(v_c, n, 0.1, 400.0), np.zeros(3))
    # A slide adds to it: the contact point moves with the slide.
    slide = np.array([0.3, -0.1, 0.0])
    slide -= (slide @ n) * n
    np.testing.assert_allclose(
        contact_point_velocity(v_centre + slide, omega, n, r), slide, atol=1e-15
    )
