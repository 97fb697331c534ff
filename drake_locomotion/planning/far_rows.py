"""The regular QP with the far soft rows screened out (`SqpOptions.far_row_margin`).

The soft rows (`SqpSolver.set_soft_rows`: the MPC's obstacle rows, Eq. 16-17, and the
torso envelope's, `torso.py`) are mostly far from binding: a cylinder behind the robot,
or the envelope's points on the far side of one. A linearized row whose slack at the
current iterate exceeds the margin (in the row's units: m² for ||z - P||² >= R²) is
handed to PIQP as the row 0 · d >= -1 (its Jacobian entries zero, its finite sides at
∓1), which keeps the QP's sparsity and its solver object. The screened QP's feasible set
contains the regular QP's, so where its solution d meets every screened row's
linearization, lb_I - g_I <= J_I d <= ub_I - g_I, within the QP tolerance, d is the
regular QP's solution (the QP is strictly convex), and the screened rows' multipliers are
zero; else the regular QP is solved as it stands. The exactness check reads the true
J_I, so what the SQP takes is the regular QP's optimum either way (to the QP tolerance,
not to the bit: PIQP's path differs).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def _soft_positions(solver) -> np.ndarray:
    """The soft rows' positions among the structure's inequality rows, read off the
    soft QP's slack columns (`SqpSolver._soft_columns`, found at the MPC's prebuild)."""
    S = solver.structure
    cached = getattr(solver, "_far_rows_cache", None)
    if cached is None or cached[0] is not S:
        positions = np.unique(solver._soft_columns().indices).astype(np.int64)
        cached = solver._far_rows_cache = (S, positions, {})
    return cached[1]


def _screened_matrix(solver, JI: sp.csc_matrix) -> sp.csc_matrix:
    """A CSC matrix on J_I's pattern arrays whose data the screening writes (J_I's own
    object is the structure's, read again by the KKT residual); one per J_I object."""
    store = solver._far_rows_cache[2]
    if store.get("source") is not JI:
        store["source"] = JI
        store["JI"] = sp.csc_matrix((JI.data.copy(), JI.indices, JI.indptr), shape=JI.shape)
    return store["JI"]


def screened_solve(solver, backend, qp, weight: float, margin: float, tol: float):
    """The regular QP `qp` (P, c, J_E, b_E, J_I, h_l, h_u, x_l, x_u) solved on `backend`
    with the soft rows whose slack at d = 0 exceeds `margin` screened out (module
    docstring), checked against those rows' linearization with tolerance `tol`
    (relative to 1 + |bound|), and solved again in full where the check fails. Returns
    the backend's (d, y, z, z_b, status); `solver.far_row_counts` counts the screened
    solves, the rows screened and the full solves after a failed check."""
    P, c, JE, bE, JI, hl, hu, xl, xu = qp
    positions = _soft_positions(solver)
    slack = np.minimum(-hl[positions], hu[positions])
    far = positions[slack > margin]
    counts = solver.__dict__.setdefault("far_row_counts", {"qps": 0, "rows": 0, "full": 0})
    if far.size == 0:
        return backend.solve(*qp, weight)
    row_far = np.zeros(JI.shape[0], dtype=bool)
    row_far[far] = True
    M = _screened_matrix(solver, JI)
    M.data[:] = JI.data
    M.data[row_far[M.indices]] = 0.0
    hl_s, hu_s = hl.copy(), hu.copy()
    hl_s[far] = np.where(np.isfinite(hl[far]), -1.0, -np.inf)
    hu_s[far] = np.where(np.isfinite(hu[far]), 1.0, np.inf)
    d, y, z, zb, status = backend.solve(P, c, JE, bE, M, hl_s, hu_s, xl, xu, weight)
    counts["qps"] += 1
    counts["rows"] += int(far.size)
    if d is not None and np.all(np.isfinite(d)):
        v = (JI @ d)[far]
        lo, hi = hl[far], hu[far]
        below = lo - v > tol * (1.0 + np.abs(lo))
        above = v - hi > tol * (1.0 + np.abs(hi))
        if not (np.any(below) or np.any(above)):
            z = z.copy()
            z[far] = 0.0
            return d, y, z, zb, status
    counts["full"] += 1
    return backend.solve(*qp, weight)
