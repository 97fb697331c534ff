"""The whole-body stance QP (`control.whole_body_qp`): the forces sum to the wanted
wrench when it is feasible, every foot's force lies in its friction pyramid about the
terrain normal within its normal bounds, and its leg's torques within their limits."""

from __future__ import annotations

import numpy as np
import pytest

from drake_locomotion.control.whole_body_qp import (
    StanceQp,
    StanceQpWeights,
    tangent_basis,
    wrench_matrix,
)

MASS = 40.0
G = 9.81
# Four feet of a 0.6 x 0.3 m stance on flat ground, CoM 0.5 m above their centre.
FEET = np.array([[0.3, 0.15, 0.0], [0.3, -0.15, 0.0], [-0.3, 0.15, 0.0], [-0.3, -0.15, 0.0]])
COM = np.array([0.0, 0.0, 0.5])
UP = np.tile([0.0, 0.0, 1.0], (4, 1))


def _slope_normal(deg: float) -> np.ndarray:
    a = np.radians(deg)
    return np.array([-np.sin(a), 0.0, np.cos(a)])


def _in_pyramid(forces, normals, mu, tol=1e-5):
    for f, n in zip(forces, normals):
        t1, t2 = tangent_basis(n)
        fn = f @ n
        assert abs(f @ t1) <= mu * fn + tol
        assert abs(f @ t2) <= mu * fn + tol


def test_tangent_basis_is_orthonormal():
    for n in (np.array([0.0, 0.0, 1.0]), _slope_normal(20.0), np.array([0.0, 1.0, 0.0])):
        t1, t2 = tangent_basis(n)
        B = np.vstack([t1, t2, n])
        np.testing.assert_allclose(B @ B.T, np.eye(3), atol=1e-12)


def test_wrench_matrix_is_sum_and_moment():
    rng = np.random.default_rng(0)
    f = rng.normal(size=(4, 3))
    w = wrench_matrix(FEET, COM) @ f.reshape(-1)
    np.testing.assert_allclose(w[:3], f.sum(axis=0))
    np.testing.assert_allclose(w[3:], np.cross(FEET - COM, f).sum(axis=0))


@pytest.mark.parametrize("legs", [[0, 1, 2, 3], [0, 3], [1, 2]])
def test_feasible_wrench_is_met(legs):
    """Support of the robot's weight plus a forward push and a pitch moment, on four
    feet or a trot diagonal: the resultant and moment are met to 1e-3."""
    qp = StanceQp()
    p, n = FEET[legs], UP[legs]
    d = (p[0] - p[-1]) / np.linalg.norm(p[0] - p[-1])
    # Two feet make no moment about their support line: f_d in the plane through the
    # line and c (c above the line's midpoint), M_d perpendicular to the line.
    push = np.array([30.0, -10.0, 0.0]) if len(legs) == 4 else 30.0 * d
    f_d = push + (0.0, 0.0, MASS * G)
    axis = np.cross([0.0, 0.0, 1.0], d) if len(legs) == 2 else np.array([1.0, 1.0, 0.0])
    M_d = 15.0 * axis
    c = COM.copy()
    c[:2] = p[:, :2].mean(axis=0)
    out = StanceQp(StanceQpWeights(regularization=1e-8)).solve(f_d, M_d, p, n, c, 0.8)
    assert out.status == "solved"
    np.testing.assert_allclose(out.net_force, f_d, atol=1e-3)
    np.testing.assert_allclose(out.net_moment, M_d, atol=1e-3)
    _in_pyramid(out.forces, n, 0.7 * 0.8)
    assert qp.weights.min_normal_force > 0.0


def test_friction_pyramid_about_the_slope_normal():
    """On a 20° slope with μ = 0.3 (tan 20° = 0.36 > 0.3 · 0.7) a vertical weight
    cannot be held: the QP stays in the pyramid about each foot's normal, and the
    tangential share it gives up is what the pyramid forbids."""
    normals = np.tile(_slope_normal(20.0), (4, 1))
    f_d = np.array([0.0, 0.0, MASS * G])
    out = StanceQp().solve(f_d, np.zeros(3), FEET, normals, COM, 0.3)
    assert out.status == "solved"
    _in_pyramid(out.forces, normals, 0.7 * 0.3)
    # The wanted force is outside the pyramid, so it is not met exactly.
    assert np.linalg.norm(out.net_force - f_d) > 1.0
    # With μ = 1 the same force is met.
    out = StanceQp().solve(f_d, np.zeros(3), FEET, normals, COM, 1.0)
    np.testing.assert_allclose(out.net_force, f_d, rtol=1e-4, atol=1e-3)  # α's bias


def test_normal_force_bounds():
    w = StanceQpWeights(min_normal_force=20.0, max_normal_force=150.0)
    # Wants 4 x 400 N and a big roll moment that would unload two feet.
    out = StanceQp(w).solve(
        np.array([0.0, 0.0, 1600.0]), np.array([300.0, 0.0, 0.0]), FEET, UP, COM, 0.8
    )
    fn = out.forces @ np.array([0.0, 0.0, 1.0])
    assert np.all(fn >= 20.0 - 1e-4) and np.all(fn <= 150.0 + 1e-4)


