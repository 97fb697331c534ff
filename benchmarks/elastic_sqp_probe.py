"""What each QP of an elastic MPC period changes (issue 9, push_recovery_3x's elastic
periods): one point-mass closed loop, and for every solve that took at least
`--min_elastic` elastic steps, the same solve again from the same warm start (after the
run's own solve, whose output is applied: the run is the defaults') with up to
`--iterations` SQP iterations, printed one line per iteration:

  it  QP mode (R regular, E elastic with slacks on every inequality row, S soft)
  |d|        the step's infinity norm, and the variable family that moves most
  dacc       how far the first sample's acceleration moved [m/s²]
  slack      the slacks' sum and their families (step_length_eq10 ...)
  stage      the largest violation of the first stage's rows at the new iterate
  lifted     the largest violation of the moment rows past the first stage
  other      the largest violation of every other row past the first stage
  hard-ch    how far the inequality rows' values moved from the last iterate (the
             relaxed ones left out)
  kkt        the elastic problem's KKT residual at the new iterate with the QP's
             multipliers, over 1 + |∇f|∞: stationarity / complementarity (a satisfied
             row's multiplier times its gap; a violated row's (w - |z_i|) times its
             violation)
  merit      f + w Σ viol (w = elastic_weight), the elastic problem's ℓ1 merit
  |z|        the largest inequality multiplier of the QP (w where a row is relaxed)
  ok         whether the real-time test accepts the iterate

Then the run's solves, failed periods and whether it reached its target (the defaults'
run, unchanged by the probe).

  PYTHONPATH=$PWD python benchmarks/elastic_sqp_probe.py --scenario push_recovery_3x
  PYTHONPATH=$PWD python benchmarks/elastic_sqp_probe.py --scenario push_recovery_3x \\
      --iterations 12 --limit 3 --scenario_text '{mpc: {solver: {sqp: {...}}}}'
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from drake_locomotion.planning import sqp
from drake_locomotion.planning.formulation import solution_vector_to_plan
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive import mpc as mpc_module
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]


def _row_families(mpc: Mpc, form) -> np.ndarray:
    """Per structure row of `form`'s SQP: its family (formulation bindings' key)."""
    S = form.sqp_solver().structure
    family_of = {}
    for family, bindings in form.bindings.items():
        for b in mpc_module._flatten(bindings):
            family_of[id(b.evaluator())] = family
    names = ["?"] * S.m
    for sl, b in zip(S._lin_slices, S.linear):
        names[sl] = [family_of.get(id(b.evaluator()), "linear")] * (sl.stop - sl.start)
    for i, b in enumerate(S.quad.bindings):
        names[S.m_lin + i] = family_of.get(id(b.evaluator()), "quad")
    for i in range(S.m_lin + S.quad.m, S.m):
        names[i] = "generic/box-eq"
    return np.array(names)


def _variable_families(form) -> np.ndarray:
    return np.array([v.get_name().split("(")[0] for v in form.prog.decision_variables()])


def probe_solve(original, solver, form, labels, call, K: int):
    """The solve `call` = (z0, options, multipliers, first_stage, qp_mode) of `solver`
    again with max_iterations K (`original`: SqpSolver.solve), every iterate recorded;
    `labels`: (row families, variable families). Returns (output, lines)."""
    families, var_fam = labels
    z0, opts, multipliers, first_stage, qp_mode = call
    S = solver.structure
    calls, iterates = [], []
    orig_qp, orig_values = solver._qp, S.values

    def qp(opts_, data, c, JE, bE, JI, hl, hu, xl, xu, mode):
        out = orig_qp(opts_, data, c, JE, bE, JI, hl, hu, xl, xu, mode)
        calls.append(
            {
                "mode": mode,
                "d": None if out[0] is None else out[0].copy(),
                "y": out[1],
                "z": out[2],
                "zb": out[3],
                "relaxed": solver._last_relaxed.copy(),
            }
        )
        return out

    def values(z):
        iterates.append(np.array(z, dtype=float))
        return orig_values(z)

    solver._qp = qp
    S.values = values
    opts_k = dataclasses.replace(opts, max_iterations=K)
    try:
        out = original(solver, z0, opts_k, multipliers, first_stage, qp_mode)
    finally:
        del solver._qp
        del S.values
    stage = solver._stage_mask(first_stage)
    tol = solver._horizon_tolerances(opts)
    lifted = np.zeros(S.m + S.n, dtype=bool)
    for b in solver._lifted_bindings:
        lifted[S.rows_of(b)] = True
    lb, ub = S._row_bounds()
    w = float(opts.elastic_weight)
    lines = []
    z_prev = np.array(z0, dtype=float)
    acc_prev = solution_vector_to_plan(form, z_prev, {}).com_acceleration[0]
    g_prev = S.values(z_prev)
    taken = [c for c in calls if c["d"] is not None]
    # The step of iteration k: the QP whose d takes z_{k-1} to z_k.
    for k, zk in enumerate(iterates):
        step = zk - z_prev
        qp_k = next((c for c in taken if np.allclose(c["d"], step, atol=1e-12, rtol=0)), None)
        g, jac, *_ = S.evaluate(zk)
        viol = S.violation(zk, g)
        relaxed = qp_k["relaxed"] if qp_k is not None else np.zeros(0, dtype=np.int64)
        mode = "?" if qp_k is None else {"hard": "R", "elastic": "E", "soft": "S"}[qp_k["mode"]]
        hard_rows = np.ones(S.m, dtype=bool)
        hard_rows[relaxed] = False
        hard_change = float(np.max(np.abs(g - g_prev)[hard_rows & ~S.eq_mask], initial=0.0))
        slack_sum = float(viol[relaxed].sum()) if relaxed.size else 0.0
        fams = sorted(set(families[relaxed])) if relaxed.size else []
        big = int(np.argmax(np.abs(step)))
        acc = solution_vector_to_plan(form, zk, {}).com_acceleration[0]
        past = ~stage
        other = past & ~lifted
        kkt = (np.nan, np.nan)
        if qp_k is not None:
            S.jacobians(jac)
            grad = S.P @ zk + S.q
            y, zi, zb = qp_k["y"], qp_k["z"], qp_k["zb"]
            stat = grad + S.JE.transposed() @ y + S.JI.transposed() @ zi + zb
            scale = 1.0 + float(np.max(np.abs(grad)))
            gi = g[S.ineq_rows]
            gap_hi = np.clip(ub[S.ineq_rows] - gi, 0.0, 1e6)
            gap_lo = np.clip(gi - lb[S.ineq_rows], 0.0, 1e6)
            comp = np.maximum(zi, 0) * gap_hi + np.maximum(-zi, 0) * gap_lo
            # A violated row's multiplier is at the price: (w - |z_i|) viol_i = 0.
            price = np.maximum(w - np.abs(zi), 0.0) * viol[S.ineq_rows]
            kkt = (
                float(np.max(np.abs(stat))) / scale,
                float(max(comp.max(initial=0), price.max(initial=0))) / scale,
            )
        merit = S.cost(zk) + w * float(viol.sum())
        ok = solver._real_time_acceptable(solver._unpriced(viol), stage, opts)
        ltol = tol if isinstance(tol, float) else tol[past & lifted].max(initial=0)
        lines.append(
            f"    {k + 1:2d} {mode} |d|={np.max(np.abs(step)):.2e} ({var_fam[big]})"
            f" dacc={np.max(np.abs(acc - acc_prev)):.2e}"
            f" slack={slack_sum:.2e} {','.join(fams)}"
            f" stage={viol[stage].max(initial=0):.1e}"
            f" lifted={viol[past & lifted].max(initial=0):.2e}/{ltol:.2f}"
            f" other={viol[other].max(initial=0):.2e}"
            f" hard-ch={hard_change:.1e}"
            f" kkt={kkt[0]:.1e}/{kkt[1]:.1e} merit={merit:.6e}"
            f" |z|={np.max(np.abs(qp_k['z'])) if qp_k is not None else 0:.1e}"
            f" ok={ok}"
        )
        z_prev, acc_prev, g_prev = zk, acc, g
    return out, lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="push_recovery_3x")
    parser.add_argument("--scenario_text", default=None)
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--min_elastic", type=int, default=3)
    parser.add_argument("--limit", type=int, default=20, help="periods probed at most")
    args = parser.parse_args(argv)
    scenario = load_scenario(
        ROOT / "scenarios" / f"{args.scenario}.yaml", scenario_text=args.scenario_text
    )
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    original = sqp.SqpSolver.solve
    done = {"n": 0, "solves": 0}
    cache: dict = {}

    def solve(self, z0, options=None, multipliers=None, first_stage=None, qp_mode="hard"):
        z0c = np.array(z0, dtype=float)
        mc = None if multipliers is None else np.array(multipliers, dtype=float)
        out = original(self, z0, options, multipliers, first_stage, qp_mode)
        done["solves"] += 1
        opts = sqp._options(options)
        if (
            opts.real_time
            and out.info.get("elastic_steps", 0) >= args.min_elastic
            and done["n"] < args.limit
        ):
            done["n"] += 1
            form = next(f for f in mpc._cache.values() if f.sqp_solver() is self)
            key = id(self.structure)
            if key not in cache:
                cache[key] = (_row_families(mpc, form), _variable_families(form))
            fams, var_fam = cache[key]
            print(
                f"solve {done['solves']} (t = {done.get('t', float('nan')):.2f} s):"
                f" {out.info['iterations']} iterations, {out.info['elastic_steps']} elastic,"
                f" qp_mode {qp_mode}, projected {out.info.get('projected_hessians')}, {out.status}"
            )
            call = (z0c, opts, mc, first_stage, qp_mode)
            _out, lines = probe_solve(original, self, form, (fams, var_fam), call, args.iterations)
            print("\n".join(lines))
            applied = solution_vector_to_plan(form, out.z, {}).com_acceleration[0]
            print(f"    applied acceleration {np.array2string(applied, precision=4)}")
        return out

    inner = mpc.solve

    def timed(*a, **kw):
        done["t"] = float(kw.get("t", np.nan))
        return inner(*a, **kw)

    mpc.solve = timed
    sqp.SqpSolver.solve = solve
    try:
        result = run(scenario, plan, mpc=mpc, progress=False)
    finally:
        sqp.SqpSolver.solve = original
    print(
        f"{args.scenario}: {len(result.solve_times)} solves, {result.mpc_failures} failed,"
        f" reached {bool(result.success)}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
