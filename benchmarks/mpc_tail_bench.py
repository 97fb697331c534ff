"""Why the slow MPC periods are slow: every MPC solve of a point-mass closed loop, timed
in CPU (`time.process_time`), with what it did: SQP iterations, QPs (`_label`: regular,
soft, elastic, known-rows elastic) with their PIQP interior-point iterations and CPU
time, structure builds (a horizon structure the prebuild did not foresee), the first
solve of a prebuilt structure, the slow update path (`update_program` and a binding
re-read), and whether a re-plan (`Mpc.reset`, its prebuild) came just before. Periods
above `--threshold` ms are listed one per line; then the run's CPU split (MPC solves,
re-plan prebuilds, the long-term re-plans, the rest: simulation and vector field).

Examples:
  python benchmarks/mpc_tail_bench.py --scenarios big_push,obstacle_dead_ahead
  python benchmarks/mpc_tail_bench.py --scenarios big_push --threshold 8 --json tail.json
  python benchmarks/mpc_tail_bench.py --scenarios push_recovery_3x \
      --scenario_text '{mpc: {solver: {sqp: {condensed_kkt: true}}}}'
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from drake_locomotion.cli import write_json
from drake_locomotion.planning import qp_solvers, sqp
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive import mpc as mpc_module
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]


class _Recorder:
    """Patches the MPC, the SQP and the QP backends of one run and records per solve."""

    def __init__(self, mpc: Mpc):
        self.mpc = mpc
        self.solves: list[dict] = []
        self.current: dict | None = None
        self.seen_keys: set = set()
        self.reset_cpu = 0.0
        self.after_reset = False
        self.planner_cpu = 0.0
        self._patches: list = []

    def patch(self, owner, name, wrapper):
        original = getattr(owner, name)
        self._patches.append((owner, name, original))
        setattr(owner, name, wrapper(original))

    def __enter__(self):
        rec, mpc = self, self.mpc

        def solve(inner):
            def timed(*args, **kwargs):
                record = {
                    "qps": [],
                    "sqp": [],
                    "built": False,
                    "first_visit": False,
                    "slow_update": False,
                    "after_replan": rec.after_reset,
                }
                rec.after_reset = False
                rec.current = record
                n = len(mpc._cache)
                t0 = time.process_time()
                state, solution = inner(*args, **kwargs)
                record["cpu_ms"] = 1e3 * (time.process_time() - t0)
                record["built"] = len(mpc._cache) > n
                record["success"] = bool(solution.success)
                record["status"] = solution.status
                record["time"] = float(solution.time)
                rec.solves.append(record)
                rec.current = None
                return state, solution

            return timed

        def key(inner):
            def wrapped(*args, **kwargs):
                k = inner(*args, **kwargs)
                if rec.current is not None and (id(mpc._cache), k) not in rec.seen_keys:
                    rec.seen_keys.add((id(mpc._cache), k))
                    rec.current["first_visit"] = True
                return k

            return wrapped

        def reset(inner):
            def timed(*args, **kwargs):
                t0 = time.process_time()
                out = inner(*args, **kwargs)
                rec.reset_cpu += time.process_time() - t0
                rec.after_reset = True
                rec.seen_keys.clear()
                return out

            return timed

        def update_program(inner):
            def wrapped(*args, **kwargs):
                if rec.current is not None:
                    rec.current["slow_update"] = True
                return inner(*args, **kwargs)

            return wrapped

        def sqp_solve(inner):
            def wrapped(self, *args, **kwargs):
                out = inner(self, *args, **kwargs)
                if rec.current is not None:
                    info = out.info
                    rec.current["sqp"].append(
                        {
                            "iterations": int(info.get("iterations", 0)),
                            "elastic_steps": int(info.get("elastic_steps", 0)),
                            "projected_hessians": int(info.get("projected_hessians", 0)),
                            "status": out.status,
                        }
                    )
                return out

            return wrapped

        def qp(inner, kind):
            def wrapped(self, *args, **kwargs):
                t0 = time.process_time()
                out = inner(self, *args, **kwargs)
                if rec.current is not None:
                    iters = int(self.solver.result.info.iter) if kind == "piqp" else -1
                    rows = []
                    if self.elastic and out[0] is not None:
                        rows = rec.slack_families(self)
                    slacks = _slack_layout(self)
                    full = slacks is not None and slacks.shape[1] == 2 * len(self.s.ineq_rows)
                    rec.current["qps"].append(
                        {
                            # The elastic QP with slacks on the rows the last one
                            # relaxed (solver.sqp.elastic_known_rows).
                            "known_rows": bool(getattr(self, "known_rows", False)),
                            "slack_rows": rows,
                            # A QP with slacks on every inequality row (the fallback),
                            # or one whose slacks on the soft rows relaxed some.
                            "elastic": bool(full),
                            "relaxed": bool(rows),
                            "cpu_ms": 1e3 * (time.process_time() - t0),
                            "iterations": iters,
                            "status": out[4],
                            "solver": kind,
                        }
                    )
                return out

            return wrapped

        self.patch(mpc, "solve", solve)
        self.patch(mpc, "_key", key)
        self.patch(mpc, "reset", reset)
        self.patch(mpc_module, "update_program", update_program)
        self.patch(sqp.SqpSolver, "solve", sqp_solve)
        self.patch(qp_solvers._PiqpBackend, "solve", lambda f: qp(f, "piqp"))
        self.patch(qp_solvers._ClarabelBackend, "solve", lambda f: qp(f, "clarabel"))
        # The prebuild's keys count as visited: a first visit is the first solve of a
        # structure that was built ahead.
        return self

    def __exit__(self, *exc):
        for owner, name, original in reversed(self._patches):
            if owner is self.mpc:
                owner.__dict__.pop(name, None)  # the class's method again
            else:
                setattr(owner, name, original)

    def slack_families(self, backend, tol: float = 1e-6) -> list[str]:
        """The families of the inequality rows the last QP's slacks relaxed by more
        than `tol`, with the largest slack of each."""
        structure = backend.s
        form = next(
            (f for f in self.mpc._cache.values() if f.sqp_solver().structure is structure), None
        )
        if form is None:
            return []
        family_of = {}
        for family, bindings in form.bindings.items():
            for b in mpc_module._flatten(bindings):
                family_of[id(b.evaluator())] = family
        S = structure
        row_family = [""] * S.m
        for sl, b in zip(S._lin_slices, S.linear):
            row_family[sl] = [family_of.get(id(b.evaluator()), "?")] * (sl.stop - sl.start)
        for i, b in enumerate(S.quad.bindings):
            row_family[S.m_lin + i] = family_of.get(id(b.evaluator()), "?")
        worst: dict = {}
        rows = _slack_layout(backend).indices  # each slack column's J_I row
        slack = getattr(backend, "slack", None)
        if slack is None and not hasattr(backend.solver, "result"):
            return ["(slacks not kept by this backend)"]
        if slack is None:  # older backends: every inequality row's s⁺, s⁻ after d
            slack = backend.solver.result.x[S.n :]
        for column in np.flatnonzero(slack > tol):
            f = row_family[S.ineq_rows[rows[column]]] or "other"
            worst[f] = max(worst.get(f, 0.0), float(slack[column]))
        return [f"{f} {v:.1e}" for f, v in sorted(worst.items())]

    def planner(self, *args, **kwargs):
        t0 = time.process_time()
        try:
            return plan_long_term(*args, **kwargs)
        finally:
            self.planner_cpu += time.process_time() - t0


def _slack_layout(backend):
    """The backend's slack columns (qp_solvers.slack_columns), or None for a hard QP;
    for the backends before soft rows, every inequality row's s⁺ and s⁻ when elastic."""
    if hasattr(backend, "slacks"):
        return backend.slacks
    if not backend.elastic:
        return None
    eye = sp.identity(len(backend.s.ineq_rows), format="csc")
    return sp.hstack([eye, -eye], format="csc")


