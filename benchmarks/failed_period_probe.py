"""Why a shifted push's MPC periods fail: one multibody run of push_recovery at `--scale`
times the paper's pushes moved `--offset` [s] (benchmarks/push_shift_bench.py's
scenario, `--scenario_text` merged), ended at `--duration` [s]. Per MPC period from
`--from` on it prints the time, whether it was applied, the halt, the measured CoM
velocity and height, the applied c̈ and the status; and per solve that failed or
stopped at its iteration limit after elastic steps, the SQP's figures: iterations,
elastic steps, the QP mode it started at, how many rows the last QP's slacks relaxed,
the largest violation of every row and of the applied (first) stage's rows, the
violated families of planning/check.py (largest first) and, of the SQP's own rows with
Eq. 10's left out, the largest violated rows by family (what keeps the iterate from
the real-time test once Eq. 10 is excused). Then the run's summary. A diagnosis tool:
nothing is asserted.

Example (round 17, helper fallback):
  python benchmarks/failed_period_probe.py --scale 3 --offset -0.1 --duration 5.4 --from 4.75
  python benchmarks/failed_period_probe.py --scale 3 --offset -0.075 --duration 5.1 \
      --scenario_text "{mpc: {accept_elastic_step_length: true}}"
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
from push_shift_bench import shifted_scenario

from drake_locomotion.planning.check import check_plan
from drake_locomotion.planning.formulation import solution_vector_to_plan
from drake_locomotion.reactive import mpc as mpc_module
from drake_locomotion.reactive.qp_writer import _flatten
from drake_locomotion.simulation import run

REPORT_ABOVE = 1e-4  # rows and families violated beyond this are named [row units]


def _row_families(form, S) -> dict:
    """Structure row -> the family of the binding it belongs to."""
    names = {}
    for family, bindings in form.bindings.items():
        items = bindings if isinstance(bindings, (list, tuple)) else [bindings]
        for b in _flatten(items):
            try:
                rows = S.rows_of(b)
            except (AttributeError, TypeError, ValueError):
                continue
            if rows is None:
                continue
            for r in rows:
                names[int(r)] = family
    return names


def _sqp_line(form, result) -> str:
    info = result.info
    stage = info.get("first_stage_violation", np.nan)
    S = form.sqp_solver().structure
    viol = S.violation(result.z).copy()
    plan = solution_vector_to_plan(form, result.z)
    families = sorted(
        ((v, k) for k, v in check_plan(plan, form.spec).items() if v > REPORT_ABOVE), reverse=True
    )
    eq10 = form.bindings.get("step_length_eq10") or []
    if eq10:
        viol[np.concatenate([S.rows_of(b) for b in eq10])] = 0.0
    names = _row_families(form, S)
    worst = {}
    for i in np.argsort(-viol)[:40]:
        if viol[i] <= REPORT_ABOVE:
            break
        name = names.get(int(i), "bound" if i >= S.m else "row")
        worst[name] = max(worst.get(name, 0.0), float(viol[i]))
    return (
        f"    sqp {result.status[:40]!r}: {info.get('iterations')} it, "
        f"{info.get('elastic_steps')} elastic, start {info.get('qp_mode')}, "
        f"{len(info.get('relaxed_rows', []))} rows relaxed, max viol "
        f"{info.get('max_violation', np.nan):.3g}, stage {stage:.2g}"
        f"\n      families {[(k, round(v, 4)) for v, k in families[:4]]}"
        f"\n      without Eq. 10 {[(k, round(v, 4)) for k, v in worst.items()][:4]}"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scale", type=float, default=3.0)
    parser.add_argument("--offset", type=float, default=-0.1)
    parser.add_argument("--duration", type=float, default=5.4)
    parser.add_argument("--from", dest="start", type=float, default=4.75)
    parser.add_argument("--scenario_text", default="{}")
    args = parser.parse_args(argv)
    scenario, plan = shifted_scenario(args.scale, args.offset, args.scenario_text)
    sim = dataclasses.replace(scenario.simulation, time_limit=args.duration)
    scenario = dataclasses.replace(scenario, simulation=sim)
    real_solve, real_mpc_solve = mpc_module.solve, mpc_module.Mpc.solve
    pending = []

    def logged_solve(form, config, **kwargs):
        result = real_solve(form, config, **kwargs)
        elastic = result.info.get("elastic_steps", 0) > 0
        if not result.success or (elastic and result.status.startswith("iteration limit")):
            pending.append(_sqp_line(form, result))
        return result

    def logged_mpc(self, state, c0, v0, dv, tau, t=0.0, halt=False, solver=None):
        pending.clear()
        out = real_mpc_solve(self, state, c0, v0, dv, tau, t=t, halt=halt, solver=solver)
        sol = out[1]
        if t >= args.start:
            print(
                f"t {t:6.3f} {'applied' if sol.success else 'FAILED '} halt {int(halt)} "
                f"v {np.round(v0, 2)} c_z {c0[2]:.3f} c̈ {np.round(sol.acceleration, 2)} "
                f"{sol.status[:48]!r}"
            )
            for line in pending:
                print(line)
        return out

    mpc_module.solve, mpc_module.Mpc.solve = logged_solve, logged_mpc
    try:
        result = run(scenario, plan, progress=False)
    finally:
        mpc_module.solve, mpc_module.Mpc.solve = real_solve, real_mpc_solve
    print(result.termination, result.summary())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
