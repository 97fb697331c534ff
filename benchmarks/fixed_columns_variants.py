"""Two ways to hand PIQP a regular QP without the variables single-entry equality rows
fix, for `flight_reduced_qp_bench.py` (issue 9; not used by the library: measured in
round 17 on jump_slope's flight QPs, neither beats PIQP's condensed KKT solver alone
once its own numpy is counted). Not a benchmark to run: the bench imports it.

`FixedEliminated` (built in round 15 as `SqpOptions.eliminate_fixed`, removed at that
round's review; commit 4ee8761): the columns substituted out.
`FixedAsBounds` (round 17): each such row turned into the bound b / a <= d_j <= b / a.

A single-entry equality row a d_j = b of the linearized program (the MPC's initial state,
Eq. 19's c(0) = c₀ and ċ(0) = ċ₀, a fixed foothold, a flight's fixed variables) fixes
the step's variable j at d_j = b / a. `FixedEliminated` hands PIQP the QP over the other
variables r, with the fixed ones substituted:

    min ½ d_rᵀ P_rr d_r + (c_r + P_rf d_f)ᵀ d_r
    s.t. J_E,kr d_r = b_E,k - J_E,kf d_f,  h - J_I,f d_f <= J_I,r d_r <= h_u - J_I,f d_f,
         x_l,r <= d_r <= x_u,r

(k: the equality rows that are not eliminated), whose solution is the full QP's on r
(the feasible sets correspond one to one). The eliminated rows' multipliers come from
stationarity on their column, H_fd + c_f + J_E,:fᵀ y + J_I,:fᵀ z + z_b,f = 0 with z_b,f
= 0 (the bound's share is the row's): y_s = -(H_f d + c_f + Σ_{i≠s} J_E,if y_i +
J_I,:fᵀ z) / a. So the step, y, z and z_b satisfy the full QP's KKT conditions to
PIQP's tolerance on the reduced one, and the SQP's KKT residual reads them as before.

Found once per pattern (P's, J_E's and J_I's index arrays: the structure's, kept
between QPs): the eliminated rows and columns, the reduced matrices as CSC patterns
whose data are takes of the full data, and the few slots that couple r and f (the
substitution's sums and the recovery's). A column is eliminated when exactly one
single-entry equality row holds it; a QP whose fixed value lies outside its column's
bounds, or whose coefficient a is below 1e-12 in size, is solved in full.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

_TINY = 1e-12  # a single-entry row's coefficient below this: the QP is solved in full


def _columns(A: sp.csc_matrix) -> np.ndarray:
    """Each CSC slot's column."""
    return np.repeat(np.arange(A.shape[1]), np.diff(A.indptr))


def _reduced(A: sp.csc_matrix, keep_rows: np.ndarray, keep_cols: np.ndarray):
    """(slots, CSC matrix) of A restricted to the rows and columns of the two boolean
    masks: the slots of A.data it takes (in CSC order), the matrix with those data."""
    cols = _columns(A)
    slots = np.flatnonzero(keep_rows[A.indices] & keep_cols[cols])
    row_new = np.cumsum(keep_rows) - 1
    col_new = np.cumsum(keep_cols) - 1
    nc = int(keep_cols.sum())
    counts = np.bincount(col_new[cols[slots]], minlength=nc)
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(A.indptr.dtype)
    M = sp.csc_matrix(
        (A.data[slots].copy(), row_new[A.indices[slots]].astype(A.indices.dtype), indptr),
        shape=(int(keep_rows.sum()), nc),
    )
    return slots, M