def test_torque_limits_through_the_jacobian_transpose():
    """A leg whose joints can hold little: u = b - Jᵀ f stays within the limits, and the
    other feet carry the rest of the weight."""
    rng = np.random.default_rng(1)
    jac = [rng.normal(scale=0.3, size=(3, 3)) for _ in range(4)]
    bias = [np.array([0.0, 1.0, -2.0])] * 4
    effort = [np.full(3, 100.0)] * 3 + [np.full(3, 10.0)]
    f_d = np.array([0.0, 0.0, MASS * G])
    qp = StanceQp()
    free = qp.solve(f_d, np.zeros(3), FEET, UP, COM, 0.8)
    u_free = bias[3] - jac[3].T @ free.forces[3]
    assert np.max(np.abs(u_free)) > 10.0  # the limit binds
    out = qp.solve(f_d, np.zeros(3), FEET, UP, COM, 0.8, jacobians=jac, bias=bias, effort=effort)
    assert out.status == "solved"
    for J, b, e, f in zip(jac, bias, effort, out.forces):
        assert np.all(np.abs(b - J.T @ f) <= e + 1e-4)
    np.testing.assert_allclose(out.net_force[2], f_d[2], rtol=0.05)


def test_infeasible_bounds_return_the_fallback():
    """Normal force bounds that cannot hold (min > max): PIQP reports it, and the
    fallback forces come back with its status."""
    w = StanceQpWeights(min_normal_force=200.0, max_normal_force=100.0)
    fallback = np.tile([0.0, 0.0, 98.1], (4, 1))
    out = StanceQp(w).solve(
        np.array([0.0, 0.0, 392.4]), np.zeros(3), FEET, UP, COM, 0.8, fallback=fallback
    )
    assert out.status != "solved"
    np.testing.assert_allclose(out.forces, fallback)


@pytest.mark.parametrize("legs", [[0, 1, 2, 3], [0, 3]])
def test_interior_shortcut_is_the_qp_solution(legs):
    """A wrench whose least-squares split meets every row: the shortcut answers it
    without PIQP, with PIQP's forces (to its tolerance) and the same rows met."""
    rng = np.random.default_rng(2)
    jac = [rng.normal(scale=0.3, size=(3, 3)) for _ in legs]
    bias = [np.array([0.0, 1.0, -2.0])] * len(legs)
    effort = [np.full(3, 200.0)] * len(legs)
    f_d = np.array([20.0, -5.0, MASS * G])
    M_d = np.array([3.0, -2.0, 1.0])
    args = (f_d, M_d, FEET[legs], UP[legs], COM, 0.8)
    kwargs = {"jacobians": jac, "bias": bias, "effort": effort}
    fast, slow = StanceQp(shortcut=True), StanceQp()
    a, b = fast.solve(*args, **kwargs), slow.solve(*args, **kwargs)
    assert (fast.shortcut_solves, fast.piqp_solves) == (1, 0)
    assert (slow.shortcut_solves, slow.piqp_solves) == (0, 1)
    assert a.status == b.status == "solved"
    np.testing.assert_allclose(a.forces, b.forces, atol=1e-2)
    _in_pyramid(a.forces, UP[legs], 0.7 * 0.8)


def test_shortcut_hands_a_violated_row_to_piqp():
    """The normal force bound binds (a big roll moment would unload two feet): the
    unconstrained split violates it, so PIQP solves, and the bound holds."""
    w = StanceQpWeights(min_normal_force=20.0, max_normal_force=150.0)
    qp = StanceQp(w, shortcut=True)
    out = qp.solve(np.array([0.0, 0.0, 400.0]), np.array([300.0, 0.0, 0.0]), FEET, UP, COM, 0.8)
    assert (qp.shortcut_solves, qp.piqp_solves) == (0, 1)
    fn = out.forces[:, 2]
    assert np.all(fn >= 20.0 - 1e-4) and np.all(fn <= 150.0 + 1e-4)


def test_a_kept_solver_answers_as_a_new_one():
    """One StanceQp across ticks that change the stance count, the feet and the torque
    rows (its kept wrench matrix, P and rows rewritten in place) gives the forces a new
    StanceQp gives for each tick alone."""
    rng = np.random.default_rng(5)
    kept = StanceQp()
    for tick in range(12):
        legs = [[0, 3], [0, 1, 2, 3], [1, 2]][tick % 3]
        p = FEET[legs] + rng.normal(scale=0.02, size=(len(legs), 3))
        c = COM + rng.normal(scale=0.02, size=3)
        f_d = np.array([20.0, -5.0, MASS * G]) + rng.normal(scale=5.0, size=3)
        M_d = rng.normal(scale=5.0, size=3)
        jac = rng.normal(scale=0.3, size=(len(legs), 3, 3))
        bias = rng.normal(scale=2.0, size=(len(legs), 3))
        effort = np.full((len(legs), 3), 40.0)
        args = (f_d, M_d, p, UP[legs], c, 0.8)
        limits = {"jacobians": jac, "bias": bias, "effort": effort}
        out, fresh = kept.solve(*args, **limits), StanceQp().solve(*args, **limits)
        assert out.status == fresh.status == "solved"
        np.testing.assert_allclose(out.forces, fresh.forces, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(out.net_force, out.forces.sum(axis=0), atol=1e-9)
