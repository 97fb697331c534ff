"""Where a flight horizon's MPC solve goes (issue 9, round 16): over one point-mass
closed loop, per solve its horizon layout (stance/aerial samples per step), whether a
flight is in it, the QP's size (n, m), the QPs of the solve with PIQP's iterations each,
its CPU time, and for each real-time iterate the acceptance test refused the worst
row: its family, the CoM knot and the horizon step of that knot (0 = the step in
progress), whether that step follows a flight (a landing), and its violation. Then the
solves grouped by whether the layout is the last solve's shifted by one sample (the
same steps, the first one sample shorter, the last one longer) or a phase change (a
step left the horizon or a new one entered it), with their QPs per solve.

  PYTHONPATH=$PWD python benchmarks/flight_solve_probe.py --scenario jump_slope
  PYTHONPATH=$PWD python benchmarks/flight_solve_probe.py --scenario jump_after_push \\
      --scenario_text '{mpc: {...}}' --per_solve

prints: one summary line per group (flight horizons / walking ones; shifted / phase
change): solves, QPs per solve, PIQP iterations per QP, median n, m, median CPU ms;
the refused iterates by (horizon step of the worst row, after a flight, family); with
--per_solve one line per solve.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

import numpy as np

import drake_locomotion.planning.qp_solvers as qp_solvers
import drake_locomotion.planning.sqp as sqp
import drake_locomotion.reactive.mpc as mpc_module
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]


def _row_info(mpc, solver):
    """Per structure row (then bound): (family, CoM knot or -1)."""
    S = solver.structure
    form = next(f for f in mpc._cache.values() if f.sqp_solver() is solver)
    keys = mpc._quad_row_keys(form)
    fam = ["linear"] * S.m_lin + [f for f, _k, _r in keys]
    knot = [-1] * S.m_lin + [-1 if k is None else k for _f, k, _r in keys]
    extra = S.m - len(fam)
    fam += ["generic/box"] * extra + ["bound"] * S.n
    knot += [-1] * (extra + S.n)
    return np.array(fam), np.array(knot)


def _step_of_knot(steps, knot):
    """(horizon step index, after a flight) of CoM knot `knot` in the layout `steps`."""
    k0 = 0
    for i, (n_st, n_ae, *_r) in enumerate(steps):
        if knot < k0 + n_st + n_ae:
            after = i > 0 and steps[i - 1][1] > 0
            return i, after, knot - k0
        k0 += n_st + n_ae
    return len(steps), False, knot - k0


def _shifted(prev, steps) -> bool:
    """Whether `steps` is `prev` one sample on within the same steps."""
    if prev is None or len(prev) != len(steps):
        return False
    a = [s[:2] for s in prev]
    b = [s[:2] for s in steps]
    return sum(x + y for x, y in a[0:1]) - 1 == sum(b[0]) and a[1:-1] == b[1:-1]


def probe(scenario_file: str, text: str | None) -> dict:
    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    iterations: list = []
    init = qp_solvers._PiqpBackend.__init__

    class _Counted:
        def __init__(self, solver):
            self._solver = solver

        def solve(self):
            status = self._solver.solve()
            iterations.append(int(self._solver.result.info.iter))
            return status

        def __getattr__(self, name):
            return getattr(self._solver, name)

    def counted_init(self, *args, **kwargs):
        init(self, *args, **kwargs)
        self.solver = _Counted(self.solver)

    qp_solvers._PiqpBackend.__init__ = counted_init
    try:
        mpc = mpc_module.Mpc(scenario, plan)
        rows: dict = {}
        current: dict = {}
        solves: list = []
        original_accept = sqp.SqpSolver._real_time_acceptable
        original_steps = mpc._kept_horizon_steps

        def kept(state):
            steps = original_steps(state)
            current["steps"] = steps
            return steps

        def acceptable(self, viol, stage, opts):
            ok = original_accept(self, viol, stage, opts)
            current.setdefault("judged", []).append(ok)
            current["size"] = (self.structure.n, self.structure.m)
            if ok or stage is None:
                return ok
            key = id(self.structure)
            if key not in rows:
                rows[key] = _row_info(mpc, self)
            fam, knot = rows[key]
            tol = self._horizon_tolerances(opts)
            tol = np.full(viol.shape, tol) if isinstance(tol, float) else tol
            excess = np.where(stage, viol - opts.real_time_tolerance, viol - tol)
            worst = int(np.argmax(excess))
            bad = excess > 0
            knots = sorted(set(int(k) for k in knot[bad] if k >= 0))
            current.setdefault("refused", []).append(
                (str(fam[worst]), int(knot[worst]), float(viol[worst]), knots)
            )
            return ok

        inner = mpc.solve

        def timed_solve(state, *args, **kwargs):
            current.clear()
            n0 = len(iterations)
            t0 = time.process_time()
            out = inner(state, *args, **kwargs)
            cpu = time.process_time() - t0
            solves.append(
                {
                    "t": float(kwargs.get("t", args[4] if len(args) > 4 else 0.0)),
                    "steps": current.get("steps"),
                    "iters": iterations[n0:],
                    "cpu": cpu,
                    "size": current.get("size"),
                    "refused": current.get("refused", []),
                    "ok": out[1].success,
                }
            )
            return out

        mpc._kept_horizon_steps = kept
        mpc.solve = timed_solve
        sqp.SqpSolver._real_time_acceptable = acceptable
        try:
            result = run(scenario, plan, mpc=mpc, progress=False)
        finally:
            sqp.SqpSolver._real_time_acceptable = original_accept
    finally:
        qp_solvers._PiqpBackend.__init__ = init
    return {"result": result, "solves": solves}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="jump_slope")
    parser.add_argument("--scenario_text", default=None, help="YAML merged over the scenario")
    parser.add_argument("--per_solve", action="store_true", help="one line per solve")
    args = parser.parse_args(argv)
    out = probe(args.scenario, args.scenario_text)
    solves, result = out["solves"], out["result"]
    prev = None
    groups: dict = {}
    refusals = Counter()
    for s in solves:
        steps = s["steps"]
        flight = any(st[1] > 0 for st in steps)
        shifted = _shifted(prev, steps)
        prev = steps
        g = groups.setdefault((flight, shifted), [])
        g.append(s)
        for fam, knot, _v, _knots in s["refused"]:
            i, after, _in = _step_of_knot(steps, knot) if knot >= 0 else (-1, False, -1)
            refusals[(i, after, fam)] += 1
        if args.per_solve:
            lay = " ".join(f"{a}+{b}" for a, b, *_ in steps)
            ref = "; ".join(
                f"{f}@k{k}(step {_step_of_knot(steps, k)[0]}) {v:.2f} knots {ks}"
                for f, k, v, ks in s["refused"]
            )
            print(
                f"t={s['t']:.2f} [{lay}] {'flight' if flight else 'walk  '}"
                f" {'shift' if shifted else 'PHASE'} n,m={s['size']} QPs={len(s['iters'])}"
                f" it={s['iters']} {1e3 * s['cpu']:.2f} ms {ref}"
            )
    print(
        f"{args.scenario}: {len(solves)} solves, {result.mpc_failures} failed,"
        f" reached {result.success}, QPs per solve"
        f" {np.mean([len(s['iters']) for s in solves]):.3f},"
        f" CPU median {1e3 * np.median([s['cpu'] for s in solves]):.2f} ms"
    )
    for (flight, shifted), g in sorted(groups.items()):
        qps = [len(s["iters"]) for s in g]
        its = [i for s in g for i in s["iters"]]
        sizes = np.array([s["size"] for s in g if s["size"] is not None])
        kind = "shifted" if shifted else "phase change"
        print(
            f"  {'flight' if flight else 'walking'} horizons, {kind}:"
            f" {len(g)} solves, {np.mean(qps):.2f} QPs per solve ({sum(q > 1 for q in qps)} with"
            f" 2+), PIQP {np.mean(its):.1f} iterations per QP (median {np.median(its):.0f}),"
            f" n {np.median(sizes[:, 0]):.0f}, m {np.median(sizes[:, 1]):.0f},"
            f" CPU median {1e3 * np.median([s['cpu'] for s in g]):.2f} ms"
        )
    print("  refused iterates by (horizon step of the worst row, after a flight, family):")
    for key, n in sorted(refusals.items()):
        print(f"    {key}: {n}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
