"""Where an ordinary MPC period's CPU time goes (issue 9): timers around the parts of
`Mpc.solve` over one point-mass closed loop, each part's exclusive CPU time per solve
(`time.process_time`, the parts it calls subtracted), PIQP's own solve and update apart;
then the PIQP iterations (total, median), the QPs, the solves of one QP and their
median CPU time with and without PIQP, and, with `SqpOptions.far_row_margin`, the
regular QPs screened, the rows screened and the full QPs after a failed check
(`planning/far_rows.py`). The timers add about 5 % to each solve. Runs on an older
checkout too (PYTHONPATH=/path/to/it): the parts it lacks are left out.

  PYTHONPATH=$PWD python benchmarks/mpc_period_split.py --scenarios walk_flat,jump_slope
  PYTHONPATH=$PWD python benchmarks/mpc_period_split.py --scenarios online_duck_torso \\
      --scenario_text '{mpc: {solver: {sqp: {far_row_margin: 0.1}}}}'
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import drake_locomotion.planning.qp_solvers as qp_solvers
import drake_locomotion.planning.qp_structure as qp_structure
import drake_locomotion.planning.sqp as sqp
import drake_locomotion.planning.sqp_qp as sqp_qp
import drake_locomotion.reactive.mpc as mpc_module
import drake_locomotion.reactive.mpc_structures as mpc_structures
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]

# The parts timed, by owner and attribute.
PARTS = [
    (mpc_module.Mpc, ["_spec", "_key", "_push_estimate", "_horizon_steps", "_advance", "_clock"]),
    (mpc_structures.HorizonStructures, ["_write", "_shifted_multipliers", "_quad_row_keys"]),
    (sqp.SqpSolver, ["solve", "_qp", "_stage_mask", "_real_time_acceptable"]),
    (
        qp_structure.QpStructure,
        ["evaluate", "values", "hessian_data", "jacobians", "violation", "kkt_residual", "cost"],
    ),
    (qp_solvers._PiqpBackend, ["solve"]),
    (mpc_module, ["initial_guess", "solution_vector_to_plan", "solve"]),
    (sqp_qp, ["screened_solve"]),
]
# Labels of the module-level functions timed where they are called.
LABELS = {"mpc.solve": "planning.solve", "sqp_qp.screened_solve": "far_rows.screened_solve"}


class _Timers:
    """Exclusive CPU time per label, the time of nested timed calls subtracted."""

    def __init__(self):
        self.total: dict[str, float] = {}
        self._stack: list[float] = []
        self._restore = []

    def timed(self, label, f):
        def wrapped(*args, **kwargs):
            t0 = time.process_time()
            self._stack.append(0.0)
            try:
                return f(*args, **kwargs)
            finally:
                dt = time.process_time() - t0
                inner = self._stack.pop()
                self.total[label] = self.total.get(label, 0.0) + dt - inner
                if self._stack:
                    self._stack[-1] += dt

        return wrapped

    def patch(self, owner, name, label):
        original = getattr(owner, name)
        setattr(owner, name, self.timed(label, original))
        self._restore.append(lambda: setattr(owner, name, original))

    def restore(self):
        for undo in reversed(self._restore):
            undo()


class _TimedPiqp:
    """PIQP's SparseSolver with its solve and update timed, its iterations counted."""

    def __init__(self, solver, timers: _Timers, iterations: list):
        self._solver = solver
        self.solve = timers.timed("PIQP solve", self._solve)
        self.update = timers.timed("PIQP update", solver.update)
        self._iterations = iterations

    def _solve(self):
        status = self._solver.solve()
        self._iterations.append(int(self._solver.result.info.iter))
        return status

    def __getattr__(self, name):
        return getattr(self._solver, name)


def split(scenario_file: str, text: str | None) -> dict:
    """One point-mass run with the timers on; the figures per solve."""
    timers, iterations = _Timers(), []
    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    init = qp_solvers._PiqpBackend.__init__

    def timed_init(self, *args, **kwargs):
        init(self, *args, **kwargs)
        self.solver = _TimedPiqp(self.solver, timers, iterations)

    qp_solvers._PiqpBackend.__init__ = timed_init
    try:
        mpc = mpc_module.Mpc(scenario, plan)
        timers.total.clear()
        iterations.clear()
        for owner, names in PARTS:
            for name in names:
                if not hasattr(owner, name):  # an older checkout (PYTHONPATH) lacks it
                    continue
                label = f"{owner.__name__.split('.')[-1]}.{name}"
                timers.patch(owner, name, LABELS.get(label, label))
        solves = []
        inner = mpc.solve

        def timed_solve(*args, **kwargs):
            t0, n0 = time.process_time(), len(iterations)
            piqp0 = timers.total.get("PIQP solve", 0.0)
            out = inner(*args, **kwargs)
            piqp = timers.total.get("PIQP solve", 0.0) - piqp0
            solves.append((time.process_time() - t0, len(iterations) - n0, piqp))
            return out

        mpc.solve = timers.timed("Mpc.solve", timed_solve)
        result = run(scenario, plan, mpc=mpc, progress=False)
        vars(mpc).pop("solve", None)
    finally:
        timers.restore()
        qp_solvers._PiqpBackend.__init__ = init
    counts = {"qps": 0, "rows": 0, "full": 0}
    for form in mpc._cache.values():
        for key, value in getattr(form.sqp_solver(), "far_row_counts", {}).items():
            counts[key] = counts.get(key, 0) + value
    s = np.array(solves)
    one = s[:, 1] == 1
    return {
        "scenario": scenario_file,
        "solves": len(s),
        "failures": result.mpc_failures,
        "reached": result.success,
        "parts_ms": {k: 1e3 * v / len(s) for k, v in timers.total.items()},
        "median_ms": 1e3 * float(np.median(s[:, 0])),
        "one_qp": int(one.sum()),
        "one_qp_median_ms": 1e3 * float(np.median(s[one, 0])) if one.any() else np.nan,
        "one_qp_piqp_ms": 1e3 * float(np.median(s[one, 2])) if one.any() else np.nan,
        "qps": len(iterations),
        "piqp_iterations": int(np.sum(iterations)),
        "piqp_iterations_median": float(np.median(iterations)),
        "far_rows": counts,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenarios", default="walk_flat,online_duck_torso")
    parser.add_argument("--scenario_text", default=None, help="YAML merged over each scenario")
    args = parser.parse_args(argv)
    for name in args.scenarios.split(","):
        r = split(name, args.scenario_text)
        print(
            f"{name}: {r['solves']} solves, {r['failures']} failed, reached {r['reached']};"
            f" median {r['median_ms']:.2f} ms (timers on); {r['one_qp']} solves of one QP:"
            f" median {r['one_qp_median_ms']:.2f} ms, PIQP {r['one_qp_piqp_ms']:.2f} ms;"
            f" {r['qps']} QPs, PIQP iterations {r['piqp_iterations']} (median"
            f" {r['piqp_iterations_median']:.0f}); far rows {r['far_rows']}"
        )
        for label, ms in sorted(r["parts_ms"].items(), key=lambda kv: -kv[1]):
            print(f"  {label:36s} {ms:6.3f} ms per solve")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