def _label(qp: dict) -> str:
    """E: the elastic QP (slacks on every inequality row); K: the elastic QP with slacks
    on the rows the last one relaxed (solver.sqp.elastic_known_rows); S: a QP whose
    slacks on the soft rows relaxed some; R: a regular QP."""
    if qp["elastic"]:
        return "E"
    if qp.get("known_rows"):
        return "K"
    return "S" if qp["relaxed"] else "R"


def _causes(record: dict) -> list[str]:
    """What a solve did beyond one regular QP."""
    causes = []
    elastic = [q for q in record["qps"] if q["elastic"]]
    if elastic:
        causes.append(f"elastic QP x{len(elastic)}")
    known = [q for q in record["qps"] if q.get("known_rows")]
    if known:
        causes.append(f"known-rows elastic QP x{len(known)}")
    relaxed = [q for q in record["qps"] if q["relaxed"] and not q["elastic"]]
    relaxed = [q for q in relaxed if not q.get("known_rows")]
    if relaxed:
        causes.append(f"soft rows relaxed x{len(relaxed)}")
    iterations = sum(s["iterations"] for s in record["sqp"])
    if iterations > 1:
        causes.append(f"{iterations} SQP iterations")
    piqp = [q["iterations"] for q in record["qps"] if q["iterations"] >= 0]
    if piqp and max(piqp) > 25:
        causes.append(f"PIQP {max(piqp)} iterations")
    for flag in ("built", "first_visit", "slow_update", "after_replan"):
        if record[flag]:
            causes.append(flag)
    return causes


