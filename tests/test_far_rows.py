"""The regular QP with the far soft rows screened out (`SqpOptions.far_row_margin`,
`planning/far_rows.py`) gives the regular QP's step: where the screened QP's step keeps
clear of every screened row it is taken, where it would cross some the QP is solved again
with those rows restored, and where the screened QP is infeasible so is the regular QP (the
QP with slacks follows, no full QP); either way every row of the step's linearization
holds."""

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
    counts = screened.far_row_counts
    assert (counts["qps"], counts["rows"], counts["restored"], counts["full"]) == (1, 1, 0, 0)
    np.testing.assert_allclose(out.z, reference.z, atol=1e-6)
    near, far = _linearized_rows(centers, radius, z0, out.z)
    assert abs(near) <= 1e-6 and far > 1.0
    assert 0.0 < out.z[0] < 3.0


def test_a_screened_row_the_step_would_cross_is_restored_and_the_others_stay_screened():
    """A post on the path, far from the start (slack 2 m² against a margin of 0.1), and
    one far behind: the screened QP's step runs through the first post's linearized row,
    so the QP is solved again with that row restored (the post behind still screened,
    no full QP), and its step stops at the row: the regular QP's step."""
    centers, radius = [(1.5, 0.0), (-5.0, 0.0)], 0.5
    z0 = np.zeros(2)
    plain, reference = _solve(*_walk_past_posts(centers, radius), z0, 0.0)
    screened, out = _solve(*_walk_past_posts(centers, radius), z0, 0.1)
    counts = screened.far_row_counts
    assert (counts["rows"], counts["restored"], counts["full"]) == (2, 1, 0)
    np.testing.assert_allclose(out.z, reference.z, atol=1e-6)
    row, behind = _linearized_rows(centers, radius, z0, out.z)
    assert abs(row) <= 1e-6  # the post's row is active: the step stops at it
    assert behind > 1.0
    assert out.z[0] < 1.0  # short of the post's linearized edge at x = 2/3


def test_an_infeasible_screened_qp_goes_to_the_soft_qp_without_a_full_qp():
    """The start inside two posts whose linearized rows contradict each other (x <= -0.11
    and x >= 0.11), and a far post: the screened QP is infeasible, so the regular QP
    (whose rows include the screened QP's) is too; no full QP is solved and the QP with
    slacks gives the step the unscreened SQP takes."""
    centers, radius = [(0.5, 0.0), (-0.5, 0.0), (5.0, 5.0)], 0.6
    z0 = np.zeros(2)
    plain, reference = _solve(*_walk_past_posts(centers, radius), z0, 0.0)
    screened, out = _solve(*_walk_past_posts(centers, radius), z0, 0.1)
    counts = screened.far_row_counts
    assert (counts["rows"], counts["infeasible"], counts["full"]) == (1, 1, 0)
    np.testing.assert_allclose(out.z, reference.z, atol=1e-9)
    assert np.all(np.isfinite(out.z))


class _SoftSolver:
    """What `far_rows._Screen` reads off an SqpSolver: its structure and the soft
    rows' slack columns (one entry per slack, in the soft row)."""

    def __init__(self, soft_rows):
        import scipy.sparse as sp

        self.structure = object()
        rows = np.asarray(soft_rows)
        self._columns = sp.csc_matrix(
            (np.ones(rows.size), (rows, np.arange(rows.size))), shape=(12, rows.size)
        )

    def _soft_columns(self):
        return self._columns


def test_the_screen_zeroes_the_far_soft_rows_only_and_checks_their_true_rows():
    """On a random J_I (12 rows, 7 soft of them, one- and two-sided): the screened
    matrix is J_I with exactly the far soft rows zeroed, their sides ∓1 (infinite ones
    kept), every other row and side untouched; the check finds a step that crosses a
    far row's true linearization and passes one that keeps to them."""
    import scipy.sparse as sp

    from drake_locomotion.planning.far_rows import screen_of

    rng = np.random.default_rng(5)
    dense = rng.normal(size=(12, 6)) * (rng.random((12, 6)) < 0.7)
    JI = sp.csc_matrix(dense)
    soft = [1, 2, 4, 6, 7, 9, 11]
    hl = np.array([-1.0, -5.0, -0.01, -np.inf, -3.0, -0.2, -4.0, -np.inf, -2.0, -6.0, 0.0, -3.0])
    hu = np.array([1.0, np.inf, np.inf, 2.0, 4.0, 0.2, np.inf, 5.0, np.inf, 0.05, 1.0, np.inf])
    solver = _SoftSolver(soft)
    screen = screen_of(solver, JI)
    far = screen.far(hl, hu, 0.1)
    far_rows = [r for r in soft if min(-hl[r], hu[r]) > 0.1]
    assert sorted(screen.positions[far]) == far_rows == [1, 4, 6, 7, 11]
    M, hl_s, hu_s = screen.screened(JI, hl, hu, far)
    expected = dense.copy()
    expected[far_rows] = 0.0
    np.testing.assert_array_equal(M.toarray(), expected)
    others = [r for r in range(12) if r not in far_rows]
    np.testing.assert_array_equal(hl_s[others], hl[others])
    np.testing.assert_array_equal(hu_s[others], hu[others])
    np.testing.assert_array_equal(hl_s[far_rows], [-1.0, -1.0, -1.0, -np.inf, -1.0])
    np.testing.assert_array_equal(hu_s[far_rows], [np.inf, 1.0, np.inf, 1.0, np.inf])
    assert screen_of(solver, JI) is screen  # kept for the structure and J_I object
    # A step on which every far row holds, then one scaled until a far row breaks.
    d = rng.normal(size=6) * 1e-3
    assert np.all((dense @ d)[far_rows] >= hl[far_rows])
    assert not screen.crossed(JI, far, d, 1e-9).any()
    v = dense @ d
    row = 4
    scale = (hu[row] * 1.5) / v[row] if v[row] > 0 else (hl[row] * 1.5) / v[row]
    crossed = screen.crossed(JI, far, d * scale, 1e-9)
    assert crossed[list(screen.positions).index(row)] and not (crossed & ~far).any()
