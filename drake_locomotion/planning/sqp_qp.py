"""The QP path of `sqp.SqpSolver` (a mixin of it): the rows a caller names (soft,
priced, lifted), one QP solver object per structure and mode (hard, soft, elastic), one
QP solved with the configured solver (the far rows screened, the known-rows elastic QP,
the real-time hard QP's iteration cap), the rows its slacks relaxed, and the prebuild
of a structure's solver objects. Moved out of `sqp.py` unchanged, to give that module
room."""

from __future__ import annotations

import numpy as np

from drake_locomotion.planning.elastic_known_rows import known_rows_qp, remember_relaxed
from drake_locomotion.planning.far_rows import screen_of, screened_solve
from drake_locomotion.planning.qp_solvers import BACKENDS, PIQP_MAX_ITERATIONS, slack_columns
from drake_locomotion.planning.qp_structure import QpStructure
from drake_locomotion.planning.sqp_acceptance import _options
from drake_locomotion.scenario import SqpOptions

# A QP slack above this relaxed its row: the step is an elastic one [-].
_SLACK_TOLERANCE = 1e-6


def predicted_start(start: str, ladder: list, z: np.ndarray, price: float) -> str:
    """`SqpOptions.real_time_elastic_predict`: where the next QP starts after a QP that
    relaxed no row. The ℓ1 penalty is exact while every inequality row's multiplier
    |z_i| stays below the price w (the elastic QP is then the regular one); a regular
    QP whose largest |z_i| reached `price` (a fraction of w) holds a row that the
    next linearization will likely make infeasible (point-mass push_recovery_3x: 0.16
    and 0.42 of w on Eq. 10's step-length rows in the period before each of its
    regular QPs at PIQP's iteration cap), so the next QP starts at the first QP with
    slacks (`ladder[1]`), as after an elastic QP that relaxed rows; else `start`."""
    if z is None or z.size == 0 or len(ladder) < 2:
        return start
    return ladder[1] if float(np.max(np.abs(z))) >= price else start


