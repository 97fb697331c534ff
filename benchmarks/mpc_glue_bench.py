"""The CPU time of an MPC period outside PIQP (issue 9: what `Mpc.solve` costs besides
the QP solver), measured so that the machine's load hardly moves it: one point-mass
closed loop records every period's inputs and PIQP's answers; then every `--every`-th
period (or only those of at least `--min_qps` QPs) is solved again `--repeat` times with
PIQP's setup, update and solve replaced by its recorded answer, and the least CPU time
(`time.process_time`) of the repeats is the period's. A repeat runs the same code on
the same numbers as the loop did (the structure's caches warm). Prints, per scenario,
the periods, their QPs and the median and mean glue per period [ms]; runs on an older
checkout too (PYTHONPATH=/path/to/it), so two codes compare on the same periods.

  PYTHONPATH=$PWD python benchmarks/mpc_glue_bench.py --scenarios jump_slope,online_duck_torso
  PYTHONPATH=$PWD python benchmarks/mpc_glue_bench.py --scenarios obstacle_dead_ahead \\
      --every 1 --min_qps 3
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import drake_locomotion.planning.qp_solvers as qp_solvers
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]


def glue(name: str, every: int, min_qps: int, repeat: int) -> dict:
    """The glue CPU of the chosen periods of one point-mass run of scenario `name`."""
    scenario = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    solve_qp = qp_solvers._PiqpBackend.solve
    answers, periods, count = [], [], [0]

    def recorded(backend, *qp):
        out = solve_qp(backend, *qp)
        answers.append((out, backend.slack.copy()))
        return out

    inner = mpc.solve

    def solve(state, *args, **kwargs):
        count[0] += 1
        first = len(answers)
        out = inner(state, *args, **kwargs)
        if count[0] % every == 0 and len(answers) - first >= min_qps:
            periods.append((state, args, kwargs, answers[first:]))
        return out

    queue: list = []

    def replayed(backend, *qp):
        out, backend.slack = queue.pop(0)
        return out

    mpc.solve = solve
    qp_solvers._PiqpBackend.solve = recorded
    try:
        run(scenario, plan, mpc=mpc, progress=False)
        qp_solvers._PiqpBackend.solve = replayed
        cpu = []
        for state, args, kwargs, recorded_answers in periods:
            best = np.inf
            for _ in range(repeat):
                queue[:] = list(recorded_answers)
                t0 = time.process_time()
                inner(state, *args, **kwargs)
                best = min(best, time.process_time() - t0)
            cpu.append(best)
    finally:
        qp_solvers._PiqpBackend.solve = solve_qp
        vars(mpc).pop("solve", None)
    cpu = 1e3 * np.array(cpu)
    return {
        "scenario": name,
        "periods": len(cpu),
        "qps": sum(len(p[3]) for p in periods),
        "median_ms": float(np.median(cpu)) if cpu.size else np.nan,
        "mean_ms": float(cpu.mean()) if cpu.size else np.nan,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenarios", default="jump_slope,online_duck_torso")
    parser.add_argument("--every", type=int, default=7, help="every n-th period is timed")
    parser.add_argument("--min_qps", type=int, default=1, help="only periods of this many QPs")
    parser.add_argument("--repeat", type=int, default=20, help="repeats per period (least kept)")
    args = parser.parse_args(argv)
    for name in args.scenarios.split(","):
        r = glue(name, args.every, args.min_qps, args.repeat)
        print(
            f"{name}: {r['periods']} periods, {r['qps']} QPs; CPU outside PIQP per period:"
            f" median {r['median_ms']:.3f} ms, mean {r['mean_ms']:.3f} ms",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
