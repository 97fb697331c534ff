"""The regular QP with its fixed variables eliminated (`SqpOptions.eliminate_fixed`,
`planning/fixed_columns.py`) is the full QP: the step meets every row and bound of the
full QP, and the step with the recovered multipliers satisfies the full QP's
stationarity (H d + c + J_Eᵀ y + J_Iᵀ z + z_b = 0), with the eliminated rows' multipliers
included; a QP whose fixed value lies outside its bounds is handed back in full."""

from dataclasses import replace

import numpy as np
import scipy.sparse as sp
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning.fixed_columns import FixedEliminated
from drake_locomotion.planning.qp_solvers import BACKENDS
from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.scenario import SqpOptions

TOL = 1e-9


def _qp(seed: int = 3):
    """A strictly convex QP over 8 variables: variables 0 and 5 fixed by single-entry
    equality rows (coefficients 2 and -0.5), a coupling equality row over 1, 2 and the
    fixed 0, a row over the fixed 5 alone kept consistent, inequality rows that bind,
    and bounds on a free variable that bind."""
    rng = np.random.default_rng(seed)
    n = 8
    L = rng.normal(size=(n, n))
    H = L @ L.T + n * np.eye(n)
    H[0, 5] = H[5, 0] = 1.5  # couples the two fixed variables too
    P = sp.csc_matrix(np.triu(H))
    c = rng.normal(size=n) * 5.0
    JE = sp.csc_matrix(
        np.array(
            [
                [2.0, 0, 0, 0, 0, 0, 0, 0],  # d0 = 0.3
                [1.0, 1.0, -1.0, 0, 0, 0, 0, 0],  # d0 + d1 - d2 = 0.2
                [0, 0, 0, 0, 0, -0.5, 0, 0],  # d5 = -0.8
            ]
        )
    )
    bE = np.array([0.6, 0.2, 0.4])
    JI = rng.normal(size=(6, n)) * (rng.random((6, n)) < 0.6)
    JI[0, 0], JI[1, 5] = 1.0, 2.0  # rows on the fixed columns
    JI = sp.csc_matrix(JI)
    hl = np.array([-0.1, -np.inf, -0.2, -1.0, -np.inf, -0.05])
    hu = np.array([0.1, 0.3, np.inf, 1.0, 0.02, 0.05])
    xl = np.full(n, -np.inf)
    xu = np.full(n, np.inf)
    xl[3], xu[3] = -0.01, 0.01
    xl[0], xu[0] = -1.0, 1.0  # the fixed value 0.3 lies inside
    return P, c, JE, bE, JI, hl, hu, xl, xu


def _backends():
    full = BACKENDS["piqp"](None, TOL, None, 1e-3)
    return full, FixedEliminated(BACKENDS["piqp"](None, TOL, None, 1e-3), full)


def test_the_eliminated_qp_step_and_multipliers_satisfy_the_full_qps_kkt_conditions():
    qp = _qp()
    P, c, JE, bE, JI, hl, hu, xl, xu = qp
    full, eliminated = _backends()
    d_full = full.solve(*qp, 1.0)[0]
    d, y, z, zb, status = eliminated.solve(*qp, 1.0)
    assert status == "solved"
    assert eliminated.counts == {"qps": 1, "columns": 2, "full": 0}
    np.testing.assert_allclose(d[[0, 5]], [0.3, -0.8], atol=1e-12)
    np.testing.assert_allclose(JE @ d, bE, atol=1e-8)
    assert np.all(JI @ d >= hl - 1e-7) and np.all(JI @ d <= hu + 1e-7)
    assert np.all(d >= xl - 1e-7) and np.all(d <= xu + 1e-7)
    # Inequality rows and a bound bind (the test is not about an unconstrained QP).
    assert np.sum(np.abs(z) > 1e-6) >= 1 and abs(zb[3]) > 1e-6
    H = P + P.T - sp.diags(P.diagonal())
    stationarity = H @ d + c + JE.T @ y + JI.T @ z + zb
    assert np.max(np.abs(stationarity)) < 1e-6
    assert abs(y[0]) > 1e-6 and abs(y[2]) > 1e-6  # the eliminated rows carry force
    np.testing.assert_allclose(d, d_full, atol=1e-6)


def test_a_fixed_value_outside_its_bounds_is_solved_in_full():
    P, c, JE, bE, JI, hl, hu, xl, xu = _qp()
    xu = xu.copy()
    xu[0] = 0.2  # d0 = 0.3 is then infeasible: the full QP answers
    full, eliminated = _backends()
    d, *_, status = eliminated.solve(P, c, JE, bE, JI, hl, hu, xl, xu, 1.0)
    assert eliminated.counts["full"] == 1 and eliminated.counts["qps"] == 0
    assert d is None and status != "solved"


def _fixed_start_program():
    """x (3 variables) pulled to (2, -1, 0.5) with x0 fixed at 0.25 by a linear
    equality (a single-entry row, as the MPC's initial state) and x1 + x2 <= 0.4."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(3, "x")
    goal = np.array([2.0, -1.0, 0.5])
    prog.AddQuadraticCost(2 * np.eye(3), -2 * goal, goal @ goal, x, is_convex=True)
    prog.AddLinearEqualityConstraint(np.array([[1.0, 0.0, 0.0]]), [0.25], x)
    prog.AddLinearConstraint(np.array([[0.0, 1.0, 1.0]]), [-np.inf], [0.4], x)
    prog.AddQuadraticConstraint(np.diag([0, 2.0, 2.0]), np.zeros(3), -np.inf, 4.0, x)
    return prog


def test_the_sqp_with_eliminated_columns_reaches_the_full_sqps_optimum():
    options = SqpOptions(max_iterations=20, hessian="projected")
    z0 = np.array([0.0, 0.5, 0.5])
    plain = SqpSolver(_fixed_start_program()).solve(z0, options)
    solver = SqpSolver(_fixed_start_program())
    out = solver.solve(z0, replace(options, eliminate_fixed=True))
    assert plain.success and out.success
    assert abs(out.z[0] - 0.25) < 1e-9
    assert out.z[1] + out.z[2] <= 0.4 + 1e-7
    np.testing.assert_allclose(out.z, plain.z, atol=1e-6)
    (backend,) = [b for k, b in solver._backends.items() if k[0] == "eliminated"]
    assert backend.counts["qps"] >= 1 and backend.counts["columns"] >= backend.counts["qps"]
