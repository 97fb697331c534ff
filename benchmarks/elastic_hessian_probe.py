"""The Hessian an elastic MPC period's QPs get against the elastic Lagrangian's (issue 9,
push_recovery_3x's tail): one point-mass closed loop with the defaults, stopped at the
`--solve`-th MPC solve (1-based; 97 is t = 4.80 s, the second elastic period after the
first push), which is solved again from its warm start:

1. `--iterations` SQP iterations with the MPC's options, one line per QP:
     model   dᵀ H d of the QP's Hessian H (the MPC's: `hessian: projected`)
     exact   dᵀ ∇²L d, L = f + Σ ν_i g_i with the multipliers H was built from
             (P + Σ ν_i Q_i: every row of the program is linear or quadratic)
     fd      the same by central differences of ∇L along d (step 1e-4)
     excess  model - exact - the augmentation, split by row family (the rows whose
             PSD projection adds it)
   then, at two iterates, the exact Hessian's eigenvalues on the null space of the
   equality rows' Jacobian and on that of the equality and active inequality rows and
   bounds (multiplier above 1e-6 and below the price: the relaxed rows left out).
2. The exact (indefinite) Hessian handed to the QP, its convexity check skipped:
   the step lengths.
3. `--long` iterations with the MPC's Hessian (the limit of main's elastic iterations),
   and the same solve with each quadratic row's PSD split taken in coordinates where
   the accelerations c̈ are scaled by 1/√t (`--splits`; t = 1 is main's): per iteration
   the first sample's acceleration's distance from that run's last iterate, and the
   last iterate's distance from the long run's.
4. From main's iterate after `--newton_from` QPs, Newton steps of the elastic problem
   itself: the last elastic QP's active set fixed, the exact Hessian, one KKT solve each
   (its reduced Hessian is positive definite there): the step lengths, c̈_0's distance
   from the long run's and the largest violation of the rows outside the active set.
5. The elastic QPs with a proximal term ½ ρ ||z + d - z₀||² on the variables past the
   first stage only (`--prox`): the step lengths and c̈_0's distance from the long run's.

  PYTHONPATH=$PWD python benchmarks/elastic_hessian_probe.py --solve 97
  PYTHONPATH=$PWD python benchmarks/elastic_hessian_probe.py --solve 98 --long 200 \\
      --splits 1,30,1000
"""

from __future__ import annotations

import argparse
import dataclasses
import traceback
from pathlib import Path

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from drake_locomotion.planning import sqp
from drake_locomotion.planning.formulation import solution_vector_to_plan
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.qp_solvers import BACKENDS, slack_columns
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]
ORIGINAL = sqp.SqpSolver.solve


class _Done(Exception):
    """Ends the closed loop once the probed solve is taken apart."""


def _recorded_solve(solver, call, K: int, hook=None):
    """The solve `call` again with max_iterations K; every QP's (data, d, y, z, zb,
    relaxed rows) and every iterate recorded. `hook(opts, data, ...)`: a replacement
    QP (returns `_qp`'s tuple) or None."""
    z0, opts, mult, stage, mode = call
    S, qps, iterates = solver.structure, [], []
    orig_qp, orig_values = solver._qp, S.values

    def qp(opts_, data, *rest):
        out = (hook and hook(opts_, data, *rest)) or orig_qp(opts_, data, *rest)
        if out[0] is not None:
            qps.append((data.copy(), *[np.array(v) for v in out[:4]], solver._last_relaxed.copy()))
        return out

    def values(z):
        iterates.append(np.array(z, dtype=float))
        return orig_values(z)

    solver._qp, S.values = qp, values
    try:
        out = ORIGINAL(solver, z0, dataclasses.replace(opts, max_iterations=K), mult, stage, mode)
    finally:
        del solver._qp, S.values
    return out, qps, iterates


def _exact_hessian(S, nu_quad: np.ndarray) -> np.ndarray:
    """P + Σ ν_i Q_i, dense."""
    H = np.asarray(S.P.todense(), dtype=float).copy()
    q = S.quad
    for i in range(q.m):
        ids = q.idx[i][q.mask[i]]
        H[np.ix_(ids, ids)] += nu_quad[i] * q.Q[i][: len(ids), : len(ids)]
    return H


def _full(S, data) -> np.ndarray:
    U = S.H.matrix(data).toarray()
    return U + U.T - np.diag(np.diag(U))


