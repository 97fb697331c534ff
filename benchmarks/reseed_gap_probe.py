"""How far the warm start's last foothold is from the MPC's iterate, period by period: on a
point-mass closed loop, for each solve whose horizon re-seeds its last step's foothold
from the long-term plan (`Mpc._spec`, `reactive/warm_footholds`), the x-y gap from the
iterate's foothold to the guess in use (the plan's foothold offset to the measured CoM by
default; with `mpc.reseed_at_predicted_com` the nearer of that one and the next) and to
the plan's foothold placed about the CoM the reference velocity predicts
(`foothold_at_predicted_com`), with the solve's CPU time [ms].

Examples:
  python benchmarks/reseed_gap_probe.py --scenario big_push --start 1.5 --end 2.5
  python benchmarks/reseed_gap_probe.py --scenario big_push \
      --scenario_text '{mpc: {reseed_at_predicted_com: 0.3}}'
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive import mpc as mpc_module
from drake_locomotion.reactive import mpc_spec
from drake_locomotion.reactive.warm_footholds import xy_gap
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="big_push")
    parser.add_argument("--start", type=float, default=0.0, help="first period shown [s]")
    parser.add_argument("--end", type=float, default=np.inf, help="last period shown [s]")
    parser.add_argument("--scenario_text", default=None, help="YAML merged over the scenario")
    args = parser.parse_args(argv)
    scenario = load_scenario(
        ROOT / "scenarios" / f"{args.scenario}.yaml", scenario_text=args.scenario_text
    )
    plan = plan_long_term(scenario).plan
    mpc = mpc_module.Mpc(scenario, plan)
    seen: dict = {}
    reseed = mpc_spec.reseeded_last_foothold

    def recorded(iterate, planned, within):
        seen["iterate"], seen["planned"] = np.array(iterate), np.array(planned)
        return reseed(iterate, planned, within)

    inner = mpc.solve

    def solve(state, c0, v0, desired, tau, t=0.0, **kwargs):
        seen.clear()
        # The predicted-CoM guess of the horizon's last step, as `Mpc._spec` forms it.
        steps = mpc._horizon_steps(state)
        n_st = steps[-1][0]
        k0 = sum(s[0] + s[1] for s in steps[:-1])
        mid = (k0 + n_st / 2.0) * mpc.dt
        N = sum(s[0] + s[1] for s in steps)
        ref = np.zeros((N, 3))
        d = np.atleast_2d(np.asarray(desired, dtype=float))[:N]
        ref[: len(d), : d.shape[1]] = d
        ref[len(d) :] = ref[len(d) - 1] if len(d) else 0.0
        guess = mpc.predicted_com_foothold(tau + mid, c0, ref, mid, N)
        c = time.process_time()
        out = inner(state, c0, v0, desired, tau, t, **kwargs)
        cpu = 1e3 * (time.process_time() - c)
        if "iterate" in seen and args.start <= t <= args.end:
            print(
                f"t={t:6.2f} s  {cpu:6.1f} ms  gap to the guess in use"
                f" {xy_gap(seen['iterate'], seen['planned']):.3f} m, to the predicted-CoM"
                f" guess {xy_gap(seen['iterate'], guess):.3f} m; solved {out[1].success}"
            )
        return out

    mpc.solve = solve
    mpc_spec.reseeded_last_foothold = recorded
    try:
        run(scenario, plan, mpc=mpc, progress=False)
    finally:
        mpc_spec.reseeded_last_foothold = reseed
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
