"""What refuses the real-time iterate right after a soft QP (issue 9): over one
point-mass closed loop with `real_time_accept_soft` on, every iterate the acceptance test
(`SqpSolver._real_time_acceptable`) judges right after a soft step (the obstacle rows,
Eq. 16-17, relaxed by the soft QP's slacks; `--scenario_text` may name
`real_time_soft_lifted_tolerance` instead), with the rows past their tolerance by
family (`Mpc._quad_row_keys`; the linear rows and bounds by kind), in the first stage or
past it, against which tolerance, and how many of them the soft QP's slacks relaxed.

  PYTHONPATH=$PWD python benchmarks/mpc_soft_iterates.py --scenario obstacle_dead_ahead

prints, per soft-step iterate: the time, whether it was accepted, the rows the soft QP
relaxed (in the first stage or not), the largest violations, and per refusing family
the stage (first / past), the largest violation and its tolerance; then the count
accepted / refused.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import drake_locomotion.planning.sqp as sqp
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]
SOFT = "{mpc: {solver: {sqp: {real_time_accept_soft: true}}}}"


def row_families(mpc: Mpc, solver):
    """Per row of `solver`'s structure (then per bound): its family name and CoM knot
    (-1 where none), and the program `solver` belongs to."""
    S = solver.structure
    form = next(f for f in mpc._cache.values() if f.sqp_solver() is solver)
    keys = mpc._quad_row_keys(form)
    names = ["linear"] * S.m_lin + [f for f, _k, _r in keys]
    knots = [-1] * S.m_lin + [(-1 if k is None else k) for _f, k, _r in keys]
    extra = S.m_gen + len(S.box_eq_ids)
    names += ["generic"] * S.m_gen + ["box equality"] * len(S.box_eq_ids) + ["bound"] * S.n
    knots += [-1] * (extra + S.n)
    return np.array(names), np.array(knots), form


def run_patched(scenario, plan, mpc: Mpc, acceptable, solve) -> None:
    """One closed-loop run with `SqpSolver._real_time_acceptable` and `Mpc.solve`
    replaced by `acceptable` and `solve`, both restored after it."""
    original, inner = sqp.SqpSolver._real_time_acceptable, Mpc.solve
    sqp.SqpSolver._real_time_acceptable, Mpc.solve = acceptable, solve
    try:
        run(scenario, plan, mpc=mpc, progress=False)
    finally:
        sqp.SqpSolver._real_time_acceptable, Mpc.solve = original, inner


def soft_iterates(scenario_file: str, text: str) -> list[dict]:
    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    original = sqp.SqpSolver._real_time_acceptable
    records: list[dict] = []

    def acceptable(self, viol, stage, opts):
        ok = original(self, viol, stage, opts)
        if stage is None or self._last_relaxed.size == 0:
            return ok
        names, _knots, _form = row_families(mpc, self)
        tol = self._horizon_tolerances(opts)
        tol = np.full(viol.shape, tol) if isinstance(tol, float) else tol
        bad_stage = stage & (viol > opts.real_time_tolerance)
        bad_horizon = ~stage & (viol > tol)
        relaxed = np.zeros(viol.shape, dtype=bool)
        relaxed[self._last_relaxed] = True
        rows = []
        stage_tol = opts.real_time_tolerance
        for where, bad, t in (("first", bad_stage, stage_tol), ("past", bad_horizon, None)):
            for f in sorted(set(names[bad])):
                sel = bad & (names == f)
                rows.append(
                    (
                        f,
                        where,
                        float(viol[sel].max()),
                        t if t else float(tol[sel].max()),
                        int(sel.sum()),
                        int((sel & relaxed).sum()),
                    )
                )
        soft_stage = stage & relaxed
        records.append(
            {
                "t": mpc_time[0],
                "ok": ok,
                "relaxed": int(self._last_relaxed.size),
                "relaxed_in_stage": int(soft_stage.sum()),
                "stage_max": float(viol[stage].max(initial=0.0)),
                "past_max": float(viol[~stage].max(initial=0.0)),
                "rows": rows,
            }
        )
        return ok

    mpc_time = [0.0]
    solve = Mpc.solve

    def timed(self, *args, **kwargs):
        mpc_time[0] = kwargs.get("t", args[5] if len(args) > 5 else 0.0)
        return solve(self, *args, **kwargs)

    run_patched(scenario, plan, mpc, acceptable, timed)
    return records


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="obstacle_dead_ahead", help="scenario file stem")
    parser.add_argument("--scenario_text", default=SOFT, help="scenario override (YAML)")
    args = parser.parse_args(argv)
    records = soft_iterates(args.scenario, args.scenario_text)
    for r in records:
        print(
            f"t={r['t']:.3f} {'accepted' if r['ok'] else 'refused '} relaxed rows"
            f" {r['relaxed']} ({r['relaxed_in_stage']} in the first stage); max violation"
            f" first stage {r['stage_max']:.3g}, past it {r['past_max']:.3g}"
        )
        for f, where, v, t, n, nrel in r["rows"]:
            print(
                f"    {f:28s} {where:5s} stage: {n} rows ({nrel} relaxed),"
                f" largest {v:.3g} > tol {t:g}"
            )
    n_ok = sum(r["ok"] for r in records)
    n_no = len(records) - n_ok
    print(f"{len(records)} soft-step iterates judged: {n_ok} accepted, {n_no} refused")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
