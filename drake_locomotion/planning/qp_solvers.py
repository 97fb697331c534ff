"""The QP solvers of the SQP's QP path, one object per program structure:
PIQP's SparseSolver set up once and then `update()`d, or Clarabel (the `clarabel`
package) on the same arrays. Each `solve` returns the step, the multipliers in the QP
convention (H d + c + J_Eᵀ y + J_Iᵀ z + z_b = 0) and a status.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from drake_locomotion.planning.qp_structure import QpStructure


def _elastic(P, c, JE, JI, xl, xu, k: int, weight: float):
    """The elastic QP: slacks s⁺, s⁻ >= 0 on the k inequality rows, h_l <= J_I d + s⁺ -
    s⁻ <= h_u, priced at `weight` each (ℓ1); the equality rows stay hard."""
    P = sp.block_diag([P, sp.csc_matrix((2 * k, 2 * k))], format="csc")
    c = np.concatenate([c, np.full(2 * k, weight)])
    JE = sp.hstack([JE, sp.csc_matrix((JE.shape[0], 2 * k))], format="csc")
    eye = sp.identity(k, format="csc")
    JI = sp.hstack([JI, eye, -eye], format="csc")
    xl = np.concatenate([xl, np.zeros(2 * k)])
    xu = np.concatenate([xu, np.full(2 * k, np.inf)])
    return P, c, JE, JI, xl, xu


class _PiqpBackend:
    """One PIQP SparseSolver per structure, set up once and then updated."""

    def __init__(self, structure: QpStructure, tol: float, elastic: bool):
        import piqp

        self.s = structure
        self.elastic = elastic
        self.solver = piqp.SparseSolver()
        st = self.solver.settings
        st.eps_abs = tol
        st.eps_rel = tol
        st.max_iter = 200
        st.preconditioner_iter = 0
        # Initial proximal weight of the equality rows (PIQP's default 1e-4). Measured
        # on the MPC's QPs near the end of obstacle_dead_ahead: 60 interior-point
        # iterations with 1e-4, 13-20 with 1e-3 (p95 10.3 -> 3.9 ms per QP); the same
        # 12-13 on the other MPC and long-term QPs; objectives within 1e-8.
        st.delta_init = 1e-3
        st.verbose = False
        self.ready = False
        self.k = len(structure.ineq_rows) if elastic else 0

    def solve(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight):
        n = P.shape[0]
        if self.elastic:
            P, c, JE, JI, xl, xu = _elastic(P, c, JE, JI, xl, xu, self.k, weight)
        if not self.ready:
            self.solver.setup(P, c, JE, bE, JI, hl, hu, xl, xu)
            self.ready = True
        else:
            self.solver.update(P=P, c=c, A=JE, b=bE, G=JI, h_l=hl, h_u=hu, x_l=xl, x_u=xu)
        status = self.solver.solve()
        import piqp

        if status != piqp.PIQP_SOLVED:
            return None, None, None, None, str(status).split(".")[-1]
        r = self.solver.result
        return (
            r.x[:n].copy(),
            r.y.copy(),
            (r.z_u - r.z_l).copy(),
            (r.z_bu - r.z_bl)[:n].copy(),
            "solved",
        )


class _ClarabelBackend:
    """Clarabel (the `clarabel` package) on the same arrays: equality rows in the zero
    cone, finite inequality sides and variable bounds in the nonnegative cone."""

    def __init__(self, structure: QpStructure, tol: float, elastic: bool):
        self.s = structure
        self.tol = tol
        self.elastic = elastic
        self.solver = None
        self.k = len(structure.ineq_rows) if elastic else 0

    def solve(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight):
        import clarabel

        n = P.shape[0]
        if self.elastic:
            P, c, JE, JI, xl, xu = _elastic(P, c, JE, JI, xl, xu, self.k, weight)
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
        return np.asarray(sol.x)[:n], y, zi, zb[:n], "solved"


BACKENDS = {"piqp": _PiqpBackend, "clarabel": _ClarabelBackend}
