"""The vector field guidance of Eq. (22-25) against hand-computed values."""

import math

import numpy as np
import pytest

from drake_locomotion.reactive.vector_field import (
    ReferencePath,
    VectorFieldParams,
    convergence_velocity_eq23,
    desired_velocity_eq22,
    desired_velocity_sequence_eq24_25,
    outside_convergence_space,
)
from drake_locomotion.scenario import VectorField

PARAMS = VectorFieldParams(convergence_speed=0.3, convergence_ratio=1.0, convergence_distance=0.3)
PARAMS_K2 = VectorFieldParams(
    convergence_speed=0.3, convergence_ratio=2.0, convergence_distance=0.3
)


def make_path(points_xy, times, velocities_xy) -> ReferencePath:
    """A ReferencePath from x-y data, padded with z = 0.54 / vz = 0."""
    points = np.asarray(points_xy, dtype=float)
    velocities = np.asarray(velocities_xy, dtype=float)
    count = len(points)
    return ReferencePath(
        np.asarray(times, dtype=float),
        np.column_stack([points, np.full(count, 0.54)]),
        np.column_stack([velocities, np.zeros(count)]),
    )


def straight_path() -> ReferencePath:
    """Along +x from (0, 0) to (2, 0) at 0.5 m/s over 4 s."""
    times = np.linspace(0.0, 4.0, 5)
    points = np.column_stack([0.5 * times, np.zeros(5)])
    return make_path(points, times, np.tile([0.5, 0.0], (5, 1)))


def l_path() -> ReferencePath:
    """(0, 0) -> (1, 0) -> (1, 1), knots at 0, 2, 4 s."""
    return make_path(
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]],
        [0.0, 2.0, 4.0],
        [[0.5, 0.0], [0.0, 0.5], [0.0, 0.3]],
    )


def test_params_from_config_and_validation():
    params = VectorFieldParams.from_config(
        VectorField(convergence_speed=0.2, convergence_ratio=2.0, convergence_distance=0.4)
    )
    assert params == VectorFieldParams(0.2, 2.0, 0.4)
    with pytest.raises(ValueError, match="convergence_ratio"):
        VectorFieldParams(0.3, 0.5, 0.3)
    with pytest.raises(ValueError, match="convergence_distance"):
        VectorFieldParams(0.3, 1.0, 0.0)


def test_point_on_path_desired_equals_reference():
    path = straight_path()
    velocity, projection = desired_velocity_eq22(path, [0.7, 0.0], PARAMS)
    np.testing.assert_allclose(projection.foot, [0.7, 0.0], atol=1e-15)
    np.testing.assert_allclose(projection.arc_length, 0.7)
    np.testing.assert_allclose(projection.time, 1.4)
    np.testing.assert_allclose(projection.tangent, [1.0, 0.0])
    np.testing.assert_allclose(projection.normal, [0.0, 1.0])
    assert projection.eps == 0.0
    np.testing.assert_allclose(velocity, [0.5, 0.0])
    velocities, eps, _ = desired_velocity_sequence_eq24_25(path, [0.7, 0.0], 3, 0.5, PARAMS)
    np.testing.assert_allclose(velocities, np.tile([0.5, 0.0], (3, 1)))
    np.testing.assert_allclose(eps, np.zeros(3))


def test_left_of_path_kappa_1():
    # ε = 0.1, d = 0.3, v_C = 0.3, κ = 1: v^cov = -0.3 · (0.1 / 0.3) = -0.1 along +y.
    velocity, projection = desired_velocity_eq22(straight_path(), [0.7, 0.1], PARAMS)
    np.testing.assert_allclose(projection.eps, 0.1)
    np.testing.assert_allclose(projection.along_error, 0.0, atol=1e-15)
    np.testing.assert_allclose(convergence_velocity_eq23(0.1, PARAMS), -0.1)
    np.testing.assert_allclose(velocity, [0.5, -0.1])


def test_right_of_path_sign_flips():
    velocity, projection = desired_velocity_eq22(straight_path(), [0.7, -0.1], PARAMS)
    np.testing.assert_allclose(projection.eps, -0.1)
    np.testing.assert_allclose(convergence_velocity_eq23(-0.1, PARAMS), 0.1)
    np.testing.assert_allclose(velocity, [0.5, 0.1])


def test_kappa_2():
    np.testing.assert_allclose(convergence_velocity_eq23(0.1, PARAMS_K2), -((1.0 / 3.0) ** 2) * 0.3)
    np.testing.assert_allclose(convergence_velocity_eq23(-0.1, PARAMS_K2), (1.0 / 3.0) ** 2 * 0.3)
    velocity, _ = desired_velocity_eq22(straight_path(), [1.0, 0.1], PARAMS_K2)
    np.testing.assert_allclose(velocity, [0.5, -0.3 / 9.0])


