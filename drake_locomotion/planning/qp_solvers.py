"""The QP solvers of the SQP's QP path, one object per program structure:
PIQP's SparseSolver set up once and then `update()`d, or Clarabel (the `clarabel`
package) on the same arrays. Each `solve` returns the step, the multipliers in the QP
convention (H d + c + J_Eᵀ y + J_Iᵀ z + z_b = 0) and a status. A backend may carry
ℓ1-priced slacks in its inequality rows (`slack_columns`: on every row, the elastic QP,
or on a few, the soft rows); `setup` loads a QP without solving it (the MPC's prebuild).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from drake_locomotion.planning.qp_scaling import DiagonalScaling
from drake_locomotion.planning.qp_structure import QpStructure

# PIQP's interior-point iteration limit, unless a solve asks for fewer
# (`SqpOptions.real_time_hard_qp_iterations`) [-].
PIQP_MAX_ITERATIONS = 200


def slack_columns(num_rows: int, rows=None, lower=None, upper=None) -> sp.csc_matrix:
    """The slacks' columns in the inequality rows h_l <= J_I d + E s <= h_u, s >= 0:
    all `num_rows` rows with s⁺ and s⁻ each (E = [I, -I]) when `rows` is None, else one
    slack per finite side of each row in `rows` (+1 for a finite lower side, -1 for a
    finite upper one; `lower`, `upper`: which sides are finite, per row of `rows`)."""
    if rows is None:
        eye = sp.identity(num_rows, format="csc")
        return sp.hstack([eye, -eye], format="csc")
    rows = np.asarray(rows, dtype=np.int64)
    r = np.concatenate([rows[np.asarray(lower, bool)], rows[np.asarray(upper, bool)]])
    sign = np.concatenate([np.ones(int(np.sum(lower))), -np.ones(int(np.sum(upper)))])
    return sp.csc_matrix((sign, (r, np.arange(len(r)))), shape=(num_rows, len(r)))


def _elastic(P, c, JE, JI, xl, xu, E: sp.csc_matrix, weight: float):
    """The QP with slacks s >= 0 in the inequality rows, h_l <= J_I d + E s <= h_u,
    priced at `weight` each (ℓ1); the equality rows stay hard. With the price above the
    rows' multipliers, a QP whose rows are feasible has the same solution with s = 0
    (an exact penalty)."""
    k = E.shape[1]
    P = sp.block_diag([P, sp.csc_matrix((k, k))], format="csc")
    c = np.concatenate([c, np.full(k, weight)])
    JE = sp.hstack([JE, sp.csc_matrix((JE.shape[0], k))], format="csc")
    JI = sp.hstack([JI, E], format="csc")
    xl = np.concatenate([xl, np.zeros(k)])
    xu = np.concatenate([xu, np.full(k, np.inf)])
    return P, c, JE, JI, xl, xu


def _with_columns(A: sp.csc_matrix, E: sp.csc_matrix | None, k: int, rows: int) -> sp.csc_matrix:
    """[A, E] (or [A, 0] with k zero columns when E is None) with `rows` rows, as a CSC
    matrix whose first A.nnz entries are A's, in A's order, and the rest E's."""
    if E is None:
        indptr = np.concatenate([A.indptr, np.full(k, A.indptr[-1])])
        parts = (A.data.copy(), A.indices.copy(), indptr)
    else:
        indptr = np.concatenate([A.indptr, A.indptr[-1] + E.indptr[1:]])
        parts = (np.concatenate([A.data, E.data]), np.concatenate([A.indices, E.indices]), indptr)
    return sp.csc_matrix(parts, shape=(rows, A.shape[1] + k))


def _same(A: sp.csc_matrix, B: sp.csc_matrix) -> bool:
    """Whether two CSC matrices hold the same arrays (shape, pattern, values, order)."""
    return (
        A.shape == B.shape
        and np.array_equal(A.indptr, B.indptr)
        and np.array_equal(A.indices, B.indices)
        and np.array_equal(A.data, B.data)
    )


