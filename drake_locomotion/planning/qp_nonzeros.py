"""The QP's per-iteration numbers (`qp_structure.QpStructure`) on the contributions that
can be nonzero only: the same sums in the same order, so the same bits, with a quarter
to a half of the work.

Why it is exact: `_Pattern.assemble` sums each slot's contributions in their order,
starting from +0.0 (`np.bincount`). Such a running sum is never -0.0 (x + y is -0.0
only for x = y = -0.0 in round-to-nearest), so a contribution of ±0.0 leaves it as it
was: the contributions that are zero for every number of a structure can be left out.
On the MPC's programs 74-78 % of the quadratic rows' Hessian entries are (both Q⁺ and
Q⁻ are zero there: Q's split over the rows' whole variable blocks), and in the
projected Hessian the augmentation's entries are all zero.
A Jacobian slot with one contribution is 0.0 + v, which is v except for v = -0.0 (+0.0
then): a gather and `+ 0.0` give it without the sum.
"""

from __future__ import annotations

import numpy as np


class ProjectedHessian:
    """H's upper-triangle data in the projected mode (`QpStructure.hessian_data`) from
    the nonzero contributions alone: the cost's nonzero entries, each quadratic row's
    entries where Q⁺ or Q⁻ is nonzero (|ν| Q⁺ where ν > 0, else |ν| Q⁻) and δ on the
    diagonal, in H's contribution order. Made for one set of the structure's numbers
    (its cost values and the quadratic rows' entries, `current` says whether they are
    still the structure's); only for programs without generic rows."""

    def __init__(self, structure, entries):
        S, q = structure, structure.quad
        o, positions, nnz = S._h_offsets, S.H.positions, S.H.nnz
        er, _ei, _ej = S._quad_entries
        _Qe, Qe_plus, Qe_minus = entries
        self.cost_values, self.entries = S._cost_values, entries
        cost = (S._cost_values != 0.0) & (positions[o[0] : o[1]] < nnz)
        quad = ((Qe_plus != 0.0) | (Qe_minus != 0.0)) & (positions[o[1] : o[2]] < nnz)
        diagonal = positions[o[3] : o[4]]
        self.positions = np.concatenate(
            [positions[o[0] : o[1]][cost], positions[o[1] : o[2]][quad], diagonal]
        )
        self.nnz = nnz
        self.rows = er[quad]
        self.plus, self.minus = Qe_plus[quad], Qe_minus[quad]
        n_cost, n_quad = int(cost.sum()), int(quad.sum())
        self.quad_slice = slice(n_cost, n_cost + n_quad)
        self.diagonal_slice = slice(n_cost + n_quad, len(self.positions))
        self.values = np.empty(len(self.positions))
        self.values[:n_cost] = S._cost_values[cost]
        self.delta = None
        self.m = q.m

    def current(self, structure, entries) -> bool:
        """Whether the structure's numbers are still those this was made for."""
        return self.entries is entries and self.cost_values is structure._cost_values

    def data(self, nu_quad, delta: float) -> np.ndarray:
        """The H data `QpStructure.hessian_data("projected", ...)` returns."""
        nu = nu_quad[self.rows]
        np.multiply(
            np.abs(nu), np.where(nu > 0.0, self.plus, self.minus), out=self.values[self.quad_slice]
        )
        if delta != self.delta:
            self.values[self.diagonal_slice] = delta + 0.0
            self.delta = delta
        return np.bincount(self.positions, weights=self.values, minlength=self.nnz)


class JacobianGather:
    """J_E's and J_I's data (`QpStructure.jacobians`) as one gather each from the
    Jacobian data, when every slot of the pattern has exactly one contribution (else
    `make` returns None and the sums are kept)."""

    def __init__(self, take_E, take_I):
        self.take_E, self.take_I = take_E, take_I

    @staticmethod
    def make(structure) -> JacobianGather | None:
        S = structure
        takes = []
        parts = ((S.JE, np.flatnonzero(S._jac_is_eq)), (S.JI, np.flatnonzero(~S._jac_is_eq)))
        for pattern, rows in parts:
            counts = np.bincount(pattern.positions, minlength=pattern.nnz + 1)
            if counts[-1] or not np.all(counts[:-1] == 1):
                return None
            take = np.empty(pattern.nnz, dtype=np.int64)
            take[pattern.positions] = rows
            takes.append(take)
        return JacobianGather(*takes)

    def data(self, jac):
        """(J_E data, J_I data) from `QpStructure.evaluate`'s Jacobian data."""
        return jac[self.take_E] + 0.0, jac[self.take_I] + 0.0