def test_saturation_at_and_beyond_d():
    assert convergence_velocity_eq23(0.0, PARAMS) == 0.0
    np.testing.assert_allclose(convergence_velocity_eq23(0.3, PARAMS), -0.3)
    assert not outside_convergence_space(0.3, PARAMS)
    assert not outside_convergence_space(-0.3, PARAMS)
    np.testing.assert_allclose(convergence_velocity_eq23(0.45, PARAMS), -0.3)
    np.testing.assert_allclose(convergence_velocity_eq23(-0.45, PARAMS_K2), 0.3)
    assert outside_convergence_space(0.45, PARAMS)
    assert outside_convergence_space(-0.31, PARAMS)
    _, projection = desired_velocity_eq22(straight_path(), [1.0, -0.5], PARAMS)
    assert outside_convergence_space(projection.eps, PARAMS)


def test_iteration_eq24_kappa_1_by_hand():
    # T = 0.5 s: ε_1 = 0.1 - 0.1·0.5 = 0.05, v_1 = -0.05; ε_2 = 0.025, v_2 = -0.025;
    # ε_3 = 0.0125, v_3 = -0.0125.
    velocities, eps, projection = desired_velocity_sequence_eq24_25(
        straight_path(), [0.5, 0.1], 3, 0.5, PARAMS
    )
    np.testing.assert_allclose(projection.eps, 0.1)
    np.testing.assert_allclose(eps, [0.05, 0.025, 0.0125])
    np.testing.assert_allclose(velocities, [[0.5, -0.05], [0.5, -0.025], [0.5, -0.0125]])


def test_iteration_eq24_kappa_2_by_hand():
    # ε_0 = 0.3 = d: v_0 = -0.3; ε_1 = 0.3 - 0.15 = 0.15, v_1 = -0.3·0.5² = -0.075;
    # ε_2 = 0.15 - 0.0375 = 0.1125, v_2 = -0.3·0.375² = -0.0421875;
    # ε_3 = 0.1125 - 0.02109375 = 0.09140625, v_3 = -0.3·0.3046875².
    velocities, eps, _ = desired_velocity_sequence_eq24_25(
        straight_path(), [0.5, 0.3], 3, 0.5, PARAMS_K2
    )
    np.testing.assert_allclose(eps, [0.15, 0.1125, 0.09140625])
    np.testing.assert_allclose(velocities[:, 1], [-0.075, -0.0421875, -0.3 * 0.3046875**2])
    np.testing.assert_allclose(velocities[:, 0], [0.5, 0.5, 0.5])


def test_iteration_eq24_does_not_overshoot():
    # v_C T = 0.3 > ε = 0.05: the Euler step would land at -0.1; it stops at 0.
    params = VectorFieldParams(0.3, 1.0, 0.1)
    velocities, eps, _ = desired_velocity_sequence_eq24_25(
        straight_path(), [0.5, 0.05], 2, 1.0, params
    )
    np.testing.assert_allclose(eps, [0.0, 0.0])
    np.testing.assert_allclose(velocities, [[0.5, 0.0], [0.5, 0.0]])


def test_sequence_reference_is_time_shifted_and_clamped():
    # Foot at t = 3.0 s; τ_i = 3.5, 4.0, 4.5 -> clamped to 4.0 s at the end.
    path = make_path(
        [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]],
        [0.0, 2.0, 4.0],
        [[0.0, 0.0], [0.5, 0.0], [0.1, 0.0]],
    )
    velocities, _, projection = desired_velocity_sequence_eq24_25(path, [1.5, 0.0], 3, 0.5, PARAMS)
    np.testing.assert_allclose(projection.time, 3.0)
    np.testing.assert_allclose(projection.reference_velocity, [0.3, 0.0])
    np.testing.assert_allclose(velocities, [[0.2, 0.0], [0.1, 0.0], [0.1, 0.0]])


