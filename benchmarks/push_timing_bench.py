"""push_recovery with stronger pushes, with and without the MPC's online timing
adaptation (scenario.MpcTiming; issue 13's target: success with adaptation higher
than without, same pushes). Point-mass closed loops; the pushes are those of
scenarios/push_recovery.yaml scaled by each factor (on the nominal step clock, so both
runs get the same ones). No assertion on anything.

  PYTHONPATH=$PWD python benchmarks/push_timing_bench.py --scales 3,3.5,4,4.5
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from pathlib import Path

from drake_locomotion.cli import write_json
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import MpcTiming, load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("success", "steps_taken", "max_deviation", "replans", "mpc_failures")


def scaled(scenario, factor: float):
    pushes = [
        dataclasses.replace(p, acceleration=[factor * a for a in p.acceleration])
        for p in scenario.simulation.pushes
    ]
    return dataclasses.replace(
        scenario, simulation=dataclasses.replace(scenario.simulation, pushes=pushes)
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scales", default="3,3.5,4,4.5")
    parser.add_argument("--json", help="write the figures to this JSON file")
    args = parser.parse_args(argv)
    base = load_scenario(ROOT / "scenarios" / "push_recovery.yaml")
    plan = plan_long_term(base).plan
    print(f"load average {os.getloadavg()[0]:.2f} (2 cores, shared)")
    print(f"{'scale':>5} {'timing':>7} " + " ".join(f"{k:>14}" for k in KEYS) + "   cpu [s]")
    out = []
    wins = {False: 0, True: 0}
    for factor in [float(s) for s in args.scales.split(",")]:
        for adapt in (False, True):
            scenario = scaled(base, factor)
            timing = MpcTiming() if adapt else None
            scenario = dataclasses.replace(
                scenario, mpc=dataclasses.replace(scenario.mpc, timing=timing)
            )
            t0 = time.process_time()
            summary = run(scenario, plan, meshcat=None, progress=False).summary()
            cpu = time.process_time() - t0
            wins[adapt] += bool(summary["success"])
            out.append({"scale": factor, "timing": adapt, "cpu_s": cpu, **summary})
            figures = " ".join(f"{summary[k]!s:>14.14}" for k in KEYS)
            print(f"{factor:5.1f} {adapt!s:>7} {figures}   {cpu:.1f}", flush=True)
    n = len(out) // 2
    print(f"successes: without {wins[False]}/{n}, with timing adaptation {wins[True]}/{n}")
    if args.json:
        write_json(args.json, {"runs": out, "successes": {str(k): v for k, v in wins.items()}})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