class _ElasticAssembly:
    """`_elastic`'s matrices for one slack layout, built once and then given only new
    numbers: the QP path's P, J_E and J_I keep their pattern between iterations (the
    same objects, `qp_patterns`), so the elastic P = diag(P, 0), [J_E, 0] and
    [J_I, E] keep theirs, and their data are P's, J_E's and (J_I's, E's). Checked on
    the first call against `_elastic`'s scipy construction, array for array; where they
    differ, every call uses `_elastic` (the QP handed to the solver is `_elastic`'s
    either way). Saves about 0.5 ms per elastic QP (scipy's block_diag and hstack)."""

    def __init__(self, E: sp.csc_matrix):
        self.E = E
        self.key = None
        self.exact = False

    def __call__(self, P, c, JE, JI, xl, xu, weight):
        k = self.E.shape[1]
        key = (id(P), id(JE), id(JI), P.nnz, JE.nnz, JI.nnz, P.shape, JE.shape, JI.shape)
        if key != self.key:
            self.key, self._inputs = key, (P, JE, JI)  # kept: their ids stay theirs
            reference = _elastic(P, c, JE, JI, xl, xu, self.E, weight)
            self.P = _with_columns(P, None, k, P.shape[0] + k)
            self.JE = _with_columns(JE, None, k, JE.shape[0])
            self.JI = _with_columns(JI, self.E, k, JI.shape[0])
            mine = (self.P, self.JE, self.JI)
            self.exact = all(_same(a, reference[i]) for a, i in zip(mine, (0, 2, 3)))
            self.price = np.full(k, weight)
            self.weight = weight
            self.zeros, self.inf = np.zeros(k), np.full(k, np.inf)
            if not self.exact:
                return reference
        if not self.exact:
            return _elastic(P, c, JE, JI, xl, xu, self.E, weight)
        if weight != self.weight:
            self.price, self.weight = np.full(k, weight), weight
        self.P.data[:] = P.data
        self.JE.data[:] = JE.data
        self.JI.data[: JI.nnz] = JI.data
        c = np.concatenate([c, self.price])
        xl = np.concatenate([xl, self.zeros])
        xu = np.concatenate([xu, self.inf])
        return self.P, c, self.JE, self.JI, xl, xu


class _PiqpBackend:
    """One PIQP SparseSolver per structure (and slack layout), set up once and then
    updated. `slacks`: the slack columns E of `slack_columns`, or None (a hard QP);
    `slack` holds the last solution's slack values. `scaled`: a hard QP is handed to
    PIQP in the units of `qp_scaling` (`SqpOptions.qp_scaling`)."""

    def __init__(
        self,
        structure: QpStructure,
        tol: float,
        slacks: sp.csc_matrix | None,
        delta_init: float = 1e-3,
        condensed: bool = False,
        scaled: bool = False,
    ):
        import piqp

        self.s = structure
        self.solver = piqp.SparseSolver()
        st = self.solver.settings
        st.eps_abs = tol
        st.eps_rel = tol
        st.max_iter = PIQP_MAX_ITERATIONS
        st.preconditioner_iter = 0
        # Initial proximal weight of the equality rows (PIQP's default 1e-4). Measured
        # on the MPC's QPs near the end of obstacle_dead_ahead: 60 interior-point
        # iterations with 1e-4, 13-20 with 1e-3 (p95 10.3 -> 3.9 ms per QP); the same
        # 12-13 on the other MPC and long-term QPs; objectives within 1e-8. 1e-3 still
        # takes 51-169 iterations (9-29 ms) on four QPs near the end of
        # obstacle_dead_ahead (benchmarks/mpc_tail_bench.py finds them), 10-11 with
        # 3e-2, which on 344 QPs sampled from the 7 reactive runs kept the median
        # (10-11 iterations), p95 14 (15), max 21 (28), objectives within 5e-9
        # relative; but its steps differ by up to 1e-4, and a 5x push of push_levels
        # (1.5 m/s² at 30° for 1.5 s) then fell: kept at 1e-3 (`SqpSolver.delta_init`
        # sets it per program: the MPC's programs with obstacle rows take 3e-2).
        st.delta_init = delta_init
        st.verbose = False
        self.ready = False
        self.slacks = slacks
        self.elastic = slacks is not None
        self._assembly = _ElasticAssembly(slacks) if self.elastic else None
        self._scaling = DiagonalScaling() if scaled and not self.elastic else None
        if condensed and (slacks is None or slacks.shape[1] < slacks.shape[0]):
            # PIQP's LDLᵀ of the KKT system with the inequality rows condensed, on the
            # hard and the soft QP of the programs that ask for it (the MPC's with
            # obstacle rows, `SqpSolver.condensed_kkt`). Measured on MPC QPs recorded
            # from push_recovery (51), obstacle_dead_ahead (18) and online_duck_torso
            # (43): the same PIQP iterations in 18-22 % less time (2.05 -> 1.66,
            # 2.16 -> 1.73, 3.8 -> 3.0 ms median), steps within 1e-8, 1e-7 and 2e-4; on
            # the elastic QPs (slacks on every row) 7 % slower, so they keep the plain
            # one. On the walking programs only with SqpOptions.condensed_kkt (off: with
            # it multibody push_recovery_3x reached at 2 of 5 push phases, not 3).
            st.kkt_solver = piqp.KKTSolver.sparse_ldlt_cond
        self.slack = np.zeros(0)

    def setup(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight) -> None:
        """Loads a QP without solving it: the first call sets the solver up (its
        symbolic work), later ones update its numbers."""
        if self.elastic:
            P, c, JE, JI, xl, xu = self._assembly(P, c, JE, JI, xl, xu, weight)
        if self._scaling is not None:
            P, c, JE, bE, JI, hl, hu, xl, xu = self._scaling.scale(P, c, JE, bE, JI, hl, hu, xl, xu)
        if not self.ready:
            self.solver.setup(P, c, JE, bE, JI, hl, hu, xl, xu)
            self.ready = True
        else:
            self.solver.update(P=P, c=c, A=JE, b=bE, G=JI, h_l=hl, h_u=hu, x_l=xl, x_u=xu)

    def set_max_iterations(self, limit: int) -> None:
        """PIQP's iteration limit for the next solves; written only when it differs from
        the one this method last set (PIQP_MAX_ITERATIONS at first)."""
        if getattr(self, "_limit", PIQP_MAX_ITERATIONS) != limit:
            self.solver.settings.max_iter = self._limit = limit

    def solve(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight):
        n = P.shape[0]
        self.setup(P, c, JE, bE, JI, hl, hu, xl, xu, weight)
        status = self.solver.solve()
        import piqp

        if status != piqp.PIQP_SOLVED:
            return None, None, None, None, str(status).split(".")[-1]
        r = self.solver.result
        x = r.x  # each read of a result field converts it anew
        self.slack = x[n:].copy()
        if self._scaling is not None:
            return (*self._scaling.unscale(x, r.y, r.z_u - r.z_l, r.z_bu - r.z_bl), "solved")
        return x[:n].copy(), r.y.copy(), r.z_u - r.z_l, (r.z_bu - r.z_bl)[:n], "solved"


