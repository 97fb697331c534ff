"""The warm start of the MPC's last horizon step against what the MPC solves, period by
period of a point-mass closed loop (issue 9: obstacle_dead_ahead's slow periods are a
step entering the horizon guessed at the previous step's foothold). For each period in
[--start, --end]: the reference time τ, the horizon's layout (stance, aerial samples
per step), the last step's guessed and solved foothold, their x-y gap, and the smallest
Eq. (17) margin of that guess's pair of feet (p ± the support line's half) over the
vertical obstacles (negative: a foot inside the grown obstacle).

  PYTHONPATH=$PWD python benchmarks/entering_guess_probe.py --scenario obstacle_dead_ahead \\
      --start 1.5 --end 1.7 [--scenario_text '{mpc: {last_step_guess_full_middle: true}}']
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from drake_locomotion.obstacles import pair_clearance_eq17
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="obstacle_dead_ahead")
    parser.add_argument("--start", type=float, default=0.0, help="[s]")
    parser.add_argument("--end", type=float, default=np.inf, help="[s]")
    parser.add_argument("--scenario_text", default=None, help="YAML merged over the scenario")
    args = parser.parse_args(argv)
    path = ROOT / "scenarios" / f"{args.scenario}.yaml"
    scenario = load_scenario(path, scenario_text=args.scenario_text)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    spec_of, solve = mpc._spec, mpc.solve
    current: dict = {}

    def spec(state, steps, c0, v0, desired, tau, fixed, halt=False):
        out = spec_of(state, steps, c0, v0, desired, tau, fixed, halt)
        current.update(tau=tau, layout=[(s[0], s[1]) for s in steps], spec=out)
        return out

    def solved(*a, **k):
        current.clear()
        state, solution = solve(*a, **k)
        t = k.get("t", a[5] if len(a) > 5 else 0.0)
        if args.start <= t <= args.end and "spec" in current:
            s = current["spec"]
            guess = s.guess_footholds[-1]
            line = f"t={t:.2f} tau={current['tau']:.3f} layout={current['layout']}"
            line += f" guess=({guess[0]:.3f}, {guess[1]:.3f})"
            if solution.success:
                got = solution.horizon.footholds[-1]
                gap = float(np.hypot(*(got[:2] - guess[:2])))
                line += f" solved=({got[0]:.3f}, {got[1]:.3f}) gap={gap:.3f}"
            margin = pair_clearance_eq17(scenario.obstacles, guess, s.support_lines[-1])
            print(line + f" feet margin {margin:+.3f} m")
        return state, solution

    mpc._spec, mpc.solve = spec, solved
    result = run(scenario, plan, mpc=mpc, progress=False)
    print(f"{args.scenario}: reached {result.success}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