class SqpQpPath:
    """QP-path methods of `SqpSolver` (its program, structure and backends)."""

    def set_soft_rows(self, bindings) -> None:
        """Inequality rows that may become infeasible once linearized (the MPC's
        obstacle rows): when a QP's linearized rows are infeasible, it is solved again
        with one slack per finite side of each of these rows, priced at elastic_weight
        (ℓ1), before the elastic QP with slacks on every inequality row (5-50x slower
        to solve: 2k slacks, where k is every inequality row). Where the rows are
        feasible that QP's step is the hard QP's, with zero slacks (an exact
        penalty). Equality rows are refused."""
        self._soft_bindings = list(bindings)
        self._soft = None
        self._backends = {k: v for k, v in self._backends.items() if k[2] != "soft"}

    def set_priced_rows(self, bindings) -> None:
        """Soft rows (`set_soft_rows`, which must name them too) whose ℓ1-priced
        relaxation is part of the solution: in real-time mode the iterate after a soft
        step that relaxed these rows only is judged at once, and the real-time test
        leaves these rows out (their violation is the slack the soft QP paid for; the
        MPC's Eq. 10 rows with mpc.soft_step_length)."""
        self._priced_bindings = list(bindings)
        self._priced = None

    def set_lifted_rows(self, bindings) -> None:
        """Rows that define lifted variables (the MPC's moment definitions): past the
        first stage a real-time iterate may violate them by real_time_lifted_tolerance
        instead of real_time_horizon_tolerance. After a full step the linear rows hold
        and what is left on these is their linearization error (for μ = r × s, the
        product Δr × Δs of the step), which the next periods' iterations reduce."""
        self._lifted_bindings = list(bindings)
        self._lifted = None

    def _soft_columns(self):
        """(E, rows) of the soft rows on the current structure (E as
        `qp_solvers.slack_columns`, rows: each slack's structure row), or None."""
        S = self.structure
        if not self._soft_bindings:
            return None
        if self._soft is None or self._soft[0] is not S:
            rows = np.concatenate([S.rows_of(b) for b in self._soft_bindings])
            if np.any(S.eq_mask[rows]):
                raise ValueError("set_soft_rows: equality rows cannot be soft")
            position = np.empty(S.m, dtype=np.int64)
            position[S.ineq_rows] = np.arange(len(S.ineq_rows))
            lb, ub = S._row_bounds()
            E = slack_columns(
                len(S.ineq_rows), position[rows], np.isfinite(lb[rows]), np.isfinite(ub[rows])
            )
            self._soft = (S, E)
        return self._soft[1]

    def refresh(self, bindings=None) -> None:
        """Re-reads the numbers of `bindings` (all when None) before the next solve."""
        if not self.structure.refresh(bindings):
            self.structure = QpStructure(self.prog)
            self.quad = self.structure.quad
            self._backends.clear()

    def _backend(
        self, name: str, tol: float, mode: str, condensed: bool = False, scaled: bool = False
    ):
        """The QP solver object of `mode`: hard (no slacks), soft (slacks on the soft
        rows) or elastic (slacks on every inequality row); `condensed`: PIQP's condensed
        KKT solver (also when the program asks for it, `condensed_kkt`); `scaled`: the
        hard QP in `qp_scaling`'s units (`SqpOptions.qp_scaling`)."""
        condensed = bool(condensed or self.condensed_kkt)
        scaled = bool(scaled) and mode == "hard"
        key = (name, tol, mode, condensed) + (("scaled",) if scaled else ())
        if key not in self._backends:
            S = self.structure
            slacks = {
                "hard": None,
                "soft": self._soft_columns() if mode == "soft" else None,
                "elastic": slack_columns(len(S.ineq_rows)) if mode == "elastic" else None,
            }[mode]
            self._backends[key] = BACKENDS[name](S, tol, slacks, self.delta_init, condensed, scaled)
        return self._backends[key]

    def _relaxed_rows(self, backend) -> np.ndarray:
        """The structure rows whose slack in `backend`'s last solution exceeds
        _SLACK_TOLERANCE (none for a hard QP), in increasing order; each row's slack
        (s⁺ + s⁻) in `_last_slack`, in the same order."""
        self._last_slack = np.zeros(0)
        if backend.slacks is None or backend.slack.size == 0:
            return np.zeros(0, dtype=np.int64)
        columns = backend.slacks.indices  # one entry per slack column: its J_I row
        big = backend.slack > _SLACK_TOLERANCE
        relaxed, where = np.unique(columns[big], return_inverse=True)
        self._last_slack = np.bincount(where, backend.slack[big], minlength=relaxed.size)
        return self.structure.ineq_rows[relaxed]

    def _settled_elastic(self, last, fraction: float) -> tuple[bool, tuple]:
        """Whether the last QP's slacks relaxed the rows of `last` (the previous elastic
        step's (rows, slacks), or None), each by its slack there within `fraction` of
        it (`SqpOptions.real_time_elastic_settled`); and this step's (rows, slacks)."""
        now = (self._last_relaxed.copy(), self._last_slack.copy())
        if last is None or not np.array_equal(now[0], last[0]) or now[0].size == 0:
            return False, now
        return bool(np.all(np.abs(now[1] - last[1]) <= fraction * last[1])), now

    def _qp(self, opts: SqpOptions, data, c, JE, bE, JI, hl, hu, xl, xu, mode: str):
        """Solves one QP with the configured solver, retrying with the other one when it fails
        numerically. Returns (d, y, z, zb, status, solver used); relaxed rows: `_last_relaxed`."""
        P = self.structure.H.matrix(data)
        names = [opts.qp_solver] + [s for s in BACKENDS if s != opts.qp_solver]
        status = "not solved"
        self._last_relaxed = np.zeros(0, dtype=np.int64)
        self._last_slack = np.zeros(0)
        qp = (P, c, JE, bE, JI, hl, hu, xl, xu)
        w, tol = float(opts.elastic_weight), float(opts.qp_tolerance)
        known = mode == "elastic" and opts.elastic_known_rows  # `elastic_known_rows`
        flags = (opts.condensed_kkt, opts.qp_scaling)  # the backend kind's
        # The regular QP with the far soft rows screened out (`far_rows`).
        margin = float(opts.far_row_margin) if mode == "hard" and self._soft_bindings else 0.0
        # `real_time_hard_qp_iterations`: the real-time hard QP's PIQP iteration limit.
        limit = PIQP_MAX_ITERATIONS
        if opts.real_time and mode == "hard":
            limit = int(opts.real_time_hard_qp_iterations)
        for name in names:
            out = known_rows_qp(self, name, tol, qp, w) if known else None
            backend = out[-1] if out else self._backend(name, tol, mode, *flags)
            backend.set_max_iterations(limit if mode == "hard" else PIQP_MAX_ITERATIONS)
            try:
                if out:
                    d, y, z, zb, status = out[:-1]
                elif margin > 0:
                    d, y, z, zb, status = screened_solve(self, backend, qp, w, margin, 10 * tol)
                else:
                    d, y, z, zb, status = backend.solve(*qp, w)
            except (ValueError, RuntimeError) as e:  # a numerical failure inside the solver
                d, status = None, f"{type(e).__name__}: {e}"
            if d is not None and np.all(np.isfinite(d)):
                self._last_relaxed = self._relaxed_rows(backend)
                if known:
                    remember_relaxed(self, backend)
                return d, y, z, zb, status, name
            if "INFEASIBLE" in status.upper():  # infeasible is an answer, not a failure
                break
            if opts.real_time and mode == "hard" and "MAX_ITER" in status.upper():
                # A real-time hard QP at PIQP's iteration limit is near-infeasible: the
                # QP with slacks is next, not a retry on the other solver (Clarabel took
                # 35-90 ms on these QPs of push_recovery_3x, and found them infeasible).
                break
        return None, None, None, None, status, None

    def prepare(self, z0: np.ndarray, options: SqpOptions | dict | None = None) -> None:
        """Sets up the QP solver objects of this structure (the hard QP's, with soft
        rows the soft QP's, with `prebuild_elastic` the elastic QP's) on the first QP
        at z0, without solving it, and checks the cost's convexity: the work a first
        solve would otherwise do (the MPC's prebuild)."""
        opts = _options(options)
        if not self.structure.cost_is_convex(float(opts.regularization)):
            return
        data, *qp = self._first_qp(z0, opts)
        qp = (self.structure.H.matrix(data), *qp, float(opts.elastic_weight))
        modes = ["hard"] + (["soft"] if self._soft_columns() is not None else [])
        if opts.prebuild_elastic and float(opts.elastic_weight) > 0:
            modes.append("elastic")  # `prebuild_elastic`: the elastic QP's solver too
        if float(opts.far_row_margin) > 0 and self._soft_bindings:
            screen_of(self, qp[4])  # the far rows' index arrays (`far_rows`)
        for mode in modes:
            backend = self._backend(
                opts.qp_solver,
                float(opts.qp_tolerance),
                mode,
                bool(opts.condensed_kkt),
                bool(opts.qp_scaling),
            )
            backend.setup(*qp)

    def _first_qp(self, z0, opts: SqpOptions):
        """The QP of a first iteration at z0 with zero multipliers (projected, or
        Gauss-Newton, Hessian), as `_qp` takes it: (H data, c, J_E, b_E, J_I, h_l, h_u,
        x_l, x_u)."""
        S = self.structure
        z = np.asarray(z0, dtype=float)
        g, jac, grads, G_gen = S.evaluate(z)
        lb, ub = S._row_bounds()
        jE, jI = S.jacobians(jac)
        mode = "gauss_newton" if opts.hessian == "gauss_newton" else "projected"
        zeros = (np.zeros(S.quad.m), np.zeros(S.m_gen))
        data = S.hessian_data(mode, *zeros, grads, G_gen, 0.0, float(opts.regularization))
        rhs_lo, rhs_hi = lb - g, ub - g
        return (
            data,
            S.P @ z + S.q,
            jE,
            rhs_lo[S.eq_rows],
            jI,
            rhs_lo[S.ineq_rows],
            rhs_hi[S.ineq_rows],
            S.xl - z,
            S.xu - z,
        )
