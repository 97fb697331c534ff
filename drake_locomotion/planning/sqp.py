"""A sequential quadratic programming solver for MathematicalPrograms whose costs are
quadratic and whose constraints are linear, bounding boxes, quadratic (Drake
QuadraticConstraint, including bilinear rows) or, for a few rows, generic (evaluated with
AutoDiffXd).

Why: every row of the locomotion program is at most bilinear in its lifted variables, so
the Lagrangian's Hessian is exact and cheap, H = P + Σ ν_i Q_i, where Drake's IPOPT and
SNOPT only run quasi-Newton approximations. Each iteration solves one sparse convex QP

    min_d ½ dᵀ H⁺ d + (∇f(z) + h)ᵀ d
    s.t.  J_E d = -g_E(z),   lb_I - g_I(z) <= J_I d <= ub_I - g_I(z),   lx - z <= d <= ux - z,

and a backtracking line search on the ℓ1 merit φ(z) = f(z) + ρ ||viol(z)||₁ globalizes
it (`SqpSolver.solve`).

The QP path (`QpStructure`): the sparsity of H (upper triangle) and of the constraint
Jacobian, linear rows included, is fixed once per program; bounding boxes are the QP's
variable bounds. Per iteration only numbers move: each contribution to H and J is
scattered into fixed arrays with `np.bincount` and index maps computed once, and one QP
solver object per structure (PIQP, or Clarabel) is set up once and then `update()`d.
No Drake binding is read or written in the iteration; `SqpSolver.refresh(bindings)`
re-reads the numbers of the bindings a caller changed between solves (the MPC does).

Curvature (`hessian` option):
- augmented: the exact Lagrangian Hessian with σ J_Eᵀ J_E added on the equality rows and
  the matching linear term h = -2σ J_Eᵀ r_E (r_E the rows' right-hand side); that term is
  constant on the QP's feasible set, so the QP's solution and multipliers are those of
  the exact Hessian, while it makes H convex near a regular minimum. Inequality rows keep
  the PSD part of their term. H is then checked for positive definiteness (a sparse LDLᵀ
  with diagonal pivoting; Sylvester's law of inertia); if it is not, the iteration uses:
- projected: the PSD part of every row's term, convex by construction;
- gauss_newton: P alone.

Multipliers follow the QP convention: H d + c + J_Eᵀ y + J_Iᵀ z + z_b = 0, with z_i > 0
where the upper bound of row i is active.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.solvers import (
    BoundingBoxConstraint,
    LinearConstraint,
    LinearCost,
    LinearEqualityConstraint,
    MathematicalProgram,
    QuadraticConstraint,
    QuadraticCost,
)

from drake_locomotion.scenario import SqpOptions

# Backtracking halvings before the line search is declared stalled [-].
_MAX_BACKTRACKS = 30
# Smallest accepted step length of the line search [-].
_MIN_STEP = 1e-8


@dataclass
class SqpOutput:
    z: np.ndarray
    success: bool
    status: str
    cost: float
    info: dict = field(default_factory=dict)
    # Final multipliers of the quadratic rows (QP convention), for a dual warm start.
    quad_multipliers: np.ndarray | None = None


def _options(options) -> SqpOptions:
    if options is None:
        return SqpOptions()
    if isinstance(options, SqpOptions):
        return options
    defaults = SqpOptions()
    unknown = set(options) - set(defaults.__dict__)
    if unknown:
        raise ValueError(f"unknown sqp option(s): {', '.join(sorted(unknown))}")
    return SqpOptions(**{**defaults.__dict__, **options})


def _cat(arrays, dtype=float) -> np.ndarray:
    return np.concatenate(arrays) if arrays else np.zeros(0, dtype=dtype)


def _symmetric(Q: np.ndarray) -> np.ndarray:
    return 0.5 * (Q + Q.T)


class _QuadraticRows:
    """All QuadraticConstraint rows, vectorized: g_i(z) = ½ z_Sᵀ Q_i z_S + b_iᵀ z_S."""

    def __init__(self, prog: MathematicalProgram, bindings):
        self.bindings = bindings
        self.m = len(bindings)
        sizes = [len(b.variables()) for b in bindings]
        self.width = max(sizes) if sizes else 0
        w = self.width
        self.idx = np.zeros((self.m, w), dtype=int)
        self.mask = np.zeros((self.m, w), dtype=bool)
        self.Q = np.zeros((self.m, w, w))
        self.b = np.zeros((self.m, w))
        self.lb = np.zeros(self.m)
        self.ub = np.zeros(self.m)
        for i, binding in enumerate(bindings):
            ids = prog.FindDecisionVariableIndices(binding.variables())
            n = len(ids)
            self.idx[i, :n] = ids
            self.mask[i, :n] = True
        for i in range(self.m):
            self.refresh_row(i)

    def refresh_row(self, i: int) -> None:
        e = self.bindings[i].evaluator()
        n = e.num_vars()
        self.Q[i, :n, :n] = _symmetric(e.Q())
        self.b[i, :n] = e.b()
        self.lb[i] = e.lower_bound()[0]
        self.ub[i] = e.upper_bound()[0]

    def values(self, z):
        zs = z[self.idx] * self.mask
        return 0.5 * np.einsum("mi,mij,mj->m", zs, self.Q, zs) + np.einsum("mi,mi->m", self.b, zs)

    def gradients(self, z):
        """(m, w): row i's gradient over its variables (zero past its width)."""
        zs = z[self.idx] * self.mask
        return (np.einsum("mij,mj->mi", self.Q, zs) + self.b) * self.mask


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

    def assemble(self, values) -> np.ndarray:
        return np.bincount(self.positions, weights=values, minlength=self.nnz + 1)[: self.nnz]

    def matrix(self, data) -> sp.csc_matrix:
        """The pattern's matrix with `data`; the same object each call."""
        self._matrix.data = np.asarray(data, dtype=float)
        return self._matrix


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


