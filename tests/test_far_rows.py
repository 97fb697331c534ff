"""The regular QP with the far soft rows screened out (`SqpOptions.far_row_margin`,
`planning/far_rows.py`) gives the regular QP's step: where the screened QP's step keeps
clear of every screened row it is taken, and where it would cross one the regular QP is
solved in full; either way every row of the step's linearization holds."""

from dataclasses import replace

import numpy as np
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.scenario import SqpOptions

# One real-time iteration: one regular QP per solve.
ONE_QP = SqpOptions(max_iterations=1, real_time=True, hessian="projected")


def _walk_past_posts(centers, radius: float):
    """A point x in the plane pulled to (3, 0) by ||x - (3, 0)||², kept out of a post of
    `radius` at each of `centers` (||x - P||² >= R², the soft rows, as the MPC's
    obstacle rows, Eq. 16)."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticCost(2 * np.eye(2), np.array([-6.0, 0.0]), 9.0, x, is_convex=True)
    posts = []
    for P in np.asarray(centers, dtype=float):
        posts.append(
            prog.AddQuadraticConstraint(2 * np.eye(2), -2 * P, radius**2 - P @ P, np.inf, x)
        )
    return prog, posts


def _solve(prog, posts, z0, margin):
    solver = SqpSolver(prog)
    solver.set_soft_rows(posts)
    out = solver.solve(z0, replace(ONE_QP, far_row_margin=margin))
    return solver, out


def _linearized_rows(centers, radius, z0, z):
    """Each post's row linearized at z0, at z: g(z0) + ∇g(z0)·(z - z0) - R²."""
    d = z - z0
    return [(z0 - P) @ (z0 - P) + 2 * (z0 - P) @ d - radius**2 for P in np.asarray(centers, float)]


def test_a_far_post_is_screened_and_the_step_is_the_regular_qps():
    """A post at the start's edge (slack 0.09 m², under the margin of 0.1) and one far
    behind: the far one is screened out of the QP, the near one stops the step, and
    the step is the regular QP's."""
    centers, radius = [(0.6, 0.5), (-5.0, 0.0)], 0.72
    z0 = np.zeros(2)
    plain, reference = _solve(*_walk_past_posts(centers, radius), z0, 0.0)
    screened, out = _solve(*_walk_past_posts(centers, radius), z0, 0.1)
    assert screened.far_row_counts == {"qps": 1, "rows": 1, "full": 0}
    np.testing.assert_allclose(out.z, reference.z, atol=1e-6)
    near, far = _linearized_rows(centers, radius, z0, out.z)
    assert abs(near) <= 1e-6 and far > 1.0
    assert 0.0 < out.z[0] < 3.0


def test_a_screened_row_the_step_would_cross_brings_the_full_qp_back():
    """A post on the path, far from the start (slack 2 m² against a margin of 0.1): the
    screened QP's step runs through its linearized row, so the regular QP is solved in
    full, and its step stops at the row."""
    centers, radius = [(1.5, 0.0)], 0.5
    z0 = np.zeros(2)
    plain, reference = _solve(*_walk_past_posts(centers, radius), z0, 0.0)
    screened, out = _solve(*_walk_past_posts(centers, radius), z0, 0.1)
    assert screened.far_row_counts["rows"] == 1
    assert screened.far_row_counts["full"] == 1
    np.testing.assert_allclose(out.z, reference.z, atol=1e-6)
    (row,) = _linearized_rows(centers, radius, z0, out.z)
    assert abs(row) <= 1e-6  # the post's row is active: the step stops at it
    assert out.z[0] < 1.0  # short of the post's linearized edge at x = 2/3
