"""Why an MPC period solves more than one QP (issue 9): over one point-mass closed loop,
every real-time iterate the acceptance test refuses (`SqpSolver._real_time_acceptable`:
the first stage's rows within real_time_tolerance, the other rows within
real_time_horizon_tolerance, the lifted rows within real_time_lifted_tolerance), and
what refused it: the rows past their tolerance, by family (`Mpc._quad_row_keys`; the
linear rows and the bounds by kind), in the first stage or past it. Then, for the
iterates refused on lifted rows alone, how many a lifted tolerance T would accept.

  PYTHONPATH=$PWD python benchmarks/mpc_refused_iterates.py --scenario jump_slope

prints: the solves, QPs and refused iterates; per family the refused iterates with a row
of it past its tolerance (first stage / past it) and the largest violation; the count
accepted at each T of --lifted.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

import numpy as np

import drake_locomotion.planning.sqp as sqp
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]


def _row_families(mpc: Mpc, solver) -> list[str]:
    """Per row of `solver`'s structure (then per bound): its family name."""
    S = solver.structure
    form = next(f for f in mpc._cache.values() if f.sqp_solver() is solver)
    names = ["linear"] * S.m_lin + [f for f, _k, _r in mpc._quad_row_keys(form)]
    names += ["generic"] * S.m_gen + ["box equality"] * len(S.box_eq_ids)
    return names + ["bound"] * S.n


def refused(scenario_file: str, lifted: list[float]) -> dict:
    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    original = sqp.SqpSolver._real_time_acceptable
    families: dict = {}
    stage_hits, horizon_hits, largest = Counter(), Counter(), Counter()
    lifted_only = []
    counts = {"iterates": 0, "refused": 0}

    def acceptable(self, viol, stage, opts):
        ok = original(self, viol, stage, opts)
        counts["iterates"] += 1
        if ok or stage is None:
            return ok
        counts["refused"] += 1
        key = id(self.structure)
        if key not in families:
            families[key] = np.array(_row_families(mpc, self))
        names = families[key]
        tol = self._horizon_tolerances(opts)
        tol = np.full(viol.shape, tol) if isinstance(tol, float) else tol
        is_lifted = np.zeros(viol.shape, dtype=bool)
        for b in self._lifted_bindings or []:
            is_lifted[self.structure.rows_of(b)] = True
        bad_stage = stage & (viol > opts.real_time_tolerance)
        bad_horizon = ~stage & (viol > tol)
        for f in set(names[bad_stage]):
            stage_hits[f] += 1
        for f in set(names[bad_horizon]):
            horizon_hits[f] += 1
        for f in set(names[bad_stage | bad_horizon]):
            rows = (bad_stage | bad_horizon) & (names == f)
            largest[f] = max(largest[f], float(viol[rows].max()))
        if not bad_stage.any() and not (bad_horizon & ~is_lifted).any():
            lifted_only.append(float(viol[~stage & is_lifted].max()))
        return ok

    sqp.SqpSolver._real_time_acceptable = acceptable
    try:
        result = run(scenario, plan, mpc=mpc, progress=False)
    finally:
        sqp.SqpSolver._real_time_acceptable = original
    accepted = {t: int(np.sum(np.asarray(lifted_only) <= t)) for t in lifted}
    return {
        "solves": len(result.solve_times),
        "counts": counts,
        "stage": stage_hits,
        "horizon": horizon_hits,
        "largest": largest,
        "lifted_only": len(lifted_only),
        "accepted": accepted,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="jump_slope", help="scenario file stem")
    parser.add_argument("--lifted", default="0.2,0.3,0.5,1.0", help="lifted tolerances to count at")
    args = parser.parse_args(argv)
    out = refused(args.scenario, [float(t) for t in args.lifted.split(",")])
    c = out["counts"]
    print(
        f"{args.scenario}: {out['solves']} solves, {c['iterates']} iterates judged,"
        f" {c['refused']} refused"
    )
    for f in sorted(set(out["stage"]) | set(out["horizon"])):
        print(
            f"  {f:28s} refused {out['stage'][f]:4d} in the first stage,"
            f" {out['horizon'][f]:4d} past it; largest violation {out['largest'][f]:.3g}"
        )
    print(f"  refused on lifted rows alone: {out['lifted_only']}")
    for t, n in out["accepted"].items():
        print(f"    a lifted tolerance of {t:g} accepts {n} of them")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
