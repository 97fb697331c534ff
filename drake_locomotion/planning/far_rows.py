"""The regular QP with the far soft rows screened out (`SqpOptions.far_row_margin`).

The soft rows (`SqpSolver.set_soft_rows`: the MPC's obstacle rows, Eq. 16-17, and the
torso envelope's, `torso.py`; not the priced step-length rows of mpc.soft_step_length)
are mostly far from binding: a cylinder behind the robot,
or the envelope's points on the far side of one. A linearized row whose slack at the
current iterate exceeds the margin (in the row's units: m² for ||z - P||² >= R²) is
handed to PIQP as the row 0 · d >= -1 (its Jacobian entries zero, its finite sides at
∓1), which keeps the QP's sparsity and its solver object. The screened QP's feasible set
contains the regular QP's, so where its solution d meets every screened row's
linearization, lb_I - g_I <= J_I d <= ub_I - g_I, within the QP tolerance, d is the
regular QP's solution (the QP is strictly convex), and the screened rows' multipliers are
zero; else the screened rows d crosses are restored (their true rows put back, the rest
still screened) and the QP solved again, up to RESTORE_ROUNDS times, and only then the
regular QP as it stands (round 16: point-mass obstacle_dead_ahead's one crossing was
settled by one re-solve). A screened QP PIQP finds infeasible is the answer for the regular QP
too (its feasible set holds the regular QP's): no full QP is solved for it, and the SQP
goes on to its QP with slacks (round 15 solved the infeasible hard QP a second time in
full in each of obstacle_dead_ahead's three slowest periods). The exactness check reads
the true J_I, so what the SQP takes is the regular QP's optimum either way (to the QP
tolerance, not to the bit: PIQP's path differs).

What is found once per structure and J_I object (`_Screen`): the soft rows' positions
among the inequality rows, the slots of J_I's data that lie in them (and each slot's
row and column), and the arrays the screened QP is written into. Per QP only those are
touched: the soft rows' bounds read, J_I's data copied into the kept array and the far
rows' slots zeroed, the bounds copied and the far rows' sides written, and the check
summed over the far rows' slots alone (round 15: 0.085 -> 0.03 ms per QP on
online_duck_torso's 1184 rows, glue alone).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from drake_locomotion.planning.qp_patterns import matvec

# Re-solves with the crossed far rows restored before the full QP (0: the full QP at once).
RESTORE_ROUNDS = 2


class _Screen:
    """The screening's index arrays and output arrays for one structure `S` and one J_I
    object `JI` (a CSC matrix whose pattern the structure keeps; its data change)."""

    def __init__(self, solver, JI: sp.csc_matrix):
        self.S, self.source = solver.structure, JI
        positions = np.unique(solver._soft_columns().indices).astype(np.int64)
        # The priced rows (`SqpSolver.set_priced_rows`: the step-length rows of
        # mpc.soft_step_length, Eq. 10, soft for their price) are not screened.
        priced = getattr(solver, "_priced_rows", lambda: np.zeros(0, dtype=np.int64))()
        if len(priced):
            ineq = solver.structure.ineq_rows
            positions = np.setdiff1d(positions, np.searchsorted(ineq, priced))
        where = np.full(JI.shape[0], -1, dtype=np.int64)
        where[positions] = np.arange(positions.size)
        self.positions = positions
        self.slots = np.flatnonzero(where[JI.indices] >= 0)
        self.slot_row = where[JI.indices[self.slots]]  # index into `positions`
        columns = np.repeat(np.arange(JI.shape[1]), np.diff(JI.indptr))
        self.slot_col = columns[self.slots]
        # The soft rows alone as a CSR matrix (row i: positions[i]) on J_I's slots.
        order = np.lexsort((self.slot_col, self.slot_row))
        self.soft_slots = self.slots[order]
        indptr = np.concatenate(
            [[0], np.cumsum(np.bincount(self.slot_row, minlength=positions.size))]
        )
        self.soft = sp.csr_matrix(
            (JI.data[self.soft_slots], self.slot_col[order], indptr),
            shape=(positions.size, JI.shape[1]),
        )
        self.data = JI.data.copy()
        self.M = sp.csc_matrix((self.data, JI.indices, JI.indptr), shape=JI.shape)
        self.hl = np.empty(JI.shape[0])
        self.hu = np.empty(JI.shape[0])

    def far(self, hl: np.ndarray, hu: np.ndarray, margin: float) -> np.ndarray:
        """Which soft rows (a mask over `positions`) have a slack at d = 0 above
        `margin`: min(-h_l, h_u) > margin. Keeps the soft rows' sides for `rows_hold`."""
        p = self.positions
        self.lo, self.hi = hl[p], hu[p]
        return np.minimum(-self.lo, self.hi) > margin

    def screened(self, JI, hl, hu, far: np.ndarray):
        """(J_I, h_l, h_u) with the `far` soft rows written as 0 · d in [∓1] (their
        infinite sides kept infinite), in the kept arrays."""
        np.copyto(self.data, JI.data)
        self.data[self.slots[far[self.slot_row]]] = 0.0
        rows = self.positions[far]
        np.copyto(self.hl, hl)
        np.copyto(self.hu, hu)
        self.hl[rows] = np.where(self.lo[far] > -np.inf, -1.0, -np.inf)
        self.hu[rows] = np.where(self.hi[far] < np.inf, 1.0, np.inf)
        return self.M, self.hl, self.hu

    def crossed(self, JI, far: np.ndarray, d: np.ndarray, tol: float) -> np.ndarray:
        """Which `far` rows (a mask over `positions`) d does not meet within `tol`
        relative to 1 + |side|, h_l <= J_I d <= h_u on their true linearization (J_I d
        over the soft rows alone; the sides those `far` read)."""
        np.take(JI.data, self.soft_slots, out=self.soft.data)
        v = matvec(self.soft, d)
        lo, hi = self.lo, self.hi
        bad = (lo - v > tol * (1.0 + np.abs(lo))) | (v - hi > tol * (1.0 + np.abs(hi)))
        return bad & far