def _curvature(solver, call, K, families) -> None:
    S = solver.structure
    z0, opts, mult = call[:3]
    out, qps, iterates = _recorded_solve(solver, call, K)
    quad = slice(S.m_lin, S.m_lin + S.quad.m)
    qfam, eq_quad = families[quad], S.eq_mask[quad]
    w = float(opts.elastic_weight)
    print(f"1. {len(qps)} QPs ({out.status}); model / exact / fd / excess by family:")
    z, nu = np.array(z0, dtype=float), np.zeros(S.m)
    if mult is not None:
        nu[quad] = mult
    checked = {}
    for k, (data, d, y, zi, zb, relaxed) in enumerate(qps):
        g, jac, *_ = S.evaluate(z)
        jE, jI = S.jacobians(jac)
        model = float(d @ _full(S, data) @ d)
        exact = float(d @ _exact_hessian(S, nu[quad]) @ d)

        def grad_l(x, nu=nu):
            gx, jx, *_ = S.evaluate(x)
            jEx, jIx = S.jacobians(jx)
            return S.P @ x + S.q + jEx.T @ nu[S.eq_rows] + jIx.T @ nu[S.ineq_rows]

        fd = float(d @ (grad_l(z + 1e-4 * d) - grad_l(z - 1e-4 * d))) / 2e-4
        ds = d[S.quad.idx] * S.quad.mask
        forms = [
            np.einsum("mi,mij,mj->m", ds, M, ds) for M in (S.quad.Q, S.quad.Q_plus, S.quad.Q_minus)
        ]
        nq = nu[quad]
        psd = np.where(nq > 0, nq * forms[1], -nq * forms[2])
        excess = np.where(eq_quad & (opts.hessian == "augmented"), 0.0, psd - nq * forms[0])
        by = {f: float(excess[qfam == f].sum()) for f in sorted(set(qfam))}
        fam = ", ".join(f"{f} {v:.2e}" for f, v in by.items() if abs(v) > 1e-12)
        print(
            f"  {k + 1:2d} |d|={np.abs(d).max():.2e} model={model:.3e} exact={exact:.3e}"
            f" fd={fd:.3e} ratio={model / exact if exact else np.nan:.1f} excess: {fam}"
            f" |nu_quad|max={np.abs(nq).max():.0f} relaxed={sorted(set(families[relaxed]))}"
        )
        nu = np.zeros(S.m)
        nu[S.eq_rows], nu[S.ineq_rows] = y, zi
        if k + 1 in (len(qps) // 2, len(qps)):
            checked[k + 1] = (nu.copy(), zi, zb, jE, jI)
        z = z + d
    for k, (nuk, zi, zb, jE, jI) in checked.items():
        H = _exact_hessian(S, nuk[quad])
        active = (np.abs(zi) > 1e-6) & (np.abs(zi) < 0.99 * w)
        bounds = np.eye(S.n)[np.abs(zb) > 1e-6]
        for label, J in (
            ("equality rows", jE.toarray()),
            ("equality + active rows", np.vstack([jE.toarray(), jI.toarray()[active], bounds])),
        ):
            Z = sla.null_space(J)
            ev = np.linalg.eigvalsh(Z.T @ H @ Z) if Z.shape[1] else np.zeros(1)
            print(
                f"  QP {k}'s multipliers, null space of the {label} ({Z.shape[1]} dims):"
                f" eigenvalues {ev[0]:.2e} .. {ev[-1]:.2e}, {int(np.sum(ev < 0))} negative"
            )


def _exact_steps(solver, call, K) -> None:
    S = solver.structure
    opts = dataclasses.replace(call[1], hessian="augmented")
    S.is_positive_definite = lambda data: True
    try:
        out, qps, _ = _recorded_solve(solver, (call[0], opts, *call[2:]), K)
    finally:
        del S.is_positive_definite
    steps = " ".join(f"{np.abs(q[1]).max():.1e}" for q in qps)
    print(f"2. exact Hessian, no convexity check: {out.status}; |d| per QP: {steps}")


def _split_runs(solver, call, form, K, long, splits) -> None:
    S, q = solver.structure, solver.structure.quad
    names = [v.get_name().split("(")[0] for v in form.prog.decision_variables()]
    accel = np.array([n == "a" for n in names])
    saved = (q.Q_plus.copy(), q.Q_minus.copy())
    runs = [("long", 1.0, long)] + [(f"t={t:g}", t, K) for t in splits]
    reference = None
    for label, t, iterations in runs:
        # x̃ = s x: xᵀ Q x = x̃ᵀ Q̃ x̃ with Q̃ = Q / (s_i s_j); Q^± = Q̃^± (s_i s_j).
        s = np.where(q.mask, np.where(accel, 1 / np.sqrt(t), 1.0)[q.idx], 1.0)
        outer = s[:, :, None] * s[:, None, :]
        vals, V = np.linalg.eigh(q.Q / outer)
        q.Q_plus[:] = np.einsum("mij,mj,mkj->mik", V, np.maximum(vals, 0), V) * outer
        q.Q_minus[:] = np.einsum("mij,mj,mkj->mik", V, np.maximum(-vals, 0), V) * outer
        q._entries = q._nonzeros = None
        S.__dict__.pop("_projected", None)
        try:
            out, qps, iterates = _recorded_solve(solver, call, iterations)
        finally:
            q.Q_plus[:], q.Q_minus[:] = saved
            q._entries = q._nonzeros = None
            S.__dict__.pop("_projected", None)
        acc = np.array([solution_vector_to_plan(form, z, {}).com_acceleration[0] for z in iterates])
        last = acc[-1]
        if reference is None:
            reference = (out.z, last)
            tail = " ".join(f"{np.abs(x[1]).max():.1e}" for x in qps[-3:])
            print(
                f"3. {iterations} iterations, t = 1: {out.status}, c̈_0 {np.round(last, 6)},"
                f" slack {out.info['max_violation']:.3e}, last steps {tail}"
            )
            continue
        err = " ".join(f"{np.abs(a - last).max():.1e}" for a in acc[:12])
        print(
            f"   {label}: c̈_0 {np.round(last, 6)} ({np.abs(last - reference[1]).max():.1e} from"
            f" the long run's), |z - long run's|∞ {np.abs(out.z - reference[0]).max():.2e};"
            f" per iterate |c̈_0 - last|: {err}"
        )


def _newton_steps(solver, call, form, K: int, long: int) -> None:
    """From main's iterate after K QPs, 4 Newton steps of the elastic problem with the
    last elastic QP's active set fixed (its rows held at the side their multiplier
    names, the relaxed rows priced at ±w, the exact Hessian): one KKT solve each."""
    S = solver.structure
    w = float(call[1].elastic_weight)
    accel = lambda z: solution_vector_to_plan(form, z, {}).com_acceleration[0]  # noqa: E731
    reference = accel(_recorded_solve(solver, call, long)[0].z)
    out, qps, _ = _recorded_solve(solver, call, K)
    _data, _d, y, zi, zb, _relaxed = qps[-1]
    z, (lb, ub), eq, ineq = out.z, S._row_bounds(), S.eq_rows, S.ineq_rows
    active, relaxed = (np.abs(zi) > 1e-6) & (np.abs(zi) < 0.99 * w), np.abs(zi) >= 0.99 * w
    bound = np.abs(zb) > 1e-6
    nu = np.zeros(S.m)
    nu[eq], nu[ineq] = y, zi
    err = np.abs(accel(z) - reference).max()
    print(f"4. from main's iterate after {K} QPs (c̈_0 {err:.1e} from the {long}th):")
    for it in range(4):
        g, jac, *_ = S.evaluate(z)
        jE, jI = (M.toarray() for M in S.jacobians(jac))
        side = np.where(zi[active] > 0, ub[ineq][active], lb[ineq][active])
        xb = np.where(zb[bound] > 0, S.xu[bound], S.xl[bound])
        A = np.vstack([jE, jI[active], np.eye(S.n)[bound]])
        r = np.concatenate([lb[eq] - g[eq], side - g[ineq][active], xb - z[bound]])
        c = S.P @ z + S.q + jI[relaxed].T @ zi[relaxed]
        H = _exact_hessian(S, nu[S.m_lin : S.m_lin + S.quad.m])
        K_ = np.block([[H, A.T], [A, -1e-10 * np.eye(A.shape[0])]])
        step = np.linalg.lstsq(K_, np.concatenate([-c, r]), rcond=None)[0]
        z = z + step[: S.n]
        nu = np.zeros(S.m)
        nu[eq] = step[S.n : S.n + len(eq)]
        nu[ineq[active]] = step[S.n + len(eq) : S.n + len(eq) + int(active.sum())]
        nu[ineq[relaxed]] = zi[relaxed]
        v = S.violation(z)[: S.m][ineq]
        print(
            f"   step {it + 1}: |d| {np.abs(step[: S.n]).max():.2e}, c̈_0"
            f" {np.abs(accel(z) - reference).max():.1e} from the {long}th, rows outside the"
            f" active set violated by {v[~(active | relaxed)].max(initial=0):.2e}"
        )


def _tail_proximal(solver, call, form, long: int, rhos) -> None:
    """The elastic QPs with ½ ρ ||z + d - z₀||² on the variables past the first stage
    (z₀ the warm start; Clarabel on the same arrays), 20 iterations per ρ."""
    S, (z0, _opts, _mult, stage, _mode) = solver.structure, call
    accel = lambda z: solution_vector_to_plan(form, z, {}).com_acceleration[0]  # noqa: E731
    reference = accel(_recorded_solve(solver, call, long)[0].z)
    tail = np.ones(S.n)
    tail[np.asarray(stage, dtype=np.int64)] = 0.0
    print(f"5. a proximal term on the variables past the first stage (against the {long}th):")
    for rho in rhos:
        at = {"z": np.array(z0, dtype=float)}
        values = S.values

        def record(z, values=values, at=at):
            at["z"] = np.array(z, dtype=float)
            return values(z)

        def hook(o, data, c, JE, bE, JI, hl, hu, xl, xu, mode, rho=rho, at=at):
            if mode != "elastic":
                return None
            P = sp.triu(S.H.matrix(data) + sp.diags(rho * tail), format="csc")
            backend = BACKENDS["clarabel"](S, float(o.qp_tolerance), slack_columns(len(hl)))
            w = float(o.elastic_weight)
            out = backend.solve(P, c + rho * tail * (at["z"] - z0), JE, bE, JI, hl, hu, xl, xu, w)
            if out[0] is None:
                return None
            solver._last_relaxed = solver._relaxed_rows(backend)
            return (*out, "clarabel")

        S.values = record
        try:
            out, qps, iterates = _recorded_solve(solver, call, 20, hook)
        finally:
            S.__dict__.pop("values", None)
        steps = " ".join(f"{np.abs(q[1]).max():.0e}" for q in qps)
        errors = " ".join(f"{np.abs(accel(z) - reference).max():.0e}" for z in iterates[:12])
        print(
            f"   rho={rho:g}: slack {out.info['max_violation']:.3e}, |d| per QP {steps};"
            f" |c̈_0 - the {long}th's| per iterate {errors}"
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="push_recovery_3x")
    parser.add_argument("--solve", type=int, default=97)
    parser.add_argument("--iterations", type=int, default=12)
    parser.add_argument("--long", type=int, default=1000)
    parser.add_argument("--splits", default="1,30,1000")
    parser.add_argument("--newton_from", type=int, default=4, help="QPs before section 4")
    parser.add_argument("--prox", default="0.1,1,10", help="section 5's weights ρ")
    args = parser.parse_args(argv)
    import elastic_sqp_probe as labels  # the row families, as that probe names them

    scenario = load_scenario(ROOT / "scenarios" / f"{args.scenario}.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    count = {"n": 0}

    def solve(self, z0, options=None, multipliers=None, first_stage=None, qp_mode="hard"):
        count["n"] += 1
        if count["n"] == args.solve:
            mult = None if multipliers is None else np.array(multipliers, dtype=float)
            call = (np.array(z0, dtype=float), sqp._options(options), mult, first_stage, qp_mode)
            form = next(f for f in mpc._cache.values() if f.sqp_solver() is self)
            print(
                f"{args.scenario}, solve {args.solve} (qp_mode {qp_mode}), n = {self.structure.n}"
            )
            try:
                _curvature(self, call, args.iterations, labels._row_families(mpc, form))
                _exact_steps(self, call, args.iterations)
                splits = [float(t) for t in args.splits.split(",")]
                _split_runs(self, call, form, 2 * args.iterations, args.long, splits)
                _newton_steps(self, call, form, args.newton_from, args.long)
                rhos = [float(r) for r in args.prox.split(",")] if args.prox else []
                _tail_proximal(self, call, form, args.long, rhos)
            except Exception:  # the MPC would count it as a failed solve and go on
                traceback.print_exc()
            raise _Done
        return ORIGINAL(self, z0, options, multipliers, first_stage, qp_mode)

    sqp.SqpSolver.solve = solve
    try:
        run(scenario, plan, mpc=mpc, progress=False)
    except _Done:
        pass
    finally:
        sqp.SqpSolver.solve = ORIGINAL
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