def bench(scenario_file: str, threshold_ms: float, show: bool, text: str | None = None) -> dict:
    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    with _Recorder(mpc) as rec:
        c0 = time.process_time()
        result = run(scenario, plan, mpc=mpc, progress=False, planner=rec.planner)
        cpu_run = time.process_time() - c0
    cpu = np.array([r["cpu_ms"] for r in rec.solves])
    slow = [r for r in rec.solves if r["cpu_ms"] > threshold_ms]
    counts = Counter(c.split(" x")[0] for r in slow for c in _causes(r))
    if show:
        print(f"{scenario_file}: {len(slow)} of {len(rec.solves)} solves above {threshold_ms} ms")
        for r in slow:
            qps = ", ".join(
                f"{_label(q)}"
                f"{q['iterations']}it/{q['cpu_ms']:.1f}ms"
                + (f" slack on {'; '.join(q['slack_rows'])}" if q["slack_rows"] else "")
                for q in r["qps"]
            )
            print(
                f"  t={r['time']:6.2f} s  {r['cpu_ms']:6.1f} ms  QPs [{qps}]"
                f"  qp total {sum(q['cpu_ms'] for q in r['qps']):.1f} ms"
                f"  ({'; '.join(_causes(r)) or 'one regular QP'}) {r['status'][:40]}"
            )
    elastic_solves = [r for r in rec.solves if any(q["elastic"] or q["relaxed"] for q in r["qps"])]
    mpc_cpu = float(cpu.sum()) / 1e3
    sim_time = float(result.times[-1])
    return {
        "scenario": scenario_file,
        "solves": len(rec.solves),
        "failures": result.mpc_failures,
        "success": result.success,
        "cpu_median_ms": float(np.median(cpu)),
        "cpu_p99_ms": float(np.percentile(cpu, 99)),
        "cpu_max_ms": float(cpu.max()),
        "above_threshold": len(slow),
        "causes_above_threshold": dict(counts),
        "solves_with_elastic_qp": len(elastic_solves),
        "elastic_solves_median_ms": float(np.median([r["cpu_ms"] for r in elastic_solves]))
        if elastic_solves
        else float("nan"),
        "replans": result.replans,
        "cpu_run_s": cpu_run,
        "cpu_mpc_solves_s": mpc_cpu,
        "cpu_replan_prebuild_s": rec.reset_cpu,
        "cpu_long_term_replans_s": rec.planner_cpu,
        "cpu_rest_s": cpu_run - mpc_cpu - rec.reset_cpu - rec.planner_cpu,
        "cpu_realtime_factor": sim_time / cpu_run,
        "solve_records": rec.solves,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenarios", default="big_push,obstacle_dead_ahead")
    parser.add_argument("--threshold", type=float, default=10.0, help="slow period [ms CPU]")
    parser.add_argument("--quiet", action="store_true", help="no line per slow period")
    parser.add_argument("--json", default=None, help="write the results to this JSON file")
    parser.add_argument(
        "--scenario_text",
        default=None,
        help="YAML merged over each scenario: '{mpc: {solver: {sqp: {condensed_kkt: true}}}}'",
    )
    args = parser.parse_args(argv)
    rows = [
        bench(s, args.threshold, not args.quiet, args.scenario_text)
        for s in args.scenarios.split(",")
    ]
    for r in rows:
        print(
            f"{r['scenario']}: {r['solves']} solves, {r['failures']} failed, reached"
            f" {r['success']}; CPU median {r['cpu_median_ms']:.1f} ms, p99"
            f" {r['cpu_p99_ms']:.1f}, max {r['cpu_max_ms']:.1f}; above threshold"
            f" {r['above_threshold']} {r['causes_above_threshold']}; solves with an elastic"
            f" or relaxed QP {r['solves_with_elastic_qp']}"
            f" (median {r['elastic_solves_median_ms']:.1f} ms)"
        )
        print(
            f"  run CPU {r['cpu_run_s']:.2f} s = MPC solves {r['cpu_mpc_solves_s']:.2f}"
            f" + re-plan prebuilds {r['cpu_replan_prebuild_s']:.2f} + long-term re-plans"
            f" {r['cpu_long_term_replans_s']:.2f} ({r['replans']}) + rest"
            f" {r['cpu_rest_s']:.2f}; {r['cpu_realtime_factor']:.2f}x real time over CPU"
        )
    if args.json:
        write_json(args.json, {"threshold_ms": args.threshold, "rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