def screen_of(solver, JI: sp.csc_matrix) -> _Screen:
    """The solver's `_Screen` of its current structure and this J_I object (made at the
    MPC's prebuild, `SqpSolver.prepare`, so that a first visit of a structure in the
    loop does not pay for it: 20 of duck_under's 115 QPs were first visits)."""
    screen = getattr(solver, "_far_rows_screen", None)
    if screen is None or screen.S is not solver.structure or screen.source is not JI:
        screen = solver._far_rows_screen = _Screen(solver, JI)
    return screen


def screened_solve(solver, backend, qp, weight: float, margin: float, tol: float):
    """The regular QP `qp` (P, c, J_E, b_E, J_I, h_l, h_u, x_l, x_u) solved on `backend`
    with the soft rows whose slack at d = 0 exceeds `margin` screened out (module
    docstring), checked against those rows' linearization with tolerance `tol`
    (relative to 1 + |bound|); where the check fails, solved again with the crossed rows
    restored (the others still screened, up to RESTORE_ROUNDS times), then in full; an
    infeasible screened QP is returned as the regular QP's answer. Returns the
    backend's (d, y, z, z_b, status); `solver.far_row_counts` counts the screened
    solves, the rows screened, the infeasible screened QPs, the re-solves with crossed
    rows restored and the full solves after failed checks."""
    P, c, JE, bE, JI, hl, hu, xl, xu = qp
    screen = screen_of(solver, JI)
    far = screen.far(hl, hu, margin)
    counts = solver.__dict__.setdefault(
        "far_row_counts", {"qps": 0, "rows": 0, "infeasible": 0, "restored": 0, "full": 0}
    )
    if not far.any():
        return backend.solve(*qp, weight)
    counts["qps"] += 1
    counts["rows"] += int(far.sum())
    for attempt in range(RESTORE_ROUNDS + 1):
        M, hl_s, hu_s = screen.screened(JI, hl, hu, far)
        d, y, z, zb, status = backend.solve(P, c, JE, bE, M, hl_s, hu_s, xl, xu, weight)
        if d is None or not np.all(np.isfinite(d)):
            name = str(status).upper()  # PIQP's PIQP_PRIMAL_INFEASIBLE, Clarabel's PrimalInfeasible
            if "PRIMAL" in name and "INFEASIBLE" in name:  # so is the regular QP (a subset)
                counts["infeasible"] += 1
                return d, y, z, zb, status
            break
        crossed = screen.crossed(JI, far, d, tol)
        if not crossed.any():
            z = np.array(z, dtype=float)
            z[screen.positions[far]] = 0.0
            return d, y, z, zb, status
        if attempt == RESTORE_ROUNDS:
            break
        counts["restored"] += 1
        far = far & ~crossed
    counts["full"] += 1
    return backend.solve(*qp, weight)
