"""A sequential quadratic programming solver for MathematicalPrograms whose costs are
quadratic and whose constraints are linear, quadratic (Drake QuadraticConstraint,
including bilinear rows) or, for a few rows, generic (evaluated with AutoDiffXd).

Why: every row of the locomotion program is at most bilinear in its lifted variables, so
the Lagrangian's Hessian is exact and cheap, H = P - Σ λ_i Q_i, where Drake's IPOPT and
SNOPT only run quasi-Newton approximations. Each iteration solves one sparse convex QP
with one of Drake's QP solvers (Clarabel by default, OSQP on request):

    min_d ½ dᵀ H⁺ d + ∇f(z)ᵀ d   s.t.   lb <= g(z) + J(z) d <= ub,

where H⁺ = P + Σ_i [−λ_i Q_i]⁺ + δ I keeps the positive-semidefinite part of each
constraint's curvature term (an eigen-decomposition of each small Q_i block, so the
convexification is local to each row and stays sparse). A backtracking line search on the
ℓ1 merit φ(z) = f(z) + ρ ||viol(z)||₁ globalizes the iteration.

Everything is read from the program itself (costs, bounds, coefficients), once per
solve, so a caller can update bindings between solves (the MPC does) without rebuilding.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.solvers import (
    BoundingBoxConstraint,
    ClarabelSolver,
    LinearConstraint,
    LinearCost,
    LinearEqualityConstraint,
    MathematicalProgram,
    OsqpSolver,
    QuadraticConstraint,
    QuadraticCost,
    SolverOptions,
)

QP_SOLVERS = ("clarabel", "osqp", "piqp")
HESSIAN_MODES = ("augmented", "projected", "gauss_newton")

DEFAULTS = {
    # Largest number of SQP iterations [-].
    "max_iterations": 60,
    # Stop when the step's infinity norm falls below this (relative) [-] ...
    "tolerance": 1e-6,
    # ... and every row is violated by at most this [-].
    "feasibility_tolerance": 1e-7,
    # QP solver: clarabel (interior point, accurate) or osqp (ADMM, fast when loose).
    "qp_solver": "clarabel",
    # Tolerance handed to the QP solver (Clarabel's gap and feasibility tolerances,
    # OSQP's eps_abs and eps_rel) [-].
    "qp_tolerance": 1e-8,
    # Diagonal regularization δ of the QP Hessian [-].
    "regularization": 1e-6,
    # Constraint curvature in the QP: "augmented" (exact Lagrangian Hessian made convex
    # by σ JᵀJ on the equality rows, falling back to "projected" if the QP fails),
    # "projected" (PSD part of each row's term) or "gauss_newton" (P alone).
    "hessian": "augmented",
    # σ of the augmented Hessian [-].
    "augmentation": 100.0,
    # When a QP's linearized constraints are infeasible, solve it again in elastic mode:
    # the inequality rows get slacks at this ℓ1 price, the equality rows stay hard [-].
    "elastic_weight": 1e4,
    # Print one line per iteration.
    "verbose": False,
    "kkt_tolerance": 1e-6,
    "real_time": False,
    "real_time_tolerance": 1e-3,
}


@dataclass
class SqpOutput:
    z: np.ndarray
    success: bool
    status: str
    cost: float
    info: dict = field(default_factory=dict)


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
        self.refresh()

    def refresh(self):
        for i, binding in enumerate(self.bindings):
            e = binding.evaluator()
            n = e.num_vars()
            self.Q[i, :n, :n] = e.Q()
            self.b[i, :n] = e.b()
            self.lb[i] = e.lower_bound()[0]
            self.ub[i] = e.upper_bound()[0]

    def values(self, z):
        zs = z[self.idx] * self.mask
        return 0.5 * np.einsum("mi,mij,mj->m", zs, self.Q, zs) + np.einsum("mi,mi->m", self.b, zs)

    def jacobian(self, z):
        zs = z[self.idx] * self.mask
        grad = np.einsum("mij,mj->mi", self.Q, zs) + self.b
        rows = np.repeat(np.arange(self.m), self.width)
        keep = self.mask.ravel()
        return rows[keep], self.idx.ravel()[keep], grad.ravel()[keep]


class SqpSolver:
    """SQP with exact (convexified) curvature on one of Drake's QP solvers.

    The QP over the step d is a MathematicalProgram built once: its Hessian is a sum of
    small QuadraticCost bindings, one per clique of the problem (each cost binding, each
    quadratic row, each equality row), so it stays as sparse as the program; every
    iteration updates the bindings' coefficients and solves it again.
    """

    def __init__(self, prog: MathematicalProgram):
        self.prog = prog
        self.n = prog.num_vars()
        linear, quadratic, generic = [], [], []
        for binding in prog.GetAllConstraints():
            e = binding.evaluator()
            if isinstance(e, (LinearConstraint, LinearEqualityConstraint, BoundingBoxConstraint)):
                linear.append(binding)
            elif isinstance(e, QuadraticConstraint):
                quadratic.append(binding)
            else:
                generic.append(binding)
        self.linear = linear
        self.generic = generic
        self.quad = _QuadraticRows(prog, quadratic)
        self._linear_ids = [np.asarray(prog.FindDecisionVariableIndices(b.variables())) for b in linear]
        self._generic_ids = [np.asarray(prog.FindDecisionVariableIndices(b.variables())) for b in generic]
        self._cost_ids = []
        for binding in prog.GetAllCosts():
            e = binding.evaluator()
            if not isinstance(e, (QuadraticCost, LinearCost)):
                raise ValueError(f"sqp supports quadratic and linear costs only, not {type(e).__name__}")
            self._cost_ids.append((binding, np.asarray(prog.FindDecisionVariableIndices(binding.variables()))))
        self._build_qp()

    # -- the QP, built once --------------------------------------------------------------
    def _build_qp(self):
        """The QP over d: its Hessian is a sum of dense blocks over groups of variables.

        Every contribution to the Hessian lives on a small clique of variables (a cost
        binding, a quadratic row, an equality row, a generic binding, each variable's
        regularization). Cliques are packed greedily into groups of at most
        `_GROUP_SIZE` variables (each clique inside one group), and each group is one
        QuadraticCost binding, so the QP stays sparse with few bindings to update."""
        cliques = []  # (kind, payload, ids)
        for ci, (binding, ids) in enumerate(self._cost_ids):
            if isinstance(binding.evaluator(), QuadraticCost):
                cliques.append(("cost", ci, ids))
        for i in range(self.quad.m):
            cliques.append(("quad", i, self.quad.idx[i, self.quad.mask[i]]))
        self._eq_rows = []  # (linear binding index, row, position of the row's entries)
        for bi, (binding, ids) in enumerate(zip(self.linear, self._linear_ids)):
            e = binding.evaluator()
            A = e.get_sparse_A().tocsr()
            for r in np.flatnonzero(e.lower_bound() == e.upper_bound()):
                cols = A.indices[A.indptr[r] : A.indptr[r + 1]]
                if len(cols):
                    cliques.append(("eq", len(self._eq_rows), ids[cols]))
                    self._eq_rows.append((bi, r))
        for gi, ids in enumerate(self._generic_ids):
            cliques.append(("generic", gi, ids))
        groups, where = _pack_cliques([ids for _, _, ids in cliques], self.n, _GROUP_SIZE)
        # Flat storage of every group's dense block, plus one dummy slot at the end.
        sizes = np.array([len(g) for g in groups])
        offsets = np.concatenate([[0], np.cumsum(sizes**2)])
        self._group_offsets = offsets
        self._group_sizes = sizes
        self._flat_size = int(offsets[-1]) + 1
        pos_in_group = []
        for g in groups:
            pos_in_group.append({v: i for i, v in enumerate(g)})

        def targets(ids, gi):
            pos = np.array([pos_in_group[gi][v] for v in ids])
            return offsets[gi] + pos[:, None] * sizes[gi] + pos[None, :]

        self._targets = {"cost": {}, "eq": {}, "generic": {}}
        w = self.quad.width
        self._quad_targets = np.full((self.quad.m, w, w), self._flat_size - 1)
        for (kind, payload, ids), gi in zip(cliques, where):
            t = targets(ids, gi)
            if kind == "quad":
                k = len(ids)
                self._quad_targets[payload, :k, :k] = t
            else:
                self._targets[kind][payload] = t
        self._diag_targets = np.zeros(self.n, dtype=int)
        covered = np.zeros(self.n, dtype=bool)
        for gi, g in enumerate(groups):
            for v in g:
                if not covered[v]:
                    i = pos_in_group[gi][v]
                    self._diag_targets[v] = offsets[gi] + i * sizes[gi] + i
                    covered[v] = True
        self._groups = groups
        self._qp = _QpProgram(self.n, groups)
        self._qp_elastic = None

    # -- reading the program ----------------------------------------------------------
    def _read_costs(self):
        rows, cols, vals = [], [], []
        q = np.zeros(self.n)
        const = 0.0
        for binding, ids in self._cost_ids:
            e = binding.evaluator()
            if isinstance(e, QuadraticCost):
                Q = e.Q()
                ii, jj = np.nonzero(Q)
                rows.append(ids[ii])
                cols.append(ids[jj])
                vals.append(Q[ii, jj])
                np.add.at(q, ids, e.b())
                const += e.c()
            else:
                np.add.at(q, ids, e.a())
                const += e.b()
        if rows:
            P = sp.csr_matrix(
                (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(self.n, self.n)
            )
        else:
            P = sp.csr_matrix((self.n, self.n))
        return P, q, const

    def _read_linear(self):
        rows, cols, vals, lbs, ubs = [], [], [], [], []
        r = 0
        for binding, ids in zip(self.linear, self._linear_ids):
            e = binding.evaluator()
            A = e.get_sparse_A().tocoo()
            rows.append(A.row + r)
            cols.append(ids[A.col])
            vals.append(A.data)
            lbs.append(e.lower_bound())
            ubs.append(e.upper_bound())
            r += A.shape[0]
        if r == 0:
            return sp.csr_matrix((0, self.n)), np.zeros(0), np.zeros(0)
        A = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(r, self.n))
        return A, np.concatenate(lbs), np.concatenate(ubs)

    def _generic(self, z):
        """Values, Jacobian triplets, bounds and per-binding gradients of generic rows."""
        vals, rows, cols, data, lbs, ubs, grads = [], [], [], [], [], [], []
        r = 0
        for binding, ids in zip(self.generic, self._generic_ids):
            e = binding.evaluator()
            ad = e.Eval(InitializeAutoDiff(z[ids]))
            v = ExtractValue(ad).ravel()
            G = ExtractGradient(ad).reshape(len(v), len(ids))
            ii, jj = np.nonzero(np.ones_like(G))
            rows.append(ii + r)
            cols.append(ids[jj])
            data.append(G[ii, jj])
            vals.append(v)
            lbs.append(e.lower_bound())
            ubs.append(e.upper_bound())
            grads.append(G)
            r += len(v)
        if r == 0:
            empty = np.zeros(0)
            return empty, (np.zeros(0, int), np.zeros(0, int), empty), empty, empty, grads
        return (
            np.concatenate(vals),
            (np.concatenate(rows), np.concatenate(cols), np.concatenate(data)),
            np.concatenate(lbs),
            np.concatenate(ubs),
            grads,
        )

    @staticmethod
    def _violation(g, lb, ub):
        return np.maximum(lb - g, 0.0) + np.maximum(g - ub, 0.0)

    def _violations(self, z, A_lin, lb_lin, ub_lin):
        parts = [
            self._violation(A_lin @ z, lb_lin, ub_lin),
            self._violation(self.quad.values(z), self.quad.lb, self.quad.ub),
        ]
        if self.generic:
            gg, _, lbg, ubg, _ = self._generic(z)
            parts.append(self._violation(gg, lbg, ubg))
        return np.concatenate(parts)

    # -- the iteration ------------------------------------------------------------------
    def solve(self, z0: np.ndarray, options: dict | None = None) -> SqpOutput:
        """Runs the SQP from z0 with `options` (see DEFAULTS)."""
        opts = dict(DEFAULTS)
        for key, value in (options or {}).items():
            if key not in DEFAULTS:
                raise ValueError(f"unknown sqp option '{key}' (known: {', '.join(DEFAULTS)})")
            opts[key] = value
        self.quad.refresh()
        P, q, const = self._read_costs()
        A_lin, lb_lin, ub_lin = self._read_linear()
        sigma = float(opts["augmentation"])
        self._refresh_constant_blocks(sigma, float(opts["regularization"]))
        z = np.array(z0, dtype=float)
        n = self.n
        qp_solver, qp_options = _qp_solver(opts["qp_solver"], float(opts["qp_tolerance"]))

        def cost(z):
            return 0.5 * z @ (P @ z) + q @ z + const

        mq = self.quad.m
        m_lin = A_lin.shape[0]
        quad_eq = self.quad.lb == self.quad.ub
        lam_q = np.zeros(mq)
        rho = 10.0
        status = "iteration limit"
        success = False
        it = 0
        step_norm = np.inf
        fallbacks = 0
        elastic_steps = 0
        eq_rows = np.concatenate([lb_lin == ub_lin, quad_eq])
        for it in range(1, int(opts["max_iterations"]) + 1):
            gq = self.quad.values(z)
            qr, qc, qv = self.quad.jacobian(z)
            gg, (gr, gc, gv), lbg, ubg, ggrads = self._generic(z)
            J = sp.csr_matrix(
                (np.concatenate([qv, gv]), (np.concatenate([qr, gr + mq]), np.concatenate([qc, gc]))),
                shape=(mq + len(gg), n),
            )
            A = sp.vstack([A_lin, J]).tocsc()
            lin_val = A_lin @ z
            lb = np.concatenate([lb_lin - lin_val, self.quad.lb - gq, lbg - gg])
            ub = np.concatenate([ub_lin - lin_val, self.quad.ub - gq, ubg - gg])
            grad = P @ z + q
            mode = opts["hessian"]
            ok = False
            for attempt in ([mode, "projected"] if mode == "augmented" else [mode]):
                g_aug = self._update_curvature(attempt, lam_q, quad_eq, qv, ggrads, sigma, A, lb, ub)
                d, lam, ok = self._solve_qp(qp_solver, qp_options, grad + g_aug, A, lb, ub)
                if ok and np.all(np.isfinite(d)):
                    break
                fallbacks += 1
            if not ok and opts["elastic_weight"] > 0:
                d, lam, ok = self._solve_qp(qp_solver, qp_options, grad + g_aug, A, lb, ub, elastic=float(opts["elastic_weight"]))
                ok = ok and np.all(np.isfinite(d))
                if ok:
                    elastic_steps += 1
                    rho = max(rho, float(opts["elastic_weight"]))
            if not ok:
                status = "QP subproblem failed (linearized constraints infeasible)"
                break
            lam_new_q = lam[m_lin : m_lin + mq]
            # Backtracking on the ℓ1 merit φ = f + ρ Σ viol.
            rho = max(rho, 1.1 * float(np.max(np.abs(lam))) if lam.size else rho)
            viol0 = self._violations(z, A_lin, lb_lin, ub_lin).sum()
            phi0 = cost(z) + rho * viol0
            dderiv = grad @ d - rho * viol0
            alpha = 1.0
            for _ in range(30):
                zt = z + alpha * d
                phit = cost(zt) + rho * self._violations(zt, A_lin, lb_lin, ub_lin).sum()
                if phit <= phi0 + 1e-4 * alpha * min(dderiv, 0.0) + 1e-12 * (1 + abs(phi0)):
                    break
                alpha *= 0.5
            z = zt
            lam_q = (1 - alpha) * lam_q + alpha * lam_new_q
            step_norm = alpha * float(np.max(np.abs(d))) if d.size else 0.0
            viol = self._violations(z, A_lin, lb_lin, ub_lin)
            maxv = float(viol.max()) if viol.size else 0.0
            if opts["verbose"]:
                print(f"sqp {it:3d} f={cost(z):.6e} viol={maxv:.2e} |d|={step_norm:.2e} alpha={alpha:.3g} rho={rho:.3g}")
            if maxv <= opts["feasibility_tolerance"] and step_norm <= opts["tolerance"] * (1 + np.max(np.abs(z))):
                status = "converged"
                success = True
                break
        viol = self._violations(z, A_lin, lb_lin, ub_lin)
        maxv = float(viol.max()) if viol.size else 0.0
        eqv = viol[: len(eq_rows)][eq_rows]
        if not success and status == "iteration limit" and maxv <= opts["feasibility_tolerance"]:
            status = "iteration limit (feasible)"
        return SqpOutput(
            z=z,
            success=success,
            status=status,
            cost=float(cost(z)),
            info={
                "iterations": it,
                "max_violation": maxv,
                "max_equality_violation": float(eqv.max()) if eqv.size else 0.0,
                "last_step": step_norm,
                "qp_fallbacks": fallbacks,
                "elastic_steps": elastic_steps,
            },
        )

    def _refresh_constant_blocks(self, sigma: float, delta: float):
        """Per solve: the flat Hessian storage with the cost's own blocks, 2σ a aᵀ of
        each linear equality row (the augmentation) and the regularization δ I. Skipped
        when none of those numbers changed since the last solve (an MPC update changes
        bounds and linear terms only)."""
        values = [self._cost_ids[ci][0].evaluator().Q().ravel() for ci in self._targets["cost"]]
        cache = {}
        rows = []
        for ri in self._targets["eq"]:
            bi, r = self._eq_rows[ri]
            if bi not in cache:
                cache[bi] = self.linear[bi].evaluator().get_sparse_A().tocsr()
            A = cache[bi]
            a = A.data[A.indptr[r] : A.indptr[r + 1]]
            rows.append(np.outer(a, a).ravel())
        data = np.concatenate([*values, 2 * sigma * np.concatenate(rows) if rows else np.zeros(0), [delta]])
        if getattr(self, "_constant_data", None) is not None and np.array_equal(data, self._constant_data):
            return
        if getattr(self, "_constant_targets", None) is None:
            self._constant_targets = np.concatenate(
                [*(t.ravel() for t in self._targets["cost"].values()), *(t.ravel() for t in self._targets["eq"].values())]
            ).astype(int)
        n_const = len(self._constant_targets)
        flat = np.bincount(self._constant_targets, weights=data[:n_const], minlength=self._flat_size)
        flat[self._diag_targets] += delta
        self._constant_data = data
        self._flat_constant = flat

    def _update_curvature(self, mode, lam_q, quad_eq, qv, ggrads, sigma, A, lb, ub):
        """Per iteration: each quadratic row's block -λ_i Q_i (exact, plus 2σ J_iᵀJ_i, on
        equality rows in augmented mode; its PSD part on inequality rows and in
        projected mode; nothing for Gauss-Newton), and 2σ JᵀJ of generic equality rows
        in augmented mode, written into the QP's group bindings.

        The augmentation σ ||J_e d - r_e||² over the equality rows (r_e their right-hand
        side) is constant on the QP's feasible set, so it changes neither the QP's
        solution nor its multipliers, but it makes the QP convex near a regular minimum
        and keeps its unconstrained minimizer near the feasible set (the linear term
        -2σ J_eᵀ r_e, returned, conditions the interior point)."""
        flat = self._flat_constant.copy()
        w = self.quad.width
        mq = self.quad.m
        if mq and mode != "gauss_newton":
            M = -lam_q[:, None, None] * self.quad.Q
            psd = np.ones(mq, dtype=bool) if mode == "projected" else ~quad_eq
            if np.any(psd):
                vals, V = np.linalg.eigh(M[psd])
                M[psd] = np.einsum("mij,mj,mkj->mik", V, np.maximum(vals, 0.0), V)
            if mode == "augmented":
                Jrows = np.zeros((mq, w))
                Jrows[self.quad.mask] = qv
                eqi = np.flatnonzero(quad_eq)
                M[eqi] += 2 * sigma * np.einsum("mi,mj->mij", Jrows[eqi], Jrows[eqi])
            flat += np.bincount(self._quad_targets.ravel(), weights=M.ravel(), minlength=self._flat_size)
        if mode == "augmented":
            for gi, G in enumerate(ggrads):
                e = self.generic[gi].evaluator()
                eq = e.lower_bound() == e.upper_bound()
                if np.any(eq):
                    np.add.at(flat, self._targets["generic"][gi], 2 * sigma * G[eq].T @ G[eq])
        self._flat = flat
        if mode != "augmented":
            return np.zeros(self.n)
        eq = np.flatnonzero(np.isfinite(lb) & (lb == ub))
        return -2 * sigma * (A[eq].T @ lb[eq])

    def _solve_qp(self, solver, options, grad, A, lb, ub, elastic: float = 0.0):
        """Solves the QP with the Hessian last written by `_update_curvature`; with
        `elastic` > 0, the inequality rows are softened at that ℓ1 price."""
        if elastic > 0:
            if self._qp_elastic is None:
                soft = np.flatnonzero(~((lb == ub) & np.isfinite(lb)))
                self._qp_elastic = _QpProgram(self.n, self._groups, soft_rows=soft, num_rows=len(lb))
            program = self._qp_elastic
        else:
            program = self._qp
        program.set_hessian(self._flat, self._group_offsets, self._group_sizes)
        return program.solve(solver, options, grad, A, lb, ub, elastic)


class _QpProgram:
    """The QP over the step d as a Drake program built once: one QuadraticCost per
    Hessian group, a linear cost, one sparse linear constraint; in elastic form also
    slacks s⁺, s⁻ >= 0 on the soft rows, lb <= A d + s⁺ - s⁻ <= ub, priced in ℓ1."""

    def __init__(self, n: int, groups, soft_rows=None, num_rows: int = 0):
        qp = MathematicalProgram()
        self.n = n
        self.d = qp.NewContinuousVariables(n, "d")
        self.groups = [
            qp.AddQuadraticCost(np.zeros((len(g), len(g))), np.zeros(len(g)), self.d[np.asarray(g)], is_convex=True)
            for g in groups
        ]
        self.linear = qp.AddLinearCost(np.zeros(n), 0.0, self.d)
        self.soft = None if soft_rows is None else np.asarray(soft_rows)
        variables = self.d
        if self.soft is not None:
            k = len(self.soft)
            self.s = qp.NewContinuousVariables(2 * k, "s")
            qp.AddBoundingBoxConstraint(0.0, np.inf, self.s)
            self.slack_cost = qp.AddLinearCost(np.zeros(2 * k), 0.0, self.s)
            E = sp.csc_matrix((np.ones(k), (self.soft, np.arange(k))), shape=(num_rows, k))
            self.E = sp.hstack([E, -E]).tocsc()
            variables = np.concatenate([self.d, self.s])
        self.constraint = qp.AddLinearConstraint(sp.csc_matrix((1, len(variables))), [-np.inf], [np.inf], variables)
        self.qp = qp

    def set_hessian(self, flat, offsets, sizes):
        for g, block in enumerate(self.groups):
            o, k = offsets[g], sizes[g]
            block.evaluator().UpdateCoefficients(flat[o : o + k * k].reshape(k, k), np.zeros(k), 0.0, is_convex=True)

    def solve(self, solver, options, grad, A, lb, ub, elastic):
        self.linear.evaluator().UpdateCoefficients(grad, 0.0)
        if self.soft is not None:
            self.slack_cost.evaluator().UpdateCoefficients(np.full(self.s.size, elastic), 0.0)
            A = sp.hstack([A, self.E]).tocsc()
        self.constraint.evaluator().UpdateCoefficients(A, lb, ub)
        result = solver.Solve(self.qp, None, options)
        if not result.is_success():
            return None, None, False
        dual = np.asarray(result.GetDualSolution(self.constraint))
        return np.asarray(result.GetSolution(self.d)), dual, True


def _qp_solver(name: str, tol: float):
    options = SolverOptions()
    if name == "clarabel":
        for key in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
            options.SetOption(ClarabelSolver.id(), key, tol)
        return ClarabelSolver(), options
    if name == "osqp":
        for key, value in (("eps_abs", tol), ("eps_rel", tol), ("polishing", 1), ("max_iter", 20000)):
            options.SetOption(OsqpSolver.id(), key, value)
        return OsqpSolver(), options
    raise ValueError(f"unknown qp_solver '{name}' (expected clarabel or osqp)")


# Largest number of variables in one Hessian group of the QP [-].
_GROUP_SIZE = 32


def _pack_cliques(cliques, n: int, limit: int):
    """Greedy packing: returns groups (lists of variable ids) and, per clique, the index
    of a group that contains all of its variables. Groups may overlap; every variable
    is in at least one group."""
    groups: list[list[int]] = []
    members: list[set] = []
    groups_of: list[list[int]] = [[] for _ in range(n)]
    where = [0] * len(cliques)
    order = sorted(range(len(cliques)), key=lambda i: -len(cliques[i]))
    for ci in order:
        ids = [int(v) for v in cliques[ci]]
        cset = set(ids)
        chosen = None
        candidates = {g for v in ids for g in groups_of[v]}
        for g in candidates:
            if cset <= members[g]:
                chosen = g
                break
        if chosen is None:
            for g in sorted(candidates, key=lambda g: len(members[g])):
                if len(members[g] | cset) <= limit:
                    chosen = g
                    break
        if chosen is None:
            chosen = len(groups)
            groups.append([])
            members.append(set())
        for v in ids:
            if v not in members[chosen]:
                members[chosen].add(v)
                groups[chosen].append(v)
                groups_of[v].append(chosen)
        where[ci] = chosen
    loose = [v for v in range(n) if not groups_of[v]]
    for start in range(0, len(loose), limit):
        chunk = loose[start : start + limit]
        groups.append(chunk)
        for v in chunk:
            groups_of[v].append(len(groups) - 1)
    return groups, where