class QpStructure:
    """The program read once into fixed arrays: costs, rows, bounds and the patterns of
    the QP's Hessian and Jacobian (see the module docstring)."""

    def __init__(self, prog: MathematicalProgram):
        self.prog = prog
        self.n = prog.num_vars()
        linear, boxes, quadratic, generic = [], [], [], []
        for binding in prog.GetAllConstraints():
            e = binding.evaluator()
            if isinstance(e, BoundingBoxConstraint):
                boxes.append(binding)
            elif isinstance(e, (LinearConstraint, LinearEqualityConstraint)):
                linear.append(binding)
            elif isinstance(e, QuadraticConstraint):
                quadratic.append(binding)
            else:
                generic.append(binding)
        self.linear, self.boxes, self.generic = linear, boxes, generic
        self.quad = _QuadraticRows(prog, quadratic)
        ids = prog.FindDecisionVariableIndices
        self._lin_ids = [np.asarray(ids(b.variables())) for b in linear]
        self._box_ids = [np.asarray(ids(b.variables())) for b in boxes]
        self._gen_ids = [np.asarray(ids(b.variables())) for b in generic]
        self._costs = []
        for binding in prog.GetAllCosts():
            e = binding.evaluator()
            if not isinstance(e, (QuadraticCost, LinearCost)):
                raise ValueError(
                    f"sqp supports quadratic and linear costs only, not {type(e).__name__}"
                )
            self._costs.append((binding, np.asarray(ids(binding.variables()))))
        # Bindings are found again by their evaluator; the wrappers are kept alive so
        # that pybind11 hands out the same Python object (and id) for each evaluator.
        self._evaluators = [b.evaluator() for b in (*linear, *boxes, *quadratic, *generic)] + [
            b.evaluator() for b, _ in self._costs
        ]
        self._index = {id(b.evaluator()): ("lin", i) for i, b in enumerate(linear)}
        self._index.update({id(b.evaluator()): ("box", i) for i, b in enumerate(boxes)})
        self._index.update({id(b.evaluator()): ("cost", i) for i, (b, _) in enumerate(self._costs)})
        self._index.update({id(b.evaluator()): ("quad", i) for i, b in enumerate(quadratic)})
        # Generic rows are evaluated afresh at every iteration: nothing to re-read.
        self._index.update({id(b.evaluator()): ("generic", i) for i, b in enumerate(generic)})
        self._read_costs()
        self._read_linear()
        self._read_boxes()
        self._build_rows()
        self._build_hessian()

    # -- reading the program, once (and again for the bindings a caller changed) -------
    def _read_costs(self):
        self._cost_Q = []
        self._cost_rc = []
        self.q = np.zeros(self.n)
        self.const = 0.0
        self._cost_linear = []
        for binding, ids in self._costs:
            e = binding.evaluator()
            if isinstance(e, QuadraticCost):
                Q = _symmetric(e.Q())
                k = len(ids)
                self._cost_Q.append(Q.ravel())
                self._cost_rc.append((np.repeat(ids, k), np.tile(ids, k)))
                self._cost_linear.append((ids, e.b(), e.c()))
            else:
                self._cost_Q.append(np.zeros(0))
                self._cost_rc.append((np.zeros(0, int), np.zeros(0, int)))
                self._cost_linear.append((ids, e.a(), e.b()))
        self._sum_linear_costs()
        rows = (
            np.concatenate([rc[0] for rc in self._cost_rc]) if self._cost_rc else np.zeros(0, int)
        )
        cols = (
            np.concatenate([rc[1] for rc in self._cost_rc]) if self._cost_rc else np.zeros(0, int)
        )
        self._cost_pattern = _Pattern(rows, cols, (self.n, self.n))
        self._assemble_cost_hessian()

    def _sum_linear_costs(self):
        self.q = np.zeros(self.n)
        self.const = 0.0
        for ids, b, c in self._cost_linear:
            np.add.at(self.q, ids, b)
            self.const += float(c)

    def _assemble_cost_hessian(self):
        values = np.concatenate(self._cost_Q) if self._cost_Q else np.zeros(0)
        if getattr(self, "_cost_values", None) is not None and np.array_equal(
            values, self._cost_values
        ):
            return
        self._cost_values = values
        self.P = self._cost_pattern.matrix(self._cost_pattern.assemble(values)).copy()
        self._cost_convex_key = None

    def _read_linear(self):
        rows, cols, vals, lbs, ubs = [], [], [], [], []
        self._lin_slices = []
        self._lin_nnz = []
        r = 0
        for binding, ids in zip(self.linear, self._lin_ids):
            e = binding.evaluator()
            A = e.get_sparse_A().tocoo()
            rows.append(A.row + r)
            cols.append(ids[A.col])
            vals.append(A.data)
            lbs.append(e.lower_bound())
            ubs.append(e.upper_bound())
            self._lin_slices.append(slice(r, r + A.shape[0]))
            self._lin_nnz.append((A.row.copy(), A.col.copy()))
            r += A.shape[0]
        self.m_lin = r
        self._lin_rows, self._lin_cols = _cat(rows, int), _cat(cols, int)
        self._lin_vals = _cat(vals)
        self._lin_offsets = np.cumsum([0] + [len(v) for v in vals])
        self.lin_lb, self.lin_ub = _cat(lbs), _cat(ubs)
        self.A_lin = sp.csr_matrix(
            (self._lin_vals, (self._lin_rows, self._lin_cols)), shape=(r, self.n)
        )

    def _read_boxes(self):
        """Bounding boxes: entries with equal bounds become equality rows (d_i = x_i -
        z_i), the others the QP's variable bounds (intersected where boxes overlap)."""
        self.box_eq_ids = []
        self.box_eq_vals = []
        self.xl = np.full(self.n, -np.inf)
        self.xu = np.full(self.n, np.inf)
        for binding, ids in zip(self.boxes, self._box_ids):
            e = binding.evaluator()
            lb, ub = e.lower_bound(), e.upper_bound()
            eq = lb == ub
            self.box_eq_ids.append(ids[eq])
            self.box_eq_vals.append(lb[eq])
            np.maximum.at(self.xl, ids[~eq], lb[~eq])
            np.minimum.at(self.xu, ids[~eq], ub[~eq])
        self._box_eq_pattern = tuple(len(v) for v in self.box_eq_ids)
        self.box_eq_ids = np.concatenate(self.box_eq_ids) if self.box_eq_ids else np.zeros(0, int)
        self.box_eq_vals = np.concatenate(self.box_eq_vals) if self.box_eq_vals else np.zeros(0)

    def refresh(self, bindings=None) -> bool:
        """Re-reads the numbers of `bindings` (all of them when None). Returns False when
        a binding's structure changed (a row turned from equality to inequality, a new
        sparsity pattern), in which case the caller must build a new QpStructure."""
        if bindings is None:
            self._read_costs()
            self._read_linear()
            self._read_boxes()
            for i in range(self.quad.m):
                self.quad.refresh_row(i)
            return self._same_row_kinds()
        costs = linear = boxes = False
        for binding in bindings:
            kind, i = self._index.get(id(binding.evaluator()), (None, None))
            if kind is None:
                raise ValueError(f"refresh: {binding} is not a binding of this program")
            if kind == "cost":
                e = binding.evaluator()
                ids = self._costs[i][1]
                if isinstance(e, QuadraticCost):
                    self._cost_Q[i] = _symmetric(e.Q()).ravel()
                    self._cost_linear[i] = (ids, e.b(), e.c())
                else:
                    self._cost_linear[i] = (ids, e.a(), e.b())
                costs = True
            elif kind == "lin":
                e = binding.evaluator()
                A = e.get_sparse_A().tocoo()
                old_r, old_c = self._lin_nnz[i]
                if not (np.array_equal(A.row, old_r) and np.array_equal(A.col, old_c)):
                    return False
                o = self._lin_offsets
                self._lin_vals[o[i] : o[i + 1]] = A.data
                s = self._lin_slices[i]
                self.lin_lb[s], self.lin_ub[s] = e.lower_bound(), e.upper_bound()
                linear = True
            elif kind == "box":
                boxes = True
            elif kind == "quad":
                self.quad.refresh_row(i)
            # Generic rows are evaluated afresh at every iteration.
        if costs:
            self._sum_linear_costs()
            self._assemble_cost_hessian()
        if linear:
            self.A_lin = sp.csr_matrix(
                (self._lin_vals, (self._lin_rows, self._lin_cols)), shape=(self.m_lin, self.n)
            )
            self._aug_values = None
        if boxes:
            old = self._box_eq_pattern
            self._read_boxes()
            if self._box_eq_pattern != old:
                return False
        return self._same_row_kinds()

    # -- the fixed patterns ---------------------------------------------------------
    def _row_bounds(self):
        gl, gu = self._generic_bounds()
        lb = np.concatenate([self.lin_lb, self.quad.lb, gl, self.box_eq_vals])
        ub = np.concatenate([self.lin_ub, self.quad.ub, gu, self.box_eq_vals])
        return lb, ub

    def _generic_bounds(self):
        lbs = [b.evaluator().lower_bound() for b in self.generic]
        ubs = [b.evaluator().upper_bound() for b in self.generic]
        return (np.concatenate(lbs) if lbs else np.zeros(0)), (
            np.concatenate(ubs) if ubs else np.zeros(0)
        )

    def _same_row_kinds(self) -> bool:
        lb, ub = self._row_bounds()
        eq = lb == ub
        return bool(
            np.array_equal(eq, self.eq_mask)
            and np.array_equal(np.isfinite(lb), self._finite_lb)
            and np.array_equal(np.isfinite(ub), self._finite_ub)
            and np.array_equal(np.isfinite(self.xl), self._finite_xl)
            and np.array_equal(np.isfinite(self.xu), self._finite_xu)
        )

    def _build_rows(self):
        """All rows g(z) = [linear; quadratic; generic; box equalities], their
        Jacobian's pattern and its split into equality (J_E) and inequality (J_I) rows."""
        n = self.n
        q = self.quad
        self._gen_sizes = [b.evaluator().num_constraints() for b in self.generic]
        m_gen = int(sum(self._gen_sizes))
        self.m_quad, self.m_gen = q.m, m_gen
        self.m = self.m_lin + q.m + m_gen + len(self.box_eq_ids)
        # Jacobian entries, in data order: linear (constant), quadratic (per iteration,
        # one per masked slot), generic (dense per binding), box equalities (ones).
        qr = np.repeat(np.arange(q.m), q.width).reshape(q.m, q.width)[q.mask] + self.m_lin
        qc = q.idx[q.mask]
        gr, gc = [], []
        r0 = self.m_lin + q.m
        for size, ids in zip(self._gen_sizes, self._gen_ids):
            gr.append(np.repeat(np.arange(size), len(ids)) + r0)
            gc.append(np.tile(ids, size))
            r0 += size
        gr = np.concatenate(gr) if gr else np.zeros(0, int)
        gc = np.concatenate(gc) if gc else np.zeros(0, int)
        br = np.arange(len(self.box_eq_ids)) + r0
        rows = np.concatenate([self._lin_rows, qr, gr, br])
        cols = np.concatenate([self._lin_cols, qc, gc, self.box_eq_ids])
        lb, ub = self._row_bounds()
        self.eq_mask = lb == ub
        self._finite_lb, self._finite_ub = np.isfinite(lb), np.isfinite(ub)
        self._finite_xl, self._finite_xu = np.isfinite(self.xl), np.isfinite(self.xu)
        self.eq_rows = np.flatnonzero(self.eq_mask)
        self.ineq_rows = np.flatnonzero(~self.eq_mask)
        # Row numbers within J_E and J_I.
        new_row = np.empty(self.m, dtype=np.int64)
        new_row[self.eq_rows] = np.arange(len(self.eq_rows))
        new_row[self.ineq_rows] = np.arange(len(self.ineq_rows))
        is_eq = self.eq_mask[rows]
        self._jac_is_eq = is_eq
        self.JE = _Pattern(new_row[rows[is_eq]], cols[is_eq], (len(self.eq_rows), n))
        self.JI = _Pattern(new_row[rows[~is_eq]], cols[~is_eq], (len(self.ineq_rows), n))
        self._jac_rows, self._jac_cols = rows, cols
        self._n_quad_jac = len(qr)
        self._n_gen_jac = len(gr)

    def _build_hessian(self):
        """The pattern of H's upper triangle: the cost's blocks, each quadratic row's
        block, each equality row's a aᵀ (the augmentation), each generic binding's
        block and the diagonal."""
        n, q = self.n, self.quad
        parts_r, parts_c = [self._cost_pattern_rows()], [self._cost_pattern_cols()]
        w = q.width
        qi = np.broadcast_to(q.idx[:, :, None], (q.m, w, w))
        qj = np.broadcast_to(q.idx[:, None, :], (q.m, w, w))
        qmask = q.mask[:, :, None] & q.mask[:, None, :]
        # Invalid slots point at (0, 0) and are dropped by a zero weight... they must not
        # create entries: map them to the diagonal of variable 0, which always exists.
        parts_r.append(np.where(qmask, qi, 0).ravel())
        parts_c.append(np.where(qmask, qj, 0).ravel())
        self._quad_block_mask = qmask.ravel()
        # Equality rows of the linear part: a aᵀ over the row's entries, as pairs of
        # positions in A_lin's CSR data.
        p1, p2 = _row_pairs(self.A_lin, np.flatnonzero(self.eq_mask[: self.m_lin]))
        parts_r.append(self.A_lin.indices[p1])
        parts_c.append(self.A_lin.indices[p2])
        self._aug_pairs = (p1, p2)
        self._aug_values = None
        for ids in self._gen_ids:
            k = len(ids)
            parts_r.append(np.repeat(ids, k))
            parts_c.append(np.tile(ids, k))
        parts_r.append(np.arange(n))
        parts_c.append(np.arange(n))
        sizes = [len(p) for p in parts_r]
        self._h_offsets = np.cumsum([0, *sizes])
        self.H = _Pattern(np.concatenate(parts_r), np.concatenate(parts_c), (n, n), upper=True)
        self._box_eq_diag = np.zeros(n)
        self._box_eq_diag[self.box_eq_ids] = 1.0

    def _cost_pattern_rows(self):
        return (
            np.concatenate([rc[0] for rc in self._cost_rc]) if self._cost_rc else np.zeros(0, int)
        )

    def _cost_pattern_cols(self):
        return (
            np.concatenate([rc[1] for rc in self._cost_rc]) if self._cost_rc else np.zeros(0, int)
        )

    # -- per iteration: numbers only ------------------------------------------------
    def evaluate(self, z):
        """Row values g(z) and Jacobian data (linear, quadratic, generic, box) at z, and
        the generic bindings' dense Jacobians."""
        q = self.quad
        g_lin = self.A_lin @ z
        g_quad = q.values(z)
        grads = q.gradients(z)
        g_gen, d_gen, G_gen = [], [], []
        for binding, ids in zip(self.generic, self._gen_ids):
            ad = binding.evaluator().Eval(InitializeAutoDiff(z[ids]))
            v = ExtractValue(ad).ravel()
            G = ExtractGradient(ad).reshape(len(v), len(ids))
            g_gen.append(v)
            d_gen.append(G.ravel())
            G_gen.append(G)
        g = np.concatenate([g_lin, g_quad, _cat(g_gen), z[self.box_eq_ids]])
        jac = np.concatenate(
            [self._lin_vals, grads[q.mask], _cat(d_gen), np.ones(len(self.box_eq_ids))]
        )
        return g, jac, grads, G_gen

    def violation(self, z) -> np.ndarray:
        """Per row and per bounded variable: how far z is outside its bounds."""
        g, *_ = self.evaluate(z) if self.generic else (self._values_fast(z),)
        lb, ub = self._row_bounds()
        rows = np.maximum(lb - g, 0.0) + np.maximum(g - ub, 0.0)
        box = np.maximum(self.xl - z, 0.0) + np.maximum(z - self.xu, 0.0)
        return np.concatenate([rows, box])

    def _values_fast(self, z):
        return np.concatenate([self.A_lin @ z, self.quad.values(z), z[self.box_eq_ids]])

    def cost(self, z) -> float:
        return float(0.5 * z @ (self.P @ z) + self.q @ z + self.const)

    def hessian_data(self, mode: str, nu_quad, nu_gen, grads, G_gen, sigma: float, delta: float):
        """H's upper-triangle data for `mode` (see the module docstring)."""
        q = self.quad
        o = self._h_offsets
        values = np.zeros(o[-1])
        values[o[0] : o[1]] = self._cost_values
        w = q.width
        if q.m and mode != "gauss_newton":
            M = nu_quad[:, None, None] * q.Q
            quad_eq = self.eq_mask[self.m_lin : self.m_lin + q.m]
            psd = np.ones(q.m, dtype=bool) if mode == "projected" else ~quad_eq
            if np.any(psd):
                vals, V = np.linalg.eigh(M[psd])
                M[psd] = np.einsum("mij,mj,mkj->mik", V, np.maximum(vals, 0.0), V)
            if mode == "augmented":
                eqi = np.flatnonzero(quad_eq)
                M[eqi] += 2 * sigma * np.einsum("mi,mj->mij", grads[eqi], grads[eqi])
            values[o[1] : o[2]] = (M.reshape(q.m, w * w)).ravel() * self._quad_block_mask
        if mode == "augmented":
            if self._aug_values is None:
                a = self.A_lin.data
                self._aug_values = a[self._aug_pairs[0]] * a[self._aug_pairs[1]]
            values[o[2] : o[3]] = 2 * sigma * self._aug_values
        k = 3
        r0 = 0
        for size, G in zip(self._gen_sizes, G_gen):
            rows = np.arange(r0, r0 + size) + self.m_lin + q.m
            eq = self.eq_mask[rows]
            if mode == "augmented" and np.any(eq):
                values[o[k] : o[k + 1]] = (2 * sigma * G[eq].T @ G[eq]).ravel()
            r0 += size
            k += 1
        values[o[k] : o[k + 1]] = delta + (
            2 * sigma * self._box_eq_diag if mode == "augmented" else 0.0
        )
        return self.H.assemble(values)

    def cost_is_convex(self, delta: float) -> bool:
        """P + δI ≻ 0 (checked once per cost Hessian): then the projected Hessian, P plus
        PSD blocks plus δI, is convex by construction."""
        key = delta
        if getattr(self, "_cost_convex_key", None) != key:
            P = (self.P + delta * sp.identity(self.n)).tocsc()
            self._cost_convex = _positive_definite(P)
            self._cost_convex_key = key
        return self._cost_convex

    def is_positive_definite(self, data) -> bool:
        """H ≻ 0, by Sylvester's law of inertia on a sparse LDLᵀ with diagonal pivoting
        (SuperLU in symmetric mode); a pivot off the diagonal counts as not definite."""
        if getattr(self, "_h_sym", None) is None:
            # The full symmetric pattern of H and, per entry, its slot in H's upper data.
            U = self.H.matrix(np.arange(self.H.nnz, dtype=float)).tocoo()
            r, c, k = U.row, U.col, U.data.astype(np.int64)
            off = r != c
            rows, cols = np.concatenate([r, c[off]]), np.concatenate([c, r[off]])
            slots = np.concatenate([k, k[off]])
            self._h_sym = _Pattern(rows, cols, (self.n, self.n))
            self._h_sym_slots = np.empty(self._h_sym.nnz, dtype=np.int64)
            self._h_sym_slots[self._h_sym.positions] = slots
        return _positive_definite(self._h_sym.matrix(data[self._h_sym_slots]))


