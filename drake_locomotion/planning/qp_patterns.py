"""The pieces of `qp_structure.QpStructure`: all quadratic rows of a program vectorized
(`_QuadraticRows`) and a fixed sparsity pattern filled by contributions (`_Pattern`)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from pydrake.solvers import MathematicalProgram

try:  # scipy's own kernels of `A @ x` for CSR and CSC matrices (`matvec`)
    from scipy.sparse._sparsetools import csc_matvec, csr_matvec

    _MATVEC = {"csr": csr_matvec, "csc": csc_matvec}
except ImportError:  # another scipy layout: `@` itself
    _MATVEC = {}


def matvec(A, x) -> np.ndarray:
    """A @ x for a CSR or CSC matrix A and a vector x of floats: the kernel scipy's `@`
    runs (the same sums, so the same bits), without its dispatch (5-10 µs a call, 4-6
    calls an MPC period); `@` itself for anything else."""
    kernel = _MATVEC.get(A.format)
    if kernel is None:
        return A @ x
    m, n = A.shape  # (scipy's shape property, read once)
    data = A.data
    if (
        data.dtype != np.float64
        or not isinstance(x, np.ndarray)
        or x.dtype != np.float64
        or x.shape != (n,)
        or not x.flags.c_contiguous
    ):
        return A @ x
    out = np.zeros(m)
    kernel(m, n, A.indptr, A.indices, data, x, out)
    return out


def _cat(arrays, dtype=float) -> np.ndarray:
    return np.concatenate(arrays) if arrays else np.zeros(0, dtype=dtype)


def _variable_indices(prog: MathematicalProgram, bindings) -> list[np.ndarray]:
    """Each binding's decision-variable indices, found in one call (one call per
    binding cost a third of a structure's build on the MPC's programs)."""
    variables = [b.variables() for b in bindings]
    sizes = [len(v) for v in variables]
    if not variables:
        return []
    flat = np.asarray(prog.FindDecisionVariableIndices(np.concatenate(variables)), dtype=int)
    return np.split(flat, np.cumsum(sizes)[:-1])


def _symmetric(Q: np.ndarray) -> np.ndarray:
    return 0.5 * (Q + Q.T)


class _QuadraticRows:
    """All QuadraticConstraint rows, vectorized: g_i(z) = ½ z_Sᵀ Q_i z_S + b_iᵀ z_S."""

    def __init__(self, prog: MathematicalProgram, bindings, like: _QuadraticRows | None = None):
        """`like`: the rows of a program of the same pattern (`QpStructure`'s `like`),
        whose variable indices are taken instead of asked from Drake."""
        self.bindings = bindings
        self.m = len(bindings)
        if like is not None:
            self.width, self.idx, self.mask = like.width, like.idx, like.mask
        else:
            ids = _variable_indices(prog, bindings)
            sizes = [len(i) for i in ids]
            self.width = max(sizes) if sizes else 0
            self.idx = np.zeros((self.m, self.width), dtype=int)
            self.mask = np.zeros((self.m, self.width), dtype=bool)
            for i, row in enumerate(ids):
                n = len(row)
                self.idx[i, :n] = row
                self.mask[i, :n] = True
        w = self.width
        self.Q = np.zeros((self.m, w, w))
        self.b = np.zeros((self.m, w))
        self.lb = np.zeros(self.m)
        self.ub = np.zeros(self.m)
        for i in range(self.m):
            self._read_row(i)
        self.Q_plus = np.zeros_like(self.Q)
        self.Q_minus = np.zeros_like(self.Q)
        todo = np.arange(self.m)
        if like is not None and self.m:
            # Rows whose Q is the template's take its split (the same numbers in, the
            # same numbers out); the others are split here.
            same = np.all(self.Q == like.Q, axis=(1, 2))
            self.Q_plus[same] = like.Q_plus[same]
            self.Q_minus[same] = like.Q_minus[same]
            todo = np.flatnonzero(~same)
        if todo.size:
            self._split_curvature(todo)

    def _read_row(self, i: int) -> None:
        e = self.bindings[i].evaluator()
        n = e.num_vars()
        self.Q[i, :n, :n] = _symmetric(e.Q())
        self.b[i, :n] = e.b()
        self.lb[i] = e.lower_bound()[0]
        self.ub[i] = e.upper_bound()[0]

    def refresh_row(self, i: int) -> None:
        self._read_row(i)
        self._split_curvature(np.array([i]))
        self._entries = None
        self._nonzeros = None

    def _split_curvature(self, rows: np.ndarray) -> None:
        """Q = Q⁺ - Q⁻ with Q⁺, Q⁻ ⪰ 0 (the positive and negative parts of Q's
        spectrum), once per row: the PSD part of ν Q is then max(ν, 0) Q⁺ + max(-ν, 0) Q⁻
        for any multiplier ν, in closed form, with no eigendecomposition per iteration."""
        vals, V = np.linalg.eigh(self.Q[rows])
        self.Q_plus[rows] = np.einsum("mij,mj,mkj->mik", V, np.maximum(vals, 0.0), V)
        self.Q_minus[rows] = np.einsum("mij,mj,mkj->mik", V, np.maximum(-vals, 0.0), V)

    def entries(self, er, ei, ej):
        """Q, Q⁺ and Q⁻ at the entries (row er, i, j), read once per set of numbers."""
        if getattr(self, "_entries", None) is None or self._entries[0] is not er:
            self._entries = (
                er,
                (self.Q[er, ei, ej], self.Q_plus[er, ei, ej], self.Q_minus[er, ei, ej]),
            )
        return self._entries[1]

    def _curvature_nonzeros(self):
        """Q's nonzero entries (row r, value; the flat index r w + i of (r, i); the
        variables z_i, z_j of the entry, whose values `gather` puts at (r, i) and (r, j)),
        found once per set of numbers: Q is 4-9 % dense on the MPC's rows (a bilinear
        row of 10 variables has 12-20 entries), so the products below skip the rest."""
        if getattr(self, "_nonzeros", None) is None:
            r, i, j = np.nonzero(self.Q)
            q, flat = self.Q[r, i, j], r * self.width + i
            self._nonzeros = (r, q, flat, self.idx[r, i], self.idx[r, j])
        return self._nonzeros

    def values(self, z, zs=None):
        """g_i(z) of every row; `zs`: z gathered by `gather` (else gathered here)."""
        zs = self.gather(z) if zs is None else zs
        r, q, _ri, zi, zj = self._curvature_nonzeros()
        quad = np.bincount(r, weights=q * z[zi] * z[zj], minlength=self.m)
        return 0.5 * quad + np.einsum("mi,mi->m", self.b, zs)

    def gradients(self, z, zs=None):
        """(m, w): row i's gradient over its variables (zero past its width); `zs` as
        for `values` (unused: the entries read z directly)."""
        r, q, ri, _zi, zj = self._curvature_nonzeros()
        Qz = np.bincount(ri, weights=q * z[zj], minlength=self.m * self.width)
        return (Qz.reshape(self.m, self.width) + self.b) * self.mask

    def masked(self) -> np.ndarray:
        """The flat (r w + i) index of every slot within a row's width, in row order
        (what `a[mask]` reads of an (m, w) array `a`)."""
        if getattr(self, "_masked", None) is None:
            self._masked = np.flatnonzero(self.mask)
        return self._masked

    def gather(self, z) -> np.ndarray:
        """(m, w): each row's variables of z (zero past its width), which `values` and
        `gradients` at one z share."""
        return z[self.idx] * self.mask


class _Pattern:
    """A fixed sparsity pattern assembled from contributions (row, col): `positions`
    maps every contribution to its slot in the CSC data array (duplicates summed), one
    extra slot at the end collects what is dropped."""

    def __init__(self, rows, cols, shape, upper: bool = False):
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        keep = rows <= cols if upper else np.ones(len(rows), dtype=bool)
        keys = cols[keep] * shape[0] + rows[keep]
        unique, inverse = np.unique(keys, return_inverse=True)
        self.nnz = len(unique)
        self.positions = np.full(len(rows), self.nnz, dtype=np.int64)
        self.positions[keep] = inverse
        ucols, urows = np.divmod(unique, shape[0])
        indptr = np.zeros(shape[1] + 1, dtype=np.int64)
        np.add.at(indptr, ucols + 1, 1)
        self.indptr = np.cumsum(indptr).astype(np.int32)
        self.indices = urows.astype(np.int32)
        self.shape = shape
        # One matrix whose data is overwritten (scipy's constructor checks cost more
        # than the numbers).
        self._matrix = sp.csc_matrix((np.zeros(self.nnz), self.indices, self.indptr), shape=shape)
        # Its transpose on the same arrays (CSC of A is CSR of Aᵀ), for Aᵀ y.
        self._transposed = sp.csr_matrix(
            (self._matrix.data, self.indices, self.indptr), shape=(shape[1], shape[0])
        )

    def clone(self) -> _Pattern:
        """The same pattern (its index arrays shared, never written) with matrices of
        its own."""
        out = object.__new__(_Pattern)
        out.nnz, out.positions, out.indptr, out.indices, out.shape = (
            self.nnz,
            self.positions,
            self.indptr,
            self.indices,
            self.shape,
        )
        out._matrix = sp.csc_matrix(
            (np.zeros(self.nnz), self.indices, self.indptr), shape=self.shape
        )
        out._transposed = sp.csr_matrix(
            (out._matrix.data, self.indices, self.indptr), shape=(self.shape[1], self.shape[0])
        )
        return out

    def assemble(self, values) -> np.ndarray:
        return np.bincount(self.positions, weights=values, minlength=self.nnz + 1)[: self.nnz]

    def matrix(self, data) -> sp.csc_matrix:
        """The pattern's matrix with `data`; the same object each call."""
        self._matrix.data = np.asarray(data, dtype=float)
        self._transposed.data = self._matrix.data
        return self._matrix

    def transposed(self) -> sp.csr_matrix:
        """The transpose of the last `matrix`, on the same data."""
        return self._transposed


def _row_pairs(A: sp.csr_matrix, rows: np.ndarray):
    """For the given rows of a CSR matrix, every ordered pair (p, q) of positions in
    A.data within one row (the entries of each row's outer product a aᵀ)."""
    start = A.indptr[rows]
    k = A.indptr[rows + 1] - start
    sizes = k * k
    owner = np.repeat(np.arange(len(rows)), sizes)
    t = np.arange(int(sizes.sum())) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    kk = k[owner]
    return start[owner] + t // kk, start[owner] + t % kk