class _ClarabelBackend:
    """Clarabel (the `clarabel` package) on the same arrays: equality rows in the zero
    cone, finite inequality sides and variable bounds in the nonnegative cone (a new
    solver per QP). `slacks` as for PIQP."""

    def __init__(
        self,
        structure: QpStructure,
        tol: float,
        slacks: sp.csc_matrix | None,
        delta_init=None,
        condensed: bool = False,
        scaled: bool = False,
    ):
        self.s = structure
        self.tol = tol
        self.slacks = slacks
        self.elastic = slacks is not None
        self.solver = None
        self.slack = np.zeros(0)

    def setup(self, *qp) -> None:
        """Nothing to set up ahead: a new Clarabel solver per QP."""

    def set_max_iterations(self, limit: int) -> None:
        """Clarabel keeps its own limit (it is the retry, not the real-time QP)."""

    def solve(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight):
        import clarabel

        n = P.shape[0]
        if self.elastic:
            P, c, JE, JI, xl, xu = _elastic(P, c, JE, JI, xl, xu, self.slacks, weight)
        N = P.shape[0]
        fu, fl = np.isfinite(hu), np.isfinite(hl)
        bu, bl = np.isfinite(xu), np.isfinite(xl)
        eye = sp.identity(N, format="csr")
        A = sp.vstack([JE, JI[fu], -JI[fl], eye[bu], -eye[bl]], format="csc")
        b = np.concatenate([bE, hu[fu], -hl[fl], xu[bu], -xl[bl]])
        cones = [
            clarabel.ZeroConeT(JE.shape[0]),
            clarabel.NonnegativeConeT(A.shape[0] - JE.shape[0]),
        ]
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = self.tol
        solver = clarabel.DefaultSolver(P, c, A, b, cones, settings)
        sol = solver.solve()
        if str(sol.status) not in ("Solved", "SolverStatus.Solved"):
            return None, None, None, None, str(sol.status)
        zz = np.asarray(sol.z)
        mE, mu, ml, nbu = JE.shape[0], int(fu.sum()), int(fl.sum()), int(bu.sum())
        y = zz[:mE]
        zi = np.zeros(len(hu))
        zi[fu] += zz[mE : mE + mu]
        zi[fl] -= zz[mE + mu : mE + mu + ml]
        zb = np.zeros(N)
        zb[bu] += zz[mE + mu + ml : mE + mu + ml + nbu]
        zb[bl] -= zz[mE + mu + ml + nbu :]
        self.slack = np.asarray(sol.x)[n:].copy()
        return np.asarray(sol.x)[:n], y, zi, zb[:n], "solved"


BACKENDS = {"piqp": _PiqpBackend, "clarabel": _ClarabelBackend}