def test_l_path_projection_on_second_leg():
    path = l_path()
    # Right of the second leg (heading +y, the right is +x).
    projection = path.project([1.2, 0.6])
    np.testing.assert_allclose(projection.foot, [1.0, 0.6])
    np.testing.assert_allclose(projection.arc_length, 1.6)
    np.testing.assert_allclose(projection.time, 3.2)
    np.testing.assert_allclose(projection.tangent, [0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(projection.normal, [-1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(projection.eps, -0.2)
    np.testing.assert_allclose(projection.reference_velocity, [0.0, 0.38])
    # Left of the second leg.
    projection = path.project([0.9, 0.5])
    np.testing.assert_allclose(projection.foot, [1.0, 0.5])
    np.testing.assert_allclose(projection.eps, 0.1)
    velocity, _ = desired_velocity_eq22(path, [0.9, 0.5], PARAMS)
    # ṽ^ref = (0, 0.4); v^cov = -0.1 along n = (-1, 0).
    np.testing.assert_allclose(velocity, [0.1, 0.4], atol=1e-15)


def test_l_path_outer_corner():
    # p - corner = (0.3, -0.4), distance 0.5, on the right; the tangent is the one
    # perpendicular to p - corner: (0.8, 0.6).
    projection = l_path().project([1.3, -0.4])
    np.testing.assert_allclose(projection.foot, [1.0, 0.0])
    np.testing.assert_allclose(projection.arc_length, 1.0)
    np.testing.assert_allclose(projection.time, 2.0)
    np.testing.assert_allclose(projection.eps, -0.5)
    np.testing.assert_allclose(projection.along_error, 0.0, atol=1e-15)
    np.testing.assert_allclose(projection.tangent, [0.8, 0.6])
    np.testing.assert_allclose(projection.normal, [-0.6, 0.8])
    np.testing.assert_allclose(projection.reference_velocity, [0.0, 0.5])


def test_l_path_sequence_uses_future_normal():
    # Foot (0.8, 0) at t = 1.6 s, ε = 0.1; τ_i = 2.1, 2.6, 3.1 s lie on the second leg,
    # where n = (-1, 0): v^cov = -0.05, -0.025, -0.0125 along n, i.e. +x.
    velocities, eps, projection = desired_velocity_sequence_eq24_25(
        l_path(), [0.8, 0.1], 3, 0.5, PARAMS
    )
    np.testing.assert_allclose(projection.time, 1.6)
    np.testing.assert_allclose(eps, [0.05, 0.025, 0.0125])
    np.testing.assert_allclose(velocities[:, 0], [0.05, 0.025, 0.0125])
    np.testing.assert_allclose(velocities[:, 1], [0.49, 0.44, 0.39])


def test_beyond_end_and_before_start():
    path = straight_path()
    projection = path.project([2.5, -0.1])
    np.testing.assert_allclose(projection.foot, [2.0, 0.0])
    np.testing.assert_allclose(projection.arc_length, 2.0)
    np.testing.assert_allclose(projection.time, 4.0)
    np.testing.assert_allclose(projection.eps, -0.1)
    np.testing.assert_allclose(projection.along_error, 0.5)
    np.testing.assert_allclose(projection.tangent, [1.0, 0.0])
    projection = path.project([-0.3, 0.2])
    np.testing.assert_allclose(projection.foot, [0.0, 0.0])
    np.testing.assert_allclose(projection.time, 0.0)
    np.testing.assert_allclose(projection.eps, 0.2)
    np.testing.assert_allclose(projection.along_error, -0.3)


def test_stationary_start_and_end():
    # The reference waits 2 s at the origin, then moves, then waits 1 s at the end.
    path = make_path(
        [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 0.0]],
        [0.0, 1.0, 2.0, 4.0, 6.0, 7.0],
        [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.5, 0.0], [0.5, 0.0], [0.0, 0.0]],
    )
    np.testing.assert_allclose(path.length, 2.0)
    projection = path.project([0.5, 0.1])
    np.testing.assert_allclose(projection.foot, [0.5, 0.0])
    np.testing.assert_allclose(projection.arc_length, 0.5)
    np.testing.assert_allclose(projection.time, 3.0)
    np.testing.assert_allclose(projection.reference_velocity, [0.25, 0.0])
    np.testing.assert_allclose(projection.eps, 0.1)
    # At the start: the latest time of the stationary stretch, when the path leaves.
    projection = path.project([-0.2, 0.1])
    np.testing.assert_allclose(projection.foot, [0.0, 0.0])
    np.testing.assert_allclose(projection.arc_length, 0.0)
    np.testing.assert_allclose(projection.time, 2.0)
    np.testing.assert_allclose(projection.tangent, [1.0, 0.0])
    np.testing.assert_allclose(projection.eps, 0.1)
    np.testing.assert_allclose(projection.along_error, -0.2)
    # While the reference waits, its tangent is the one it will leave along.
    sample = path.sample(0.5)
    np.testing.assert_allclose(sample.position, [0.0, 0.0])
    np.testing.assert_allclose(sample.velocity, [0.0, 0.0])
    np.testing.assert_allclose(sample.tangent, [1.0, 0.0])
    # At the end: the last time; the end stretch keeps the last tangent.
    projection = path.project([2.3, -0.1])
    np.testing.assert_allclose(projection.time, 7.0)
    np.testing.assert_allclose(projection.along_error, 0.3)
    np.testing.assert_allclose(projection.eps, -0.1)
    np.testing.assert_allclose(path.sample(6.5).tangent, [1.0, 0.0])


def test_hint_and_window_on_a_path_that_loops_back():
    # Out along +x, a 0.2 m side step, back along -x.
    path = make_path(
        [[0.0, 0.0], [2.0, 0.0], [2.0, 0.2], [0.0, 0.2]],
        [0.0, 4.0, 4.4, 8.4],
        [[0.5, 0.0], [0.5, 0.0], [-0.5, 0.0], [-0.5, 0.0]],
    )
    # Without a hint: the return leg is closer (0.08 m). Heading -x, left is -y, so
    # the point at y = 0.12 is on its left.
    projection = path.project([0.5, 0.12])
    np.testing.assert_allclose(projection.foot, [0.5, 0.2])
    np.testing.assert_allclose(projection.arc_length, 3.7)
    np.testing.assert_allclose(projection.eps, 0.08)
    np.testing.assert_allclose(projection.normal, [0.0, -1.0], atol=1e-15)
    # With a hint at the start and a 1 m window: the outgoing leg.
    projection = path.project([0.5, 0.12], hint_arc_length=0.0, search_window=1.0)
    np.testing.assert_allclose(projection.foot, [0.5, 0.0])
    np.testing.assert_allclose(projection.arc_length, 0.5)
    np.testing.assert_allclose(projection.eps, 0.12)
    # The projection never goes back behind the hint: it stops at the window start.
    projection = path.project([0.5, 0.0], hint_arc_length=1.0, search_window=0.5)
    np.testing.assert_allclose(projection.foot, [1.0, 0.0])
    np.testing.assert_allclose(projection.arc_length, 1.0)
    np.testing.assert_allclose(projection.along_error, -0.5)
    np.testing.assert_allclose(projection.eps, 0.0, atol=1e-15)
    # In a loop, feeding back the arc length keeps s non-decreasing.
    hint = None
    arc_lengths = []
    for x in np.linspace(0.0, 1.8, 10):
        projection = path.project([x, 0.1], hint_arc_length=hint, search_window=0.5)
        hint = projection.arc_length
        arc_lengths.append(hint)
    np.testing.assert_allclose(arc_lengths, np.linspace(0.0, 1.8, 10), atol=1e-12)


def test_decomposition_identity():
    # p = foot + ε n + along t always; inside the path the foot is a true closest
    # point: along = 0 and |ε| = |p - foot| (around the corner too).
    path = l_path()
    rng = np.random.default_rng(0)
    for p in rng.uniform(-0.5, 1.5, size=(200, 2)):
        projection = path.project(p)
        np.testing.assert_allclose(
            projection.foot
            + projection.eps * projection.normal
            + projection.along_error * projection.tangent,
            p,
            atol=1e-12,
        )
        if 0.0 < projection.arc_length < path.length:
            np.testing.assert_allclose(projection.along_error, 0.0, atol=1e-12)
            np.testing.assert_allclose(
                abs(projection.eps), np.linalg.norm(p - projection.foot), atol=1e-12
            )


def test_bad_inputs():
    with pytest.raises(ValueError, match="zero length"):
        make_path([[1.0, 1.0], [1.0, 1.0]], [0.0, 1.0], [[0.0, 0.0], [0.0, 0.0]])
    with pytest.raises(ValueError, match="strictly increasing"):
        make_path([[0.0, 0.0], [1.0, 0.0]], [0.0, 0.0], [[0.0, 0.0], [0.0, 0.0]])
    with pytest.raises(ValueError, match="dt"):
        desired_velocity_sequence_eq24_25(straight_path(), [0.0, 0.0], 3, 0.0, PARAMS)


def test_velocity_and_normal_is_sample_velocity_and_normal():
    """Eq. (25)'s per-sample reference (`velocity_and_normal`, floats) is `sample`'s
    velocity and left normal on a random turning path with a standing knot, at times
    inside, on the knots and outside the path's span."""
    rng = np.random.default_rng(7)
    times = np.cumsum(np.r_[0.0, rng.uniform(0.1, 0.6, 11)])
    points = np.cumsum(rng.normal(0.0, 0.2, (12, 2)), axis=0)
    points[5] = points[4]  # a standing segment: its normal is a neighbour's
    velocities = rng.normal(0.0, 0.4, (12, 2))
    path = make_path(points, times, velocities)
    queries = np.r_[rng.uniform(times[0] - 0.5, times[-1] + 0.5, 400), times]
    for t in queries:
        reference = path.sample(t)
        vx, vy, nx, ny = path.velocity_and_normal(t)
        assert (vx, vy) == tuple(reference.velocity[:2])
        assert (nx, ny) == tuple(reference.normal[:2])
        assert abs(math.hypot(nx, ny) - 1.0) < 1e-12
