"""Whether the long-term plan of the remaining task is feasible from one landing state
(a CoM position and velocity, as `jump_failure_rows.py` prints them at a re-plan), from
each of several gait steps, with and without the first foothold fixed under the CoM
(`long_term_spec(first_foothold=...)`): prints the solver's status and the largest
constraint families of each plan. A diagnosis tool: nothing is asserted.

Example (jump_slope at start offset 0.006, the landing at 3.55 s):
  python benchmarks/replan_landing_probe.py --start_offset 0.006 \
      --com 1.155,-0.033,0.583 --velocity 0.25,0.18,-0.28 --steps 5,3,1
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from multibody_scenarios import case_scenario

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.terrain import TerrainModel


def _vector(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split(",")])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="jump_slope")
    parser.add_argument("--start_offset", type=float, default=0.0)
    parser.add_argument("--com", required=True, help="x,y,z [m]")
    parser.add_argument("--velocity", required=True, help="vx,vy,vz [m/s]")
    parser.add_argument("--steps", default="5,3,1", help="gait steps to re-plan from")
    parser.add_argument(
        "--foothold_ahead", type=float, default=0.02, help="fixed foothold ahead of the CoM [m]"
    )
    args = parser.parse_args(argv)
    text = "{task: {start: [0.0, " + repr(args.start_offset) + "]}}"
    scenario = case_scenario(args.scenario, text)
    terrain = TerrainModel(scenario.terrain)
    c, v = _vector(args.com), _vector(args.velocity)
    foothold = np.array([c[0] + args.foothold_ahead, c[1], 0.0])
    foothold[2] = float(terrain.height(foothold[0], foothold[1]))
    for step in (int(s) for s in args.steps.split(",")):
        for fixed in (None, foothold):
            t0 = time.process_time()
            r = plan_long_term(
                scenario, start=c, start_velocity=v, from_step=step, first_foothold=fixed
            )
            worst = sorted(((val, k) for k, val in r.violations.items()), reverse=True)[:3]
            rows = ", ".join(f"{k} {val:.3g}" for val, k in worst)
            print(
                f"from step {step}, foothold {'fixed' if fixed is not None else 'free '}:"
                f" success {r.success}, {r.result.status[:40]}; {rows};"
                f" {time.process_time() - t0:.1f} s CPU"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