class _Pattern:
    """The elimination's index arrays for one (P, J_E, J_I) pattern."""

    def __init__(self, P, JE, JI):
        self.key = (P.indices, P.indptr, JE.indices, JE.indptr, JI.indices, JI.indptr)
        n, mE = P.shape[0], JE.shape[0]
        je_cols = _columns(JE)
        single = np.bincount(JE.indices, minlength=mE) == 1
        s_slots = np.flatnonzero(single[JE.indices])
        per_col = np.bincount(je_cols[s_slots], minlength=n)
        s_slots = s_slots[per_col[je_cols[s_slots]] == 1]  # one such row per column
        self.s_slots, self.s_rows, self.f = s_slots, JE.indices[s_slots], je_cols[s_slots]
        fixed = np.zeros(n, dtype=bool)
        fixed[self.f] = True
        self.fixed, self.free = fixed, np.flatnonzero(~fixed)
        # Kept: the equality rows with an entry in a free column (a row on fixed
        # columns alone holds once they are fixed; its multiplier is left at zero).
        keep_eq = np.bincount(JE.indices[~fixed[je_cols]], minlength=mE) > 0
        self.keep_eq = np.flatnonzero(keep_eq)
        where_f = np.full(n, -1)
        where_f[self.f] = np.arange(self.f.size)
        where_r = np.cumsum(~fixed) - 1
        # The reduced matrices.
        self.P_slots, self.P = _reduced(P, ~fixed, ~fixed)
        self.JE_slots, self.JE = _reduced(JE, keep_eq, ~fixed)
        self.JI_slots, self.JI = _reduced(JI, np.ones(JI.shape[0], dtype=bool), ~fixed)
        # P's slots with one index in f and one in r: (P_rf d_f)'s terms.
        pr, pc = P.indices, _columns(P)
        cross = np.flatnonzero(fixed[pr] != fixed[pc])
        row_is_f = fixed[pr[cross]]
        self.Pc_slots = cross
        self.Pc_target = where_r[np.where(row_is_f, pc[cross], pr[cross])]
        self.Pc_source = np.where(row_is_f, pr[cross], pc[cross])
        # H_f d's terms: every P slot touching f, each side of it that lies in f.
        touch = np.flatnonzero(fixed[pr] | fixed[pc])
        a_side = touch[fixed[pr[touch]]]  # the slot's row in f: (P d)_row += P d_col
        b_side = touch[fixed[pc[touch]] & (pr[touch] != pc[touch])]  # P^T part
        self.Hf_slots = np.concatenate([a_side, b_side])
        self.Hf_target = where_f[np.concatenate([pr[a_side], pc[b_side]])]
        self.Hf_source = np.concatenate([pc[a_side], pr[b_side]])
        # J_E's slots in f's columns other than the single-entry ones; J_I's in f's.
        other = np.flatnonzero(fixed[je_cols])
        other = other[~np.isin(other, s_slots)]
        self.Ef_slots, self.Ef_col, self.Ef_row = other, je_cols[other], JE.indices[other]
        self.Ef_target = where_f[self.Ef_col]
        ji_cols = _columns(JI)
        inf = np.flatnonzero(fixed[ji_cols])
        self.If_slots, self.If_col, self.If_row = inf, ji_cols[inf], JI.indices[inf]
        self.If_target = where_f[self.If_col]
        self.n, self.mE, self.mI = n, mE, JI.shape[0]

    def matches(self, P, JE, JI) -> bool:
        k = (P.indices, P.indptr, JE.indices, JE.indptr, JI.indices, JI.indptr)
        return all(a is b for a, b in zip(k, self.key))


class _ReducedBackend:
    """What both backends below share: the backend `inner` solving the changed QP, the
    `full_backend` for the QPs it cannot take, and their counts."""

    def __init__(self, inner, full_backend):
        self.inner, self.full = inner, full_backend
        self.slacks, self.slack = None, np.zeros(0)
        self._pattern = None
        self.counts = {"qps": 0, "columns": 0, "full": 0}

    def set_max_iterations(self, limit: int) -> None:
        self.inner.set_max_iterations(limit)
        self.full.set_max_iterations(limit)


class FixedEliminated(_ReducedBackend):
    """A hard-QP backend (`qp_solvers`' PIQP or Clarabel object, `inner`, set up on the
    reduced QP) that solves the regular QP with its fixed variables eliminated (module
    docstring); the same `solve` signature and answers as `inner` on the full QP.
    `counts`: the QPs solved reduced, the columns eliminated, and the QPs solved in
    full (`full_backend`) because a fixed value left its bounds or a coefficient
    vanished."""

    def _reduced_qp(self, P, c, JE, bE, JI, hl, hu, xl, xu):
        """(pattern, a, d with d_f set, the reduced QP), or None where the QP is to be
        solved in full."""
        p = self._pattern
        if p is None or not p.matches(P, JE, JI):
            p = self._pattern = _Pattern(P, JE, JI)
        a = JE.data[p.s_slots]
        if p.f.size == 0 or np.any(np.abs(a) < _TINY):
            return None
        df = bE[p.s_rows] / a
        if np.any(df < xl[p.f]) or np.any(df > xu[p.f]):
            return None
        d = np.zeros(p.n)
        d[p.f] = df
        r = p.free
        np.take(P.data, p.P_slots, out=p.P.data)
        np.take(JE.data, p.JE_slots, out=p.JE.data)
        np.take(JI.data, p.JI_slots, out=p.JI.data)
        cr = c[r] + np.bincount(p.Pc_target, P.data[p.Pc_slots] * d[p.Pc_source], minlength=r.size)
        shift_E = np.bincount(p.Ef_row, JE.data[p.Ef_slots] * d[p.Ef_col], minlength=p.mE)
        shift_I = np.bincount(p.If_row, JI.data[p.If_slots] * d[p.If_col], minlength=p.mI)
        qp = (p.P, cr, p.JE, (bE - shift_E)[p.keep_eq], p.JI, hl - shift_I, hu - shift_I)
        return p, a, d, qp + (xl[r], xu[r])

    def setup(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight) -> None:
        """Loads the reduced QP into `inner` and the full one into `full` without
        solving either (the MPC's prebuild: no PIQP set-up in the loop)."""
        self.full.setup(P, c, JE, bE, JI, hl, hu, xl, xu, weight)
        reduced = self._reduced_qp(P, c, JE, bE, JI, hl, hu, xl, xu)
        if reduced is not None:
            self.inner.setup(*reduced[3], weight)

    def solve(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight):
        reduced = self._reduced_qp(P, c, JE, bE, JI, hl, hu, xl, xu)
        if reduced is None:
            self.counts["full"] += 1
            return self.full.solve(P, c, JE, bE, JI, hl, hu, xl, xu, weight)
        p, a, d, qp = reduced
        d_r, y_r, z, zb_r, status = self.inner.solve(*qp, weight)
        if d_r is None:
            return d_r, y_r, z, zb_r, status
        self.counts["qps"] += 1
        self.counts["columns"] += int(p.f.size)
        d[p.free] = d_r
        y = np.zeros(p.mE)
        y[p.keep_eq] = y_r
        nf = p.f.size
        stationarity = (
            np.bincount(p.Hf_target, P.data[p.Hf_slots] * d[p.Hf_source], minlength=nf)
            + c[p.f]
            + np.bincount(p.Ef_target, JE.data[p.Ef_slots] * y[p.Ef_row], minlength=nf)
            + np.bincount(p.If_target, JI.data[p.If_slots] * z[p.If_row], minlength=nf)
        )
        y[p.s_rows] = -stationarity / a
        zb = np.zeros(p.n)
        zb[p.free] = zb_r
        return d, y, z, zb, status


