"""The MPC's warm-start footholds per period under full physics (issue 12): runs a
scenario as benchmarks/jump_diagnosis.py does and prints, for every MPC period from
`--from` on, the solve's status, SQP iterations, largest violation and elastic QPs, the
clock (step/sample), the long-term step of the horizon's first step, the horizon's
(stance, aerial) samples per step, the reference time τ, the measured CoM state, the
first stance's relaxed Eq. (8)/(9) bounds, the guessed footholds (after
`step_guess.step_spec_guess`), the long-term plan's footholds of the same steps and the
applied horizon's footholds. A diagnosis tool: nothing is asserted.

  PYTHONPATH=$PWD python benchmarks/horizon_guess_probe.py --scenario step_transition \
      --duration 3.05 --from 2.3 [--scenario_text "{mpc: {guess_foothold_of_step: true}}"]
"""

from __future__ import annotations

import numpy as np
from jump_diagnosis import diagnosis_case, diagnosis_parser, record_with_mpc_solve

from drake_locomotion.reactive import mpc as mpc_module


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 3.2, gains=False)
    parser.add_argument("--from", dest="start", type=float, default=0.0)
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    orig_solve, orig_spec, real = mpc_module.Mpc.solve, mpc_module.Mpc._spec, mpc_module.solve
    cur = {}

    def spec(self, state, steps, c0, v0, dv, tau, fixed, halt=False):
        s = orig_spec(self, state, steps, c0, v0, dv, tau, fixed, halt)
        cur.update(
            steps=[tuple(int(a) for a in st[:2]) for st in steps],
            guess=np.array(s.guess_footholds, dtype=float),
            plan_step=state.plan_step,
            clock=f"{state.step}/{state.sample_in_step}",
            bounds=(s.first_step_leg_length_min, s.first_step_leg_length_max),
            h_min=s.first_step_height_min,
            tau=float(tau),
        )
        return s

    def solved(form, config, **kwargs):
        cur["result"] = real(form, config, **kwargs)
        return cur["result"]

    def wrapped(self, state, c0, v0, dv, tau, t=0.0, halt=False, solver=None):
        cur.clear()
        new_state, sol = orig_solve(self, state, c0, v0, dv, tau, t=t, halt=halt, solver=solver)
        if t < args.start - 1e-9 or "guess" not in cur:
            return new_state, sol
        info = cur["result"].info if "result" in cur else {}
        idx = np.arange(cur["plan_step"], cur["plan_step"] + len(cur["steps"]))
        planned = np.asarray(plan.footholds)[np.clip(idx, 0, len(plan.footholds) - 1)]
        applied = sol.horizon.footholds.round(3).tolist() if sol.success else None
        viol = info.get("max_violation", np.nan)
        print(
            f"t {t:.2f} {'applied' if sol.success else 'failed'} ({sol.status[:40]}),"
            f" {info.get('iterations')} iterations, violation {viol:.3g},"
            f" {info.get('elastic_steps')} elastic; clock {cur['clock']}, plan step"
            f" {cur['plan_step']}, steps {cur['steps']}, tau {cur['tau']:.3f}, halt {halt}"
        )
        print(
            f"  c0 {np.round(c0, 3).tolist()} v0 {np.round(v0, 3).tolist()};"
            f" r_low, r_upp {cur['bounds']}, h_min {cur['h_min']}"
        )
        print(f"  guess   {cur['guess'].round(3).tolist()}")
        print(f"  plan    {planned.round(3).tolist()}")
        print(f"  applied {applied}", flush=True)
        return new_state, sol

    mpc_module.Mpc._spec, mpc_module.solve = spec, solved
    try:
        log = record_with_mpc_solve(scenario, plan, args.duration, wrapped)
    finally:
        mpc_module.Mpc._spec, mpc_module.solve = orig_spec, real
    print(log["fell"] or f"no fall in {args.duration} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
