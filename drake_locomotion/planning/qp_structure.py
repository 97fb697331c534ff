"""The QP path of the SQP (`sqp.py`): a MathematicalProgram read once into fixed arrays.

`QpStructure` holds the program's costs, rows and bounds, and the patterns of the QP's
Hessian (upper triangle) and constraint Jacobian, each contribution mapped to its slot
in the CSC data once (`_Pattern`). Per iteration only numbers move (`evaluate`,
`hessian_data`); `refresh` re-reads the bindings a caller changed between solves, and
says when their structure changed. `is_positive_definite` is the convexity check of the
augmented Hessian: a sparse LDLᵀ with diagonal pivoting (Sylvester's law of inertia).
"""

from __future__ import annotations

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

from drake_locomotion.planning.qp_nonzeros import JacobianGather, ProjectedHessian
from drake_locomotion.planning.qp_patterns import (
    _cat,
    _Pattern,
    _QuadraticRows,
    _row_pairs,
    _symmetric,
    _variable_indices,
    matvec,
)


class QpStructure:
    """The program read once into fixed arrays: costs, rows, bounds and the patterns of
    the QP's Hessian and Jacobian (see the module docstring)."""

    def __init__(self, prog: MathematicalProgram, like: QpStructure | None = None):
        """`like`: the structure of a program built by the same calls with other
        numbers (the MPC's horizons that differ only in their pairs of feet, headings
        or terrain heights): its variable indices and patterns are taken instead of
        being found again, once the bindings are checked to have the same kinds and
        sizes, the same linear sparsity and the same kinds of rows; otherwise (or
        without `like`) everything is read from the program."""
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
        costs = prog.GetAllCosts()
        for binding in costs:
            e = binding.evaluator()
            if not isinstance(e, (QuadraticCost, LinearCost)):
                raise ValueError(
                    f"sqp supports quadratic and linear costs only, not {type(e).__name__}"
                )
        self._layout = tuple(
            tuple(b.evaluator().num_vars() for b in group)
            for group in (linear, boxes, quadratic, generic, costs)
        )
        self.cloned = like is not None and like._layout == self._layout and self.n == like.n
        if self.cloned and self._read_like(like, quadratic, costs):
            return
        self.cloned = False
        self.quad = _QuadraticRows(prog, quadratic)
        self._lin_ids = _variable_indices(prog, linear)
        self._box_ids = _variable_indices(prog, boxes)
        self._gen_ids = _variable_indices(prog, generic)
        self._costs = list(zip(costs, _variable_indices(prog, costs)))
        self._index_bindings()
        self._read_costs()
        self._read_linear()
        self._read_boxes()
        self._build_rows()
        self._build_hessian()

    def _index_bindings(self) -> None:
        # Bindings are found again by their evaluator; the wrappers are kept alive so
        # that pybind11 hands out the same Python object (and id) for each evaluator.
        linear, boxes, generic = self.linear, self.boxes, self.generic
        quadratic = self.quad.bindings
        self._evaluators = [b.evaluator() for b in (*linear, *boxes, *quadratic, *generic)] + [
            b.evaluator() for b, _ in self._costs
        ]
        self._index = {id(b.evaluator()): ("lin", i) for i, b in enumerate(linear)}
        self._index.update({id(b.evaluator()): ("box", i) for i, b in enumerate(boxes)})
        self._index.update({id(b.evaluator()): ("cost", i) for i, (b, _) in enumerate(self._costs)})
        self._index.update({id(b.evaluator()): ("quad", i) for i, b in enumerate(quadratic)})
        # Generic rows are evaluated afresh at every iteration: nothing to re-read.
        self._index.update({id(b.evaluator()): ("generic", i) for i, b in enumerate(generic)})

    def _read_like(self, like: QpStructure, quadratic, costs) -> bool:
        """The numbers read from the program, the indices and patterns taken from
        `like`; False when the program's linear sparsity, box equalities or row kinds
        differ from `like`'s (the caller then builds from scratch)."""
        self.quad = _QuadraticRows(self.prog, quadratic, like=like.quad)
        self._lin_ids, self._box_ids, self._gen_ids = like._lin_ids, like._box_ids, like._gen_ids
        self._costs = list(zip(costs, (ids for _b, ids in like._costs)))
        self._index_bindings()
        self._read_costs(like)
        self._read_linear()
        if not (
            self.m_lin == like.m_lin
            and np.array_equal(self._lin_rows, like._lin_rows)
            and np.array_equal(self._lin_cols, like._lin_cols)
        ):
            return False
        self._read_boxes()
        if not np.array_equal(self.box_eq_ids, like.box_eq_ids):
            return False
        return self._build_rows(like) and self._build_hessian(like)

    # -- reading the program, once (and again for the bindings a caller changed) -------
    def _read_costs(self, like: QpStructure | None = None):
        self._cost_Q = []
        self._cost_rc = []
        self.q = np.zeros(self.n)
        self.const = 0.0
        self._cost_linear = []
        self._costs_written = []  # `set_linear_costs` since, for `_cost_linear_written`
        self._lc_off = None
        for binding, ids in self._costs:
            e = binding.evaluator()
            if isinstance(e, QuadraticCost):
                Q = _symmetric(e.Q())
                k = len(ids)
                self._cost_Q.append(Q.ravel())
                if like is None:
                    self._cost_rc.append((np.repeat(ids, k), np.tile(ids, k)))
                self._cost_linear.append((ids, e.b(), e.c()))
            else:
                self._cost_Q.append(np.zeros(0))
                if like is None:
                    self._cost_rc.append((np.zeros(0, int), np.zeros(0, int)))
                self._cost_linear.append((ids, e.a(), e.b()))
        if like is not None:
            self._cost_rc = like._cost_rc
            self._lc_ids, self._lc_off = like._lc_ids, like._lc_off
            self._sum_linear_costs()
            self._cost_pattern = like._cost_pattern.clone()
            self._assemble_cost_hessian()
            if like._cost_convex_key is not None and np.array_equal(
                self._cost_values, like._cost_values
            ):
                self._cost_convex_key, self._cost_convex = like._cost_convex_key, like._cost_convex
            return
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
        """q and the constant from the costs' linear terms, kept flat (`_lc_*`) so that
        `set_linear_costs` writes numbers in place."""
        if getattr(self, "_lc_off", None) is None:
            ids = [np.asarray(i, dtype=np.int64) for i, _b, _c in self._cost_linear]
            self._lc_ids = _cat(ids, np.int64)
            self._lc_off = np.cumsum([0] + [len(i) for i in ids])
        self._lc_vals = _cat(
            [np.asarray(b, dtype=float).ravel() for _i, b, _c in self._cost_linear]
        )
        self._lc_const = np.array([float(c) for _i, _b, c in self._cost_linear])
        self._sum_flat_linear_costs()

    def _sum_flat_linear_costs(self):
        self.q = np.bincount(self._lc_ids, weights=self._lc_vals, minlength=self.n)
        self.const = float(self._lc_const.sum())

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
            # The entries of Drake's CSC matrix in its own order (what `tocoo` gives,
            # without scipy's checks: a third of this loop).
            A = e.get_sparse_A()
            a_row = A.indices
            a_col = np.repeat(np.arange(A.shape[1], dtype=a_row.dtype), np.diff(A.indptr))
            rows.append(a_row + r)
            cols.append(ids[a_col])
            vals.append(A.data)
            lbs.append(e.lower_bound())
            ubs.append(e.upper_bound())
            self._lin_slices.append(slice(r, r + A.shape[0]))
            self._lin_nnz.append((a_row.copy(), a_col))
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
        self._cost_linear_written()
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

    # -- numbers written in place (the MPC's per-period update, no Drake binding) ----
    def _kind_of(self, binding, kind: str) -> int:
        found, i = self._index.get(id(binding.evaluator()), (None, None))
        if found != kind:
            raise ValueError(f"{binding} is not a {kind} binding of this program")
        return i

    def box_equality_slots(self, binding) -> np.ndarray:
        """Where a bounding box whose every entry is an equality (lb = ub) sits in
        `box_eq_vals`, in the binding's variable order."""
        i = self._kind_of(binding, "box")
        off = np.cumsum([0, *self._box_eq_pattern])
        if self._box_eq_pattern[i] != len(self._box_ids[i]):
            raise ValueError(f"{binding} is not an equality on every entry")
        return np.arange(off[i], off[i + 1])

    def linear_rows(self, binding) -> slice:
        """The rows of a linear binding in `lin_lb`, `lin_ub` and `A_lin`."""
        return self._lin_slices[self._kind_of(binding, "lin")]

    def rows_of(self, binding) -> np.ndarray:
        """The rows of a linear or quadratic binding in g(z) (`evaluate`'s order)."""
        kind, i = self._index.get(id(binding.evaluator()), (None, None))
        if kind == "lin":
            s = self._lin_slices[i]
            return np.arange(s.start, s.stop)
        if kind == "quad":
            return np.array([self.m_lin + i])
        raise ValueError(f"{binding} is not a linear or quadratic binding of this program")

    def cost_index(self, binding) -> int:
        return self._kind_of(binding, "cost")

    def set_box_equalities(self, slots: np.ndarray, values) -> None:
        self.box_eq_vals[slots] = values

    def set_row_bounds(self, rows: slice, lb, ub) -> None:
        """New bounds of linear rows; an equality stays one (and an inequality one)."""
        self.lin_lb[rows] = lb
        self.lin_ub[rows] = ub

    def _cost_slots(self, costs: np.ndarray, width: int) -> np.ndarray:
        """The slots in `_lc_vals` of the linear coefficients of the cost bindings
        `costs` (k, width), kept per array object `costs` (the MPC's writer passes the
        same index arrays each period)."""
        kept = self.__dict__.setdefault("_cost_slots_kept", {})
        hit = kept.get(id(costs))
        if hit is None or hit[0] is not costs or hit[1] != width or hit[2] is not self._lc_off:
            if len(kept) > 8:  # not the writer's arrays: keep none
                kept.clear()
            slots = self._lc_off[costs][:, None] + np.arange(width)
            hit = kept[id(costs)] = (costs, width, self._lc_off, slots)
        return hit[3]

    def set_linear_costs(self, *groups) -> None:
        """Per group (costs, b, c): the linear coefficients b (k, w) and constants c (k,)
        of the quadratic or linear cost bindings `costs` (indices from `cost_index`,
        each of width w)."""
        for costs, b, c in groups:
            self._lc_vals[self._cost_slots(costs, b.shape[1])] = b
            self._lc_const[costs] = c
            self._costs_written.append(costs)
        self._sum_flat_linear_costs()

    def _cost_linear_written(self) -> None:
        """The numbers `set_linear_costs` wrote, put into `_cost_linear` (what a partial
        `refresh` sums the linear costs from) when one is about to read it, instead of
        at every write (43-53 cost bindings an MPC period)."""
        off = self._lc_off
        for costs in self._costs_written:
            for i in costs:
                b = self._lc_vals[off[i] : off[i + 1]].copy()
                self._cost_linear[i] = (self._cost_linear[i][0], b, self._lc_const[i])
        self._costs_written = []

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

    def _build_rows(self, like: QpStructure | None = None) -> bool:
        """All rows g(z) = [linear; quadratic; generic; box equalities], their
        Jacobian's pattern and its split into equality (J_E) and inequality (J_I) rows;
        with `like`, its patterns, when the kinds of rows are its (else False)."""
        n = self.n
        q = self.quad
        self._gen_sizes = [b.evaluator().num_constraints() for b in self.generic]
        m_gen = int(sum(self._gen_sizes))
        self.m_quad, self.m_gen = q.m, m_gen
        self.m = self.m_lin + q.m + m_gen + len(self.box_eq_ids)
        lb, ub = self._row_bounds()
        self.eq_mask = lb == ub
        self._finite_lb, self._finite_ub = np.isfinite(lb), np.isfinite(ub)
        self._finite_xl, self._finite_xu = np.isfinite(self.xl), np.isfinite(self.xu)
        if like is not None:
            if not (
                self.m == like.m and self._gen_sizes == like._gen_sizes and self._row_kinds_as(like)
            ):
                return False
            for name in (
                "eq_rows",
                "ineq_rows",
                "_jac_is_eq",
                "_jac_rows",
                "_jac_cols",
                "_n_quad_jac",
                "_n_gen_jac",
            ):
                setattr(self, name, getattr(like, name))
            self.JE, self.JI = like.JE.clone(), like.JI.clone()
            return True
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
        return True

    def _row_kinds_as(self, like: QpStructure) -> bool:
        """The same equality rows and finite sides (rows and bounds) as `like`."""
        return all(
            np.array_equal(getattr(self, a), getattr(like, a))
            for a in ("eq_mask", "_finite_lb", "_finite_ub", "_finite_xl", "_finite_xu")
        )

    def _build_hessian(self, like: QpStructure | None = None) -> bool:
        """The pattern of H's upper triangle: the cost's blocks, each quadratic row's
        block, each equality row's a aᵀ (the augmentation), each generic binding's
        block and the diagonal; with `like`, its pattern (the same rows, variables and
        equality rows: checked by `_build_rows`)."""
        n, q = self.n, self.quad
        if like is not None:
            self._quad_entries, self._aug_pairs = like._quad_entries, like._aug_pairs
            self._h_offsets, self._box_eq_diag = like._h_offsets, like._box_eq_diag
            self._aug_values = None
            self.H = like.H.clone()
            if getattr(like, "_h_sym", None) is not None:
                self._h_sym, self._h_sym_slots = like._h_sym.clone(), like._h_sym_slots
            return True
        parts_r, parts_c = [self._cost_pattern_rows()], [self._cost_pattern_cols()]
        # Each quadratic row's block, over its own variables and in the upper triangle
        # only: the entries (row er, slots ei, ej).
        er, ei, ej = np.nonzero(q.mask[:, :, None] & q.mask[:, None, :])
        ri, rj = q.idx[er, ei], q.idx[er, ej]
        upper = ri <= rj
        self._quad_entries = (er[upper], ei[upper], ej[upper])
        parts_r.append(ri[upper])
        parts_c.append(rj[upper])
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
        return True

    def _cost_pattern_rows(self):
        return (
            np.concatenate([rc[0] for rc in self._cost_rc]) if self._cost_rc else np.zeros(0, int)
        )

    def _cost_pattern_cols(self):
        return (
            np.concatenate([rc[1] for rc in self._cost_rc]) if self._cost_rc else np.zeros(0, int)
        )

    # -- per iteration: numbers only ------------------------------------------------
    def evaluate(self, z, g=None):
        """Row values g(z) and Jacobian data (linear, quadratic, generic, box) at z, and
        the generic bindings' dense Jacobians. `g`: g(z) when the caller has it (`values`
        at this z), then not computed again (programs without generic rows)."""
        q = self.quad
        if g is not None and not self.generic:
            grads = q.gradients(z)
            ones = np.ones(len(self.box_eq_ids))
            return g, np.concatenate([self._lin_vals, grads.ravel()[q.masked()], ones]), grads, []
        g_lin = matvec(self.A_lin, z)
        zs = q.gather(z)
        g_quad = q.values(z, zs)
        grads = q.gradients(z, zs)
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
            [self._lin_vals, grads.ravel()[q.masked()], _cat(d_gen), np.ones(len(self.box_eq_ids))]
        )
        return g, jac, grads, G_gen

    def violation(self, z, g=None, bounds=None) -> np.ndarray:
        """Per row and per bounded variable: how far z is outside its bounds (`g`, the
        row values at z, and `bounds`, `_row_bounds()`, when the caller has them)."""
        if g is None:
            g = self.values(z)
        lb, ub = self._row_bounds() if bounds is None else bounds
        rows = np.maximum(lb - g, 0.0) + np.maximum(g - ub, 0.0)
        box = np.maximum(self.xl - z, 0.0) + np.maximum(z - self.xu, 0.0)
        return np.concatenate([rows, box])

    def jacobians(self, jac):
        """J_E and J_I from the Jacobian data `jac` (the patterns' matrix objects, whose
        transposes `kkt_residual` reads)."""
        gather = self.__dict__.get("_jacobian_gather", False)
        if gather is False:
            gather = self._jacobian_gather = JacobianGather.make(self)
        if gather is not None:  # one contribution per slot: the same numbers gathered
            data_E, data_I = gather.data(jac)
            return self.JE.matrix(data_E), self.JI.matrix(data_I)
        jE = self.JE.matrix(self.JE.assemble(jac[self._jac_is_eq]))
        jI = self.JI.matrix(self.JI.assemble(jac[~self._jac_is_eq]))
        return jE, jI

    def kkt_residual(self, grad, y, zi, zb, g, lb, ub, z) -> float:
        """The scaled KKT residual at z (stationarity, then the complementarity of the
        inequality rows and of the bounds, over 1 + |∇f|_∞), with the Jacobians last
        set by `jacobians` and the multipliers y (equality rows), zi (inequality rows)
        and zb (bounds)."""
        stat = grad + matvec(self.JE.transposed(), y) + matvec(self.JI.transposed(), zi) + zb
        gi = g[self.ineq_rows]
        slack_hi = np.minimum(ub[self.ineq_rows] - gi, 1e6)
        slack_lo = np.minimum(gi - lb[self.ineq_rows], 1e6)
        comp = np.maximum(zi, 0) * np.abs(slack_hi) + np.maximum(-zi, 0) * np.abs(slack_lo)
        bhi = np.minimum(self.xu - z, 1e6)
        blo = np.minimum(z - self.xl, 1e6)
        comp_b = np.maximum(zb, 0) * np.abs(bhi) + np.maximum(-zb, 0) * np.abs(blo)
        scale = 1.0 + float(np.max(np.abs(grad)))
        parts = [np.max(np.abs(stat)) / scale if stat.size else 0.0]
        if comp.size:
            parts.append(float(np.max(comp)) / scale)
        if comp_b.size:
            parts.append(float(np.max(comp_b)) / scale)
        return float(max(parts))

    def values(self, z) -> np.ndarray:
        """g(z), the same numbers as `evaluate`'s first output, without the Jacobian
        (generic rows: `evaluate`'s, whose values come with their gradients)."""
        if self.generic:
            return self.evaluate(z)[0]
        return np.concatenate([matvec(self.A_lin, z), self.quad.values(z), z[self.box_eq_ids]])

    def cost(self, z) -> float:
        return float(0.5 * z @ matvec(self.P, z) + self.q @ z + self.const)

    def hessian_data(self, mode: str, nu_quad, nu_gen, grads, G_gen, sigma: float, delta: float):
        """H's upper-triangle data for `mode` (see the module docstring)."""
        q = self.quad
        if mode == "projected" and q.m and not self.generic and np.isfinite(nu_quad).all():
            # The same sums on the nonzero contributions only (`qp_nonzeros`).
            entries = q.entries(*self._quad_entries)
            fast = self.__dict__.get("_projected")
            if fast is None or not fast.current(self, entries):
                fast = self._projected = ProjectedHessian(self, entries)
            return fast.data(nu_quad, delta)
        o = self._h_offsets
        values = np.zeros(o[-1])
        values[o[0] : o[1]] = self._cost_values
        if q.m and mode != "gauss_newton":
            er, ei, ej = self._quad_entries
            Qe, Qe_plus, Qe_minus = q.entries(er, ei, ej)
            nu = nu_quad[er]
            # The PSD part of ν Q in closed form: max(ν, 0) Q⁺ + max(-ν, 0) Q⁻, as
            # |ν| Q⁺ where ν > 0, else |ν| Q⁻ (one product per entry: the same numbers,
            # the other term being a zero that H's assembly adds away).
            block = np.abs(nu) * np.where(nu > 0.0, Qe_plus, Qe_minus)
            if mode == "augmented":
                # Equality rows: the exact term plus the augmentation 2σ ∇g ∇gᵀ.
                quad_eq = self.eq_mask[self.m_lin : self.m_lin + q.m][er]
                exact = nu * Qe + 2 * sigma * grads[er, ei] * grads[er, ej]
                block = np.where(quad_eq, exact, block)
            values[o[1] : o[2]] = block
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