class _BoundsPattern:
    """`FixedAsBounds`' index arrays for one J_E pattern: the single-entry rows that fix
    a column no other such row holds, and the slots of the other rows."""

    def __init__(self, JE: sp.csc_matrix):
        self.key = (JE.indices, JE.indptr)
        n, mE = JE.shape[1], JE.shape[0]
        je_cols = _columns(JE)
        single = np.bincount(JE.indices, minlength=mE) == 1
        s_slots = np.flatnonzero(single[JE.indices])
        per_col = np.bincount(je_cols[s_slots], minlength=n)
        s_slots = s_slots[per_col[je_cols[s_slots]] == 1]
        self.s_slots, self.s_rows, self.f = s_slots, JE.indices[s_slots], je_cols[s_slots]
        drop = np.zeros(mE, dtype=bool)
        drop[self.s_rows] = True
        self.keep_eq = np.flatnonzero(~drop)
        self.JE_slots, self.JE = _reduced(JE, ~drop, np.ones(n, dtype=bool))
        self.n, self.mE = n, mE

    def matches(self, JE) -> bool:
        return JE.indices is self.key[0] and JE.indptr is self.key[1]


class FixedAsBounds(_ReducedBackend):
    """A hard-QP backend (`inner`, set up on the QP below) that hands PIQP the regular QP
    with each single-entry equality row a d_j = b turned into the bound b / a <= d_j <=
    b / a on its column (the row left out of J_E): the same feasible set and solution.
    The row's multiplier is the bound's, y_s = z_b,j / a, and z_b,j = 0 on the full QP.
    A column with a finite bound of its own, or a coefficient below 1e-12 in size, sends
    the QP to `full_backend`."""

    def _bounded_qp(self, P, c, JE, bE, JI, hl, hu, xl, xu):
        p = self._pattern
        if p is None or not p.matches(JE):
            p = self._pattern = _BoundsPattern(JE)
        a = JE.data[p.s_slots]
        if p.f.size == 0 or np.any(np.abs(a) < _TINY):
            return None
        if np.isfinite(xl[p.f]).any() or np.isfinite(xu[p.f]).any():
            return None
        df = bE[p.s_rows] / a
        np.take(JE.data, p.JE_slots, out=p.JE.data)
        xl, xu = xl.copy(), xu.copy()
        xl[p.f] = df
        xu[p.f] = df
        return p, a, (P, c, p.JE, bE[p.keep_eq], JI, hl, hu, xl, xu)

    def setup(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight) -> None:
        self.full.setup(P, c, JE, bE, JI, hl, hu, xl, xu, weight)
        bounded = self._bounded_qp(P, c, JE, bE, JI, hl, hu, xl, xu)
        if bounded is not None:
            self.inner.setup(*bounded[2], weight)

    def solve(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight):
        bounded = self._bounded_qp(P, c, JE, bE, JI, hl, hu, xl, xu)
        if bounded is None:
            self.counts["full"] += 1
            return self.full.solve(P, c, JE, bE, JI, hl, hu, xl, xu, weight)
        p, a, qp = bounded
        d, y_r, z, zb, status = self.inner.solve(*qp, weight)
        if d is None:
            return d, y_r, z, zb, status
        self.counts["qps"] += 1
        self.counts["columns"] += int(p.f.size)
        y = np.zeros(p.mE)
        y[p.keep_eq] = y_r
        y[p.s_rows] = zb[p.f] / a
        zb[p.f] = 0.0
        return d, y, z, zb, status