def _positive_definite(M: sp.csc_matrix) -> bool:
    """M ≻ 0 for a symmetric sparse M: a sparse LU with diagonal pivoting in symmetric
    mode is an LDLᵀ, and by Sylvester's law of inertia M ≻ 0 iff every pivot is
    positive; a pivot taken off the diagonal counts as not definite."""
    try:
        lu = spla.splu(
            M, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
        )
    except RuntimeError:  # exactly singular
        return False
    if not np.array_equal(lu.perm_r, lu.perm_c):
        return False
    return bool(np.all(lu.U.diagonal() > 0))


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


_BACKENDS = {"piqp": _PiqpBackend, "clarabel": _ClarabelBackend}


class SqpSolver:
    """SQP with exact (convexified) curvature on a QP path of fixed sparsity."""

    def __init__(self, prog: MathematicalProgram):
        self.prog = prog
        self.n = prog.num_vars()
        self.structure = QpStructure(prog)
        self.quad = self.structure.quad
        self._backends: dict = {}
        self._needs_refresh = False

    def refresh(self, bindings=None) -> None:
        """Re-reads the numbers of `bindings` (all when None) before the next solve."""
        if not self.structure.refresh(bindings):
            self.structure = QpStructure(self.prog)
            self.quad = self.structure.quad
            self._backends.clear()

    def _backend(self, name: str, tol: float, elastic: bool):
        key = (name, tol, elastic)
        if key not in self._backends:
            self._backends[key] = _BACKENDS[name](self.structure, tol, elastic)
        return self._backends[key]

    def _qp(self, opts: SqpOptions, data, c, JE, bE, JI, hl, hu, xl, xu, elastic: bool):
        """Solves one QP with the configured solver, retrying with the other one when it
        fails numerically. Returns (d, y, z, zb, status, solver used)."""
        P = self.structure.H.matrix(data)
        names = [opts.qp_solver] + [s for s in _BACKENDS if s != opts.qp_solver]
        status = "not solved"
        for name in names:
            backend = self._backend(name, float(opts.qp_tolerance), elastic)
            try:
                d, y, z, zb, status = backend.solve(
                    P, c, JE, bE, JI, hl, hu, xl, xu, float(opts.elastic_weight)
                )
            except (ValueError, RuntimeError) as e:  # a numerical failure inside the solver
                d, status = None, f"{type(e).__name__}: {e}"
            if d is not None and np.all(np.isfinite(d)):
                return d, y, z, zb, status, name
            if "INFEASIBLE" in status.upper():  # infeasible is an answer, not a failure
                break
        return None, None, None, None, status, None

    # -- the iteration ------------------------------------------------------------------
    def solve(
        self,
        z0: np.ndarray,
        options: SqpOptions | dict | None = None,
        quad_multipliers: np.ndarray | None = None,
    ) -> SqpOutput:
        """Runs the SQP from z0 with `options` (scenario.SqpOptions or a dict of its
        fields), and optionally a warm start of the quadratic rows' multipliers (in
        `self.quad.bindings` order, QP convention; they set the first iteration's
        curvature). The output holds the final ones."""
        opts = _options(options)
        S = self.structure
        if not S.cost_is_convex(float(opts.regularization)):
            return SqpOutput(
                z=np.array(z0, dtype=float),
                success=False,
                status="cost Hessian is not positive semidefinite: the QP would not be convex",
                cost=S.cost(np.asarray(z0, dtype=float)),
                info={
                    "iterations": 0,
                    "max_violation": float(
                        S.violation(np.asarray(z0, dtype=float)).max(initial=0.0)
                    ),
                    "max_equality_violation": np.inf,
                },
            )
        sigma, delta = float(opts.augmentation), float(opts.regularization)
        z = np.array(z0, dtype=float)
        lb, ub = S._row_bounds()
        eq, ineq = S.eq_rows, S.ineq_rows
        m_quad = S.quad.m
        quad_rows = np.arange(S.m_lin, S.m_lin + m_quad)
        gen_rows = np.arange(S.m_lin + m_quad, S.m_lin + m_quad + S.m_gen)
        nu = np.zeros(S.m)  # row multipliers (QP convention)
        if quad_multipliers is not None:
            nu[quad_rows] = quad_multipliers
        rho = 10.0
        status, success = "iteration limit", False
        it = 0
        info = {"qp_fallbacks": 0, "elastic_steps": 0, "projected_hessians": 0, "qp_retries": 0}
        hessian = opts.hessian
        step_norm = np.inf
        kkt = np.inf
        max_it = int(opts.max_iterations)
        for it in range(1, max_it + 1):
            g, jac, grads, G_gen = S.evaluate(z)
            rhs_lo, rhs_hi = lb - g, ub - g
            jE = S.JE.matrix(S.JE.assemble(jac[S._jac_is_eq]))
            jI = S.JI.matrix(S.JI.assemble(jac[~S._jac_is_eq]))
            bE = rhs_lo[eq]
            grad = S.P @ z + S.q
            xl, xu = S.xl - z, S.xu - z
            d = None
            for attempt in [hessian, "projected"] if hessian == "augmented" else [hessian]:
                data = S.hessian_data(
                    attempt, nu[quad_rows], nu[gen_rows], grads, G_gen, sigma, delta
                )
                if attempt == "augmented" and not S.is_positive_definite(data):
                    info["projected_hessians"] += 1
                    continue
                c = grad.copy()
                if attempt == "augmented":
                    c += -2 * sigma * (jE.T @ bE)
                d, y, zi, zb, qp_status, used = self._qp(
                    opts, data, c, jE, bE, jI, rhs_lo[ineq], rhs_hi[ineq], xl, xu, False
                )
                if used is not None and used != opts.qp_solver:
                    info["qp_retries"] += 1
                if d is not None:
                    break
                info["qp_fallbacks"] += 1
            elastic = False
            if d is None and opts.elastic_weight > 0:
                d, y, zi, zb, qp_status, used = self._qp(
                    opts, data, c, jE, bE, jI, rhs_lo[ineq], rhs_hi[ineq], xl, xu, True
                )
                if d is not None:
                    elastic = True
                    info["elastic_steps"] += 1
                    rho = max(rho, float(opts.elastic_weight))
            if d is None:
                status = (
                    f"QP failed ({qp_status}): linearized rows infeasible or numerically unsolvable"
                )
                break
            nu_new = np.zeros(S.m)
            nu_new[eq] = y
            nu_new[ineq] = zi
            # KKT residual at z with the QP's multipliers: stationarity of the Lagrangian
            # and complementarity of the inequality rows and bounds.
            kkt = self._kkt_residual(S, grad, jE, jI, y, zi, zb, g, lb, ub, z)
            step_inf = float(np.max(np.abs(d))) if d.size else 0.0
            viol0 = S.violation(z)
            maxv0 = float(viol0.max()) if viol0.size else 0.0
            scale = 1.0 + float(np.max(np.abs(z)))
            small_step = step_inf <= opts.tolerance * scale
            if (
                maxv0 <= opts.feasibility_tolerance
                and not elastic
                and (small_step or kkt <= opts.kkt_tolerance)
            ):
                status, success = "converged", True
                nu = nu_new
                step_norm = step_inf
                break
            if elastic and small_step and maxv0 > opts.feasibility_tolerance:
                status = (
                    "locally infeasible: the elastic step vanished with rows violated by"
                    f" up to {maxv0:.2e}"
                )
                step_norm = step_inf
                break
            rho = max(rho, 1.1 * float(np.max(np.abs(nu_new))) if nu_new.size else rho)
            if opts.real_time:
                # Real-time iteration: the full step, as RTI schemes take it; the next
                # control period continues from this iterate.
                zt, alpha = z + d, 1.0
            else:
                zt, alpha, accepted, used_soc = self._line_search(
                    S,
                    z,
                    d,
                    grad,
                    viol0,
                    rho,
                    g,
                    jac,
                    lb,
                    ub,
                    opts,
                    data,
                    c,
                    jE,
                    bE,
                    jI,
                    xl,
                    xu,
                    elastic,
                )
                info["second_order_corrections"] = info.get("second_order_corrections", 0) + int(
                    used_soc
                )
                if not accepted and elastic:
                    # The linearized rows were inconsistent and the least-violation step
                    # does not lower the merit: no nearby point satisfies the rows.
                    status = (
                        "locally infeasible: no step reduces the violation of the rows"
                        f" (largest {maxv0:.2e})"
                    )
                    break
                if not accepted:
                    if hessian != "projected":
                        # The iteration again, from the same point, with the Hessian that
                        # is convex by construction (for the rest of this solve).
                        hessian = "projected"
                        info["projected_hessians"] += 1
                        continue
                    merit = S.cost(z) + rho * viol0.sum()
                    status = (
                        f"line search stalled (merit {merit:.6g}, largest violation {maxv0:.2e})"
                    )
                    break
            z = zt
            nu = (1 - alpha) * nu + alpha * nu_new
            step_norm = alpha * step_inf
            if opts.verbose:
                viol = S.violation(z)
                print(
                    f"sqp {it:3d} f={S.cost(z):.6e} viol={viol.max():.2e} |d|={step_inf:.2e}"
                    f" kkt={kkt:.2e} alpha={alpha:.3g} rho={rho:.3g}"
                )
        viol = S.violation(z)
        maxv = float(viol.max()) if viol.size else 0.0
        eq_viol = viol[: S.m][S.eq_mask]
        ineq_viol = np.concatenate([viol[: S.m][~S.eq_mask], viol[S.m :]])
        if not success and status == "iteration limit":
            if opts.real_time and maxv <= opts.real_time_tolerance:
                status, success = "real-time iterate", True
            elif maxv <= opts.feasibility_tolerance:
                status = "iteration limit (feasible)"
        info.update(
            iterations=it,
            max_violation=maxv,
            max_equality_violation=float(eq_viol.max()) if eq_viol.size else 0.0,
            max_inequality_violation=float(ineq_viol.max()) if ineq_viol.size else 0.0,
            last_step=float(step_norm),
            kkt_residual=float(kkt),
        )
        return SqpOutput(
            z=z,
            success=success,
            status=status,
            cost=S.cost(z),
            info=info,
            quad_multipliers=nu[quad_rows].copy(),
        )

    def _line_search(
        self, S, z, d, grad, viol0, rho, g, jac, lb, ub, opts, data, c, jE, bE, jI, xl, xu, elastic
    ):
        """Backtracking on the ℓ1 merit φ = f + ρ Σ viol, with one second-order
        correction when the full step is rejected (the Maratos effect of bilinear rows:
        the QP's step is right but its linearization error raises the violation). The
        correction solves the same QP with each row's right-hand side shifted by its
        linearization error e = g(z + d) - g(z) - J d. Returns (z_new, alpha, accepted,
        used_correction)."""
        phi0 = S.cost(z) + rho * viol0.sum()
        dderiv = grad @ d - rho * viol0.sum()

        def ok(zt, alpha):
            phit = S.cost(zt) + rho * S.violation(zt).sum()
            return phit <= phi0 + 1e-4 * alpha * min(dderiv, 0.0) + 1e-12 * (1 + abs(phi0))

        if ok(z + d, 1.0):
            return z + d, 1.0, True, False
        if not elastic:
            g1, *_ = S.evaluate(z + d)
            Jd = np.zeros(S.m)
            Jd[S.eq_rows] = jE @ d
            Jd[S.ineq_rows] = jI @ d
            e = g1 - g - Jd
            lo, hi = lb - g - e, ub - g - e
            d2, *_rest, used = self._qp(
                opts,
                data,
                c,
                jE,
                lo[S.eq_rows],
                jI,
                lo[S.ineq_rows],
                hi[S.ineq_rows],
                xl,
                xu,
                False,
            )
            if d2 is not None and ok(z + d2, 1.0):
                return z + d2, 1.0, True, True
        alpha = 0.5
        for _ in range(_MAX_BACKTRACKS):
            zt = z + alpha * d
            if ok(zt, alpha):
                return zt, alpha, True, False
            alpha *= 0.5
            if alpha < _MIN_STEP:
                break
        return z, 0.0, False, False

    @staticmethod
    def _kkt_residual(S, grad, jE, jI, y, zi, zb, g, lb, ub, z) -> float:
        stat = grad + jE.T @ y + jI.T @ zi + zb
        gi = g[S.ineq_rows]
        slack_hi = np.minimum(ub[S.ineq_rows] - gi, 1e6)
        slack_lo = np.minimum(gi - lb[S.ineq_rows], 1e6)
        comp = np.maximum(zi, 0) * np.abs(slack_hi) + np.maximum(-zi, 0) * np.abs(slack_lo)
        bhi = np.minimum(S.xu - z, 1e6)
        blo = np.minimum(z - S.xl, 1e6)
        comp_b = np.maximum(zb, 0) * np.abs(bhi) + np.maximum(-zb, 0) * np.abs(blo)
        scale = 1.0 + float(np.max(np.abs(grad)))
        parts = [np.max(np.abs(stat)) / scale if stat.size else 0.0]
        if comp.size:
            parts.append(float(np.max(comp)) / scale)
        if comp_b.size:
            parts.append(float(np.max(comp_b)) / scale)
        return float(max(parts))
