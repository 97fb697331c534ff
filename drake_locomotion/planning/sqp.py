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

The QP path (`qp_structure.QpStructure`, `qp_solvers`): the sparsity of H (upper
triangle) and of the constraint Jacobian, linear rows included, is fixed once per
program; bounding boxes are the QP's variable bounds. Per iteration only numbers move:
each contribution to H and J is scattered into fixed arrays with `np.bincount` and index
maps computed once, and one QP solver object per structure (PIQP, or Clarabel) is set up
once and then `update()`d.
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

Infeasible linearizations: when the QP's linearized rows have no solution, the QP is
solved again with ℓ1-priced slacks (elastic_weight) on the soft rows a caller named
(`set_soft_rows`: the MPC's obstacle rows, the ones a measured state can put out of
reach), and only if that fails with slacks on every inequality row; equality rows stay
hard. Such a step is an elastic one (the merit's weight rises to the price); the rows
its slacks relaxed are in info["relaxed_rows"] (`elastic_known_rows`: a smaller QP first).
With `real_time_elastic_proximal` ρ > 0 (real-time mode, opt-in) the elastic QP adds
½ ρ ||z + d - z₀||² toward the solve's warm start z₀, and its iterate is judged at once.
With `real_time_elastic_settled` f > 0 (real-time, opt-in) an elastic step that relaxed
the previous elastic step's rows, each by its slack there within the fraction f, has
settled the infeasibility (MPC: Eq. 10's step-length rows after a push): its iterate is
judged by the real-time test, as is the iterate where an elastic step vanished (the
elastic problem's least-violation point), instead of a failure (info["elastic_settled"]).
With `real_time_elastic_carry` k (real-time, opt-in) an iterate from the k-th elastic
step on is applied when the first stage's rows hold, the rest unjudged (the next period
continues from it). `real_time_hard_qp_iterations` caps PIQP on the real-time hard QP:
one stopped there is treated as near-infeasible, and the QP with slacks follows.

Multipliers follow the QP convention: H d + c + J_Eᵀ y + J_Iᵀ z + z_b = 0, with z_i > 0
where the upper bound of row i is active.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning.qp_patterns import matvec
from drake_locomotion.planning.qp_structure import QpStructure
from drake_locomotion.planning.sqp_acceptance import SqpAcceptance, _options
from drake_locomotion.planning.sqp_qp import SqpQpPath, predicted_start
from drake_locomotion.scenario import SqpOptions


@dataclass
class SqpOutput:
    z: np.ndarray
    success: bool
    status: str
    cost: float
    info: dict = field(default_factory=dict)
    # Final multipliers of the quadratic rows (QP convention), for a dual warm start.
    quad_multipliers: np.ndarray | None = None


class SqpSolver(SqpQpPath, SqpAcceptance):
    """SQP with exact (convexified) curvature on a QP path of fixed sparsity."""

    def __init__(self, prog: MathematicalProgram, like: QpStructure | None = None):
        """`like`: a structure of the same pattern to take indices from (`QpStructure`)."""
        self.prog = prog
        self.n = prog.num_vars()
        self.structure = QpStructure(prog, like=like)
        self.quad = self.structure.quad
        self._backends: dict = {}
        self._needs_refresh = False
        self._soft_bindings: list = []
        self._soft: tuple | None = None
        self._lifted_bindings: list = []
        self._lifted: tuple | None = None
        self._priced_bindings: list = []
        self._priced: tuple | None = None
        # PIQP's initial proximal weight (`qp_solvers._PiqpBackend`) on this program.
        self.delta_init = 1e-3
        # PIQP's KKT solver with the inequality rows condensed (`qp_solvers._PiqpBackend`).
        self.condensed_kkt = False

    # -- the iteration ------------------------------------------------------------------
    def solve(
        self,
        z0: np.ndarray,
        options: SqpOptions | dict | None = None,
        quad_multipliers: np.ndarray | None = None,
        first_stage: np.ndarray | None = None,
        qp_mode: str = "hard",
    ) -> SqpOutput:
        """Runs the SQP from z0 with `options` (scenario.SqpOptions or a dict of its
        fields), and optionally a warm start of the quadratic rows' multipliers (in
        `self.quad.bindings` order, QP convention; they set the first iteration's
        curvature). The output holds the final ones. `first_stage` (variable indices,
        real-time mode only) names the variables of the stage the caller applies: the
        rows and bounds that involve them must hold within real_time_tolerance, the
        others within real_time_horizon_tolerance. `qp_mode` (real-time mode with
        `elastic_start` only): the QP the iterations start from: hard, or the first QP
        with slacks (soft if there are soft rows, else elastic) after a solve whose last
        QP was an elastic one that relaxed rows (info["qp_mode"] of that solve). Once
        the elastic QP relaxed rows other than the soft ones, the next QPs start at the
        first QP with slacks instead of first proving the hard QP infeasible again;
        when that QP relaxes nothing, the hard QP is solved and its step taken (slacks
        that relax nothing do not make the step the hard QP's to the last digit, and
        where the hard QP's multipliers exceed the price they relax rows it holds: the
        run then differs from one that starts hard). The converged mode always starts
        hard."""
        opts = _options(options)
        S = self.structure
        stage = self._stage_mask(first_stage) if opts.real_time else None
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
        quad_rows = slice(S.m_lin, S.m_lin + m_quad)
        gen_rows = slice(S.m_lin + m_quad, S.m_lin + m_quad + S.m_gen)
        nu = np.zeros(S.m)  # row multipliers (QP convention)
        zb = None  # the last QP's bound multipliers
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
        soft = opts.elastic_weight > 0 and self._soft_columns() is not None
        # The QPs in the order they are tried; the iterations start at `start`.
        ladder = (
            ["hard"] + (["soft"] if soft else []) + (["elastic"] if opts.elastic_weight > 0 else [])
        )
        # Real-time mode only: in the converged mode (the long-term planner's) a start
        # at the elastic QP left a re-plan of step_transition at its iteration limit
        # (tests/test_planner.py, plan_remaining with an obstacle the MPC had seen).
        elastic_start = opts.real_time and opts.elastic_start
        start = qp_mode if qp_mode in ladder and elastic_start else "hard"
        bounds = (lb, ub)
        # The rows' values, Jacobian and gradients at z; after a step only the values
        # are computed (`QpStructure.values`, the same numbers), and the rest when
        # another iteration needs them. `viol`: the violation at z, once computed.
        evaluation = S.evaluate(z)
        g1 = None  # g at z after a step (`values`), which `evaluate` then reuses
        viol = None
        previous_elastic = False
        # `real_time_elastic_proximal`: ½ ρ ||z + d - z₀||² on the elastic QP (z₀: z0).
        prox = float(opts.real_time_elastic_proximal) if opts.real_time else 0.0
        z_start = z.copy()
        # `real_time_elastic_settled`: the last elastic step's (rows, slacks), while the
        # elastic steps follow each other.
        settle = float(opts.real_time_elastic_settled) if opts.real_time else 0.0
        carry = int(opts.real_time_elastic_carry) if opts.real_time else 0
        # `real_time_elastic_exit_step` and `real_time_elastic_predict` (real-time only).
        exit_as_regular = opts.real_time and opts.real_time_elastic_exit_step
        predict = float(opts.real_time_elastic_predict) if opts.real_time else 0.0
        last_elastic = None
        for it in range(1, max_it + 1):
            if evaluation is None:
                evaluation = S.evaluate(z, g1)
            g, jac, grads, G_gen = evaluation
            rhs_lo, rhs_hi = lb - g, ub - g
            jE, jI = S.jacobians(jac)
            bE = rhs_lo[eq]
            grad = matvec(S.P, z) + S.q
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
                    c += -2 * sigma * (S.JE.transposed() @ bE)
                if start != "hard":
                    break  # straight to the QP with slacks, below
                d, y, zi, zb, qp_status, used = self._qp(
                    opts,
                    data,
                    c,
                    jE,
                    bE,
                    jI,
                    rhs_lo[ineq],
                    rhs_hi[ineq],
                    xl,
                    xu,
                    "hard",
                )
                if used is not None and used != opts.qp_solver:
                    info["qp_retries"] += 1
                if d is not None:
                    break
                info["qp_fallbacks"] += 1
            elastic = False
            solved = "hard"
            # Linearized rows infeasible: the QP again with slacks on the soft rows, else
            # on every inequality row (ℓ1 at elastic_weight; equality rows stay hard).
            modes = ladder[max(ladder.index(start), 1) :]
            while d is None and modes:
                mode = modes.pop(0)
                qp_data, qp_c = data, c
                if prox > 0 and mode == "elastic":
                    qp_data = S.hessian_data(
                        attempt, nu[quad_rows], nu[gen_rows], grads, G_gen, sigma, delta + prox
                    )
                    qp_c = c + prox * (z - z_start)
                d, y, zi, zb, qp_status, used = self._qp(
                    opts, qp_data, qp_c, jE, bE, jI, rhs_lo[ineq], rhs_hi[ineq], xl, xu, mode
                )
                solved = mode
                # A QP started at its slacks (`qp_mode`) relaxed rows only if a slack did.
                elastic = d is not None and (
                    (mode == "elastic" and start == "hard") or self._last_relaxed.size > 0
                )
            exit_step = exit_as_regular and solved == "elastic"
            if d is not None and start != "hard" and self._last_relaxed.size == 0 and not exit_step:
                # A QP started at its slacks that relaxed nothing: the regular QP is
                # feasible (an exact penalty), and its step is the one taken, as from a
                # start at the regular QP (the slack QP's step differs from it by up to
                # 2e-4 on the MPC's ill-conditioned QPs, enough to flip a push run).
                # With `real_time_elastic_exit_step` the elastic QP's own step is the
                # regular step (it is not elastic: no slack relaxed a row).
                hard = self._qp(
                    opts, data, c, jE, bE, jI, rhs_lo[ineq], rhs_hi[ineq], xl, xu, "hard"
                )
                if hard[0] is not None:
                    d, y, zi, zb, qp_status, used = hard
                    solved, elastic = "hard", False
                else:  # as after a failed regular QP: an elastic QP's step is elastic
                    elastic = solved == "elastic"
            # Where the next QP starts: while the elastic QP relaxes rows that are not
            # soft rows (rows the regular and the soft QP cannot hold: proven by the
            # slacks, an exact penalty), at the first QP with slacks (the soft one, if
            # any), which is what the ladder from the regular QP would reach; else at
            # the regular QP again. Not after a soft QP that relaxed soft rows only: an
            # obstacle row crossed is mostly followed by feasible rows, and a start at
            # a QP with slacks then costs a second QP per iteration.
            relaxed = self._last_relaxed.size > 0
            if (
                d is not None
                and elastic_start
                and solved == "elastic"
                and relaxed
                and not self._relaxed_are_soft()
            ):
                start = ladder[1]
            elif d is not None:
                start = "hard"
                if predict > 0 and elastic_start and not relaxed:
                    # `real_time_elastic_predict`: a QP that relaxed nothing but prices
                    # a row near the ℓ1 price predicts the next QP infeasible.
                    start = predicted_start(start, ladder, zi, predict * opts.elastic_weight)
            settled = False
            if elastic:
                info["elastic_steps"] += 1
                info["relaxed_rows"] = self._last_relaxed.tolist()
                rho = max(rho, float(opts.elastic_weight))
            if settle > 0 and elastic and solved == "elastic":
                settled, last_elastic = self._settled_elastic(last_elastic, settle)
            elif not elastic:
                last_elastic = None
            if d is None:
                status = (
                    f"QP failed ({qp_status}): linearized rows infeasible or numerically unsolvable"
                )
                break
            nu_new = np.zeros(S.m)
            nu_new[eq] = y
            nu_new[ineq] = zi
            step_inf = float(np.max(np.abs(d))) if d.size else 0.0
            viol0 = S.violation(z, g, bounds) if viol is None else viol
            viol = viol0
            maxv0 = float(viol0.max()) if viol0.size else 0.0
            scale = 1.0 + float(np.max(np.abs(z)))
            small_step = step_inf <= opts.tolerance * scale
            feasible = maxv0 <= opts.feasibility_tolerance and not elastic
            if not opts.real_time or opts.verbose or (feasible and not small_step):
                # KKT residual at z with the QP's multipliers: stationarity of the
                # Lagrangian and complementarity of the inequality rows and bounds. A
                # real-time iteration evaluates it only where the convergence test reads
                # it (0.2 ms of a 4 ms MPC solve); else info["kkt_residual"] is NaN.
                kkt = S.kkt_residual(grad, y, zi, zb, g, lb, ub, z)
            else:
                kkt = np.nan
            if feasible and (small_step or kkt <= opts.kkt_tolerance):
                status, success = "converged", True
                nu = nu_new
                step_norm = step_inf
                break
            if settle > 0 and elastic and small_step and maxv0 > opts.feasibility_tolerance:
                # The elastic step vanished: z is the elastic problem's solution (its
                # least violation of the rows), judged as a real-time iterate.
                if self._real_time_acceptable(self._unpriced(viol0), stage, opts):
                    status, success = "real-time iterate", True
                    nu, step_norm = nu_new, step_inf
                    info["elastic_settled"] = "vanished"
                    break
            if elastic and small_step and maxv0 > opts.feasibility_tolerance:
                status = (
                    "locally infeasible: the elastic step vanished with rows violated by"
                    f" up to {maxv0:.2e}"
                )
                step_norm = step_inf
                break
            if not opts.real_time or opts.verbose:  # ρ is read by the line search only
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
            evaluation = None
            g1 = S.values(z)
            viol = viol1 = S.violation(z, g1, bounds)
            maxv1 = float(viol1.max(initial=0.0))
            if opts.verbose:
                print(
                    f"sqp {it:3d} f={S.cost(z):.6e} viol={maxv1:.2e} |d|={step_inf:.2e}"
                    f" kkt={kkt:.2e} alpha={alpha:.3g} rho={rho:.3g}"
                )
            # The first acceptable iterate ends the solve, without a QP at it: in
            # real-time mode every row within real_time_tolerance; else every row within
            # feasibility_tolerance and the KKT residual at the new iterate, with the
            # QP's multipliers, within kkt_tolerance. Never right after an elastic step
            # (tried for real-time iterates: two 3x lateral pushes of push_levels fell,
            # the iterate right after an elastic step was applied).
            # An iterate after a soft step (obstacle rows relaxed, and no other row) is
            # judged like any other when real_time_accept_soft: walking programs
            # have no soft rows, so the push runs above are untouched.
            soft_lifted = opts.real_time_soft_lifted_tolerance
            soft_step = opts.real_time_accept_soft or soft_lifted is not None
            soft_step = opts.real_time and soft_step and solved == "soft" and relaxed
            # A soft step whose slacks relaxed priced rows only (`set_priced_rows`).
            priced_step = opts.real_time and solved == "soft" and relaxed
            priced_step = priced_step and self._relaxed_are_priced()
            # The second of two elastic steps in a row: the rows are infeasible once
            # linearized at the relaxed iterate too.
            repeated = opts.real_time and opts.real_time_accept_repeated_elastic and elastic
            repeated, previous_elastic = repeated and previous_elastic, elastic
            # An elastic step that did not lower the largest violation by a tenth: the
            # rows stay infeasible once linearized at the new iterate.
            stalled = opts.real_time and opts.real_time_accept_stalled_elastic and elastic
            stalled = stalled and maxv1 > 0.9 * maxv0
            # With a proximal weight the elastic step's iterate is judged (the prox point
            # is unique: the next elastic steps would only approach it).
            proximal = prox > 0 and elastic and solved == "elastic"
            soft_step = soft_step and self._relaxed_are_soft()
            # `real_time_elastic_carry`: from the k-th elastic step on, an iterate whose
            # first stage holds is applied (the next period continues from it).
            if carry and elastic and info["elastic_steps"] >= carry:
                if self._first_stage_holds(self._unpriced(viol1), stage, opts):
                    status, success = "real-time elastic iterate", True
                    break
            if elastic and not soft_step and not repeated and not priced_step:
                if not stalled and not proximal and not settled:
                    continue
            if opts.real_time:
                judged = opts
                if soft_step and soft_lifted is not None:
                    judged = replace(opts, real_time_lifted_tolerance=float(soft_lifted))
                if self._real_time_acceptable(self._unpriced(viol1), stage, judged):
                    status, success = "real-time iterate", True
                    if settled:
                        info["elastic_settled"] = "settled"
                    break
            elif maxv1 <= opts.feasibility_tolerance:
                evaluation = S.evaluate(z)
                g1, jac1, *_ = evaluation
                S.jacobians(jac1)
                kkt1 = S.kkt_residual(S.P @ z + S.q, y, zi, zb, g1, lb, ub, z)
                if kkt1 <= opts.kkt_tolerance:
                    status, success = "converged", True
                    nu, kkt = nu_new, kkt1
                    break
        if viol is None:
            viol = S.violation(z, evaluation[0], bounds)
        maxv = float(viol.max()) if viol.size else 0.0
        eq_viol = viol[: S.m][S.eq_mask]
        ineq_viol = np.concatenate([viol[: S.m][~S.eq_mask], viol[S.m :]])
        if not success and status == "iteration limit":
            if opts.real_time and self._real_time_acceptable(self._unpriced(viol), stage, opts):
                status, success = "real-time iterate", True
            elif maxv <= opts.feasibility_tolerance:
                status = "iteration limit (feasible)"
        if stage is not None:
            info["first_stage_violation"] = float(viol[stage].max(initial=0.0))
        info.update(
            iterations=it,
            max_violation=maxv,
            max_equality_violation=float(eq_viol.max()) if eq_viol.size else 0.0,
            max_inequality_violation=float(ineq_viol.max()) if ineq_viol.size else 0.0,
            last_step=float(step_norm),
            kkt_residual=float(kkt),
            qp_mode=start,
        )
        # Every row's multiplier and the last QP's bound multipliers (QP convention), for
        # diagnosis (benchmarks/landing_sink_probe.py); references, not copies.
        self.last_multipliers = (nu, zb)
        return SqpOutput(
            z=z,
            success=success,
            status=status,
            cost=S.cost(z),
            info=info,
            quad_multipliers=nu[quad_rows].copy(),
        )
