"""Why a jump's MPC periods fail under full physics: runs a scenario as
benchmarks/jump_diagnosis.py does and prints, for every MPC period from `--from` on,
the clock (step/sample), whether it was applied, the lag t - τ of the vector field's
reference time, the measured CoM against the long-term plan's at t (x, lateral y, z),
the torso's roll and pitch, and for a failed period the constraint families its last
iterate violates (planning/check.py, largest first), then one summary line (failed
periods per leading family, the first failed and the first halted period). Any case of
benchmarks/multibody_scenarios.py runs (the walks too). A diagnosis tool: nothing is
asserted.

Example:
  python benchmarks/jump_failure_rows.py --scenario jump_slope --duration 5 --from 3
  python benchmarks/jump_failure_rows.py --scenario push_recovery_3x --duration 12 --from 9.5 \
      --scenario_text "{mpc: {soft_step_length: true}}"
"""

from __future__ import annotations

import numpy as np
from jump_diagnosis import diagnosis_case, diagnosis_parser, record_with_mpc_solve

from drake_locomotion.planning.check import check_plan
from drake_locomotion.planning.formulation import solution_vector_to_plan
from drake_locomotion.reactive import mpc as mpc_module
from drake_locomotion.systems import vector_field_system as vf_module

# Families reported as violated beyond this (each row's own units).
REPORT_ABOVE = 1e-4


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 5.0, gains=False)
    parser.add_argument("--from", dest="start", type=float, default=0.0)
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    rows, last = [], {}
    original, real_solve = mpc_module.Mpc.solve, mpc_module.solve

    def logged(form, config, **kwargs):
        result = real_solve(form, config, **kwargs)
        violations = check_plan(solution_vector_to_plan(form, result.z), form.spec)
        last["families"] = sorted(
            ((v, k) for k, v in violations.items() if v > REPORT_ABOVE), reverse=True
        )
        return result

    def wrapped(self, state, c0, v0, dv, tau, t=0.0, halt=False, solver=None):
        last.clear()
        new_state, sol = original(self, state, c0, v0, dv, tau, t=t, halt=halt, solver=solver)
        p = self.plan
        rows.append(
            dict(
                t=t,
                clock=f"{state.step}/{state.sample_in_step}",
                ok=sol.success,
                halt=halt,
                lag=t - float(tau),
                c=np.array(c0, dtype=float),
                v=np.array(v0, dtype=float),
                plan_c=p.sample(min(t, p.duration))[0],
                families=last.get("families", []),
                status=sol.status,
            )
        )
        return new_state, sol

    replans, real_replan = [], vf_module.VectorFieldSystem._replan

    def replan_logged(self, state, x, tau, t, *args):
        new = real_replan(self, state, x, tau, t, *args)
        ok = new.replans > state.replans
        replans.append(
            f"re-plan at {t:.2f} s from c {np.round(x[:3], 3).tolist()}"
            f" v {np.round(x[3:], 2).tolist()}: {'ok' if ok else 'failed'}"
        )
        return new

    mpc_module.solve = logged
    vf_module.VectorFieldSystem._replan = replan_logged
    try:
        log = record_with_mpc_solve(scenario, plan, args.duration, wrapped)
    finally:
        mpc_module.solve = real_solve
        vf_module.VectorFieldSystem._replan = real_replan
    print(log["fell"] or f"no fall in {args.duration} s")
    times, rpy = log["t"], np.degrees(log["rpy"])
    print("t | clock | ok | halt | lag | c - plan (x, y, z) | v | roll, pitch | families")
    for r in rows:
        if r["t"] < args.start:
            continue
        k = min(int(np.searchsorted(times, r["t"])), len(times) - 1)
        d = r["c"] - r["plan_c"]
        fam = "" if r["ok"] else ", ".join(f"{n} {v:.3g}" for v, n in r["families"][:4])
        print(
            f"{r['t']:.2f} | {r['clock']} | {int(r['ok'])} | {int(r['halt'])} | {r['lag']:+.2f} |"
            f" {d[0]:+.3f},{d[1]:+.3f},{d[2]:+.3f} |"
            f" {r['v'][0]:+.2f},{r['v'][1]:+.2f},{r['v'][2]:+.2f} |"
            f" {rpy[k, 0]:+.1f},{rpy[k, 1]:+.1f} | {fam or ('' if r['ok'] else r['status'][:60])}"
        )
    print("\n".join(replans) or "no re-plan")
    print(failure_summary(rows))
    if len(log["c"]):
        error = np.hypot(*(np.asarray(log["c"][-1])[:2] - scenario.task.target[:2]))
        print(f"CoM to the target at the end: {error:.3f} m")
    return 0


def failure_summary(rows) -> str:
    """One line: the failed periods, how many each family leads (largest violation),
    the first failed period and the first halted one (a halt with no failed period
    before it came from |ε| > d, the vector field's convergence space)."""
    failed = [r for r in rows if not r["ok"]]
    lead: dict = {}
    for r in failed:
        name = r["families"][0][1] if r["families"] else r["status"][:30]
        lead[name] = lead.get(name, 0) + 1
    first_fail = f"{failed[0]['t']:.2f} s" if failed else "none"
    halted = [r["t"] for r in rows if r["halt"]]
    first_halt = f"{halted[0]:.2f} s" if halted else "none"
    leads = ", ".join(f"{k} {v}" for k, v in sorted(lead.items(), key=lambda kv: -kv[1]))
    return (
        f"failed periods: {len(failed)} (leading family: {leads or '-'}); first failed"
        f" {first_fail}, first halted {first_halt}"
    )


if __name__ == "__main__":
    raise SystemExit(main())
