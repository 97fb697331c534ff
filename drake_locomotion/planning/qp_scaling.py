"""A diagonal scaling of the regular QP handed to PIQP (`SqpOptions.qp_scaling`, opt-in).

Not one of the paper's equations: a change of units of the QP of one SQP iteration
(min ½ dᵀ H d + cᵀ d s.t. J_E d = b_E, h_l <= J_I d <= h_u, x_l <= d <= x_u). With
d = D d̃, the rows multiplied by E (equality) and F (inequality) and the cost by σ, PIQP
solves min ½ σ d̃ᵀ D H D d̃ + σ cᵀ D d̃ s.t. E J_E D d̃ = E b_E, F h_l <= F J_I D d̃ <= F h_u,
x_l / D <= d̃ <= x_u / D, whose solution maps back as d = D d̃, y = E ỹ / σ, z = F z̃ / σ,
z_b = z̃_b / (σ D) (the same QP, the stationarity H d + c + J_Eᵀ y + J_Iᵀ z + z_b = 0 of
the original's). D is the Hessian's Jacobi scaling, 1 / sqrt(max(|H_jj|, floor)), the
rows' E and F make each row's largest entry of J D one, and σ = COST_SCALE; all are
computed anew on each QP from its numbers (the Hessian's eigenvalues span 1e-3..2e5:
footholds in m, c̈, the lifted moments). PIQP's termination test then reads the scaled
residuals, so the step is the QP's optimum to PIQP's tolerance in those units, not the
unscaled run's to the bit.

Measured on the regular QPs recorded from point-mass runs (`benchmarks/qp_scaling_bench.py`,
a fresh PIQP per QP): jump_slope 13 -> 8 interior-point iterations at the median
(2.8 -> 1.8 ms per QP), online_duck_torso 15 -> 11, walk_flat 11 -> 7,
obstacle_dead_ahead 12 -> 8; objectives within 5e-8 of the unscaled QP's, steps up to
7e-4 apart (PIQP's own Ruiz scaling moves them by 4e-4). Opt-in: under full physics it
flips rows that flip on last bits (docs/notes/speed.md, round 13).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

# The floor under |H_jj| in the variables' scaling (variables with no curvature of
# their own, e.g. the lifted moments, are scaled by 1 / sqrt(FLOOR) = 10).
HESSIAN_FLOOR = 1e-2
# σ: the cost's factor. 10 took 8 iterations at the median on jump_slope's QPs, 1 took 9.
COST_SCALE = 10.0


class _ScaledMatrix:
    """One CSC matrix of a fixed pattern scaled as diag(r) A diag(s): the pattern's row
    and column index per entry found once, and the matrix PIQP receives (its own
    object, same pattern) refilled on each call."""

    def __init__(self, A: sp.csc_matrix):
        self.source = A  # kept: its id stays its own while the key holds it
        self.rows = A.indices.astype(np.int64)
        self.cols = np.repeat(np.arange(A.shape[1]), np.diff(A.indptr))
        self.out = sp.csc_matrix((A.data.copy(), A.indices, A.indptr), shape=A.shape)
        order = np.argsort(self.rows, kind="stable")
        self.order = order
        counts = np.bincount(self.rows, minlength=A.shape[0])
        self.nonempty = counts > 0
        self.starts = np.concatenate([[0], np.cumsum(counts)[:-1]])[self.nonempty]

    def row_max(self, A: sp.csc_matrix, s: np.ndarray) -> np.ndarray:
        """max_j |A_ij s_j| per row (1 on an empty row)."""
        out = np.ones(A.shape[0])
        if A.nnz:
            a = np.abs(A.data * s[self.cols])[self.order]
            m = np.maximum.reduceat(a, self.starts)
            out[self.nonempty] = np.where(m > 0, m, 1.0)
        return out

    def scaled(self, A: sp.csc_matrix, r: np.ndarray, s: np.ndarray) -> sp.csc_matrix:
        np.multiply(A.data, r[self.rows] * s[self.cols], out=self.out.data)
        return self.out


class DiagonalScaling:
    """The scaling of the module docstring for the QPs of one structure: `scale` maps a
    QP to the scaled one, `unscale` PIQP's solution of that back."""

    def __init__(self):
        self._key = None

    def _patterns(self, P, JE, JI):
        key = (id(P), id(JE), id(JI), P.nnz, JE.nnz, JI.nnz, P.shape, JE.shape, JI.shape)
        if key != self._key:
            self._key = key
            self._P, self._JE, self._JI = _ScaledMatrix(P), _ScaledMatrix(JE), _ScaledMatrix(JI)
            diag = self._P.rows == self._P.cols
            self._diag_entries = np.flatnonzero(diag)
            self._diag_cols = self._P.cols[diag]

    def scale(self, P, c, JE, bE, JI, hl, hu, xl, xu):
        """The scaled QP (P̃, c̃, J̃_E, b̃_E, J̃_I, h̃_l, h̃_u, x̃_l, x̃_u); the scaling
        is kept for `unscale`."""
        self._patterns(P, JE, JI)
        h = np.zeros(P.shape[0])
        h[self._diag_cols] = np.abs(P.data[self._diag_entries])
        D = 1.0 / np.sqrt(np.maximum(h, HESSIAN_FLOOR))
        E = 1.0 / self._JE.row_max(JE, D)
        F = 1.0 / self._JI.row_max(JI, D)
        sigma = COST_SCALE
        self.D, self.E, self.F, self.sigma = D, E, F, sigma
        return (
            self._P.scaled(P, sigma * D, D),
            sigma * D * c,
            self._JE.scaled(JE, E, D),
            E * bE,
            self._JI.scaled(JI, F, D),
            F * hl,
            F * hu,
            xl / D,
            xu / D,
        )

    def unscale(self, x, y, z, zb):
        """The original QP's (d, y, z, z_b) from the scaled QP's solution."""
        s = self.sigma
        return self.D * x, self.E * y / s, self.F * z / s, zb / (s * self.D)
