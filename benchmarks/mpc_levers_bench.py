"""Two levers on the MPC's slow periods, measured without changing the library (issue 9).

`--caps K,...`: a real-time budget. Every solve that starts at the QP with slacks (the
periods after an elastic one, `SqpOptions.elastic_start`) stops after K SQP iterations
(K = 0: the defaults, max_iterations), and its iterate is judged by the real-time
acceptance test as at the iteration limit; the next period warm-starts from the applied
solution as usual. Per scenario and K: solves, failed MPC periods, target reached, CPU
median / p99 / max per solve, solves above 10 ms, QPs.

`--qp_variants`: every elastic QP (or, with `--hard`, every regular QP) of one
point-mass run, recorded as handed to PIQP and solved again by a fresh PIQP solver per
variant: PIQP settings (`name=setting:value`), its KKT solvers (`kkt:<name>`) and the
ℓ1 price of the slacks (`price:<w>`) and their unit (`scale:<σ>`: s = σ s', the same
QP in exact arithmetic). A QP with slacks on the soft (obstacle) rows only counts as
elastic here (obstacle_dead_ahead's three). Per variant: PIQP iterations, CPU per QP
(`time.process_time`, the solve alone) and the largest step difference from the
recorded one (0 for the defaults: the recording reproduces the run).

  PYTHONPATH=$PWD python benchmarks/mpc_levers_bench.py --scenarios push_recovery_3x \\
      --caps 0,1,2,3
  PYTHONPATH=$PWD python benchmarks/mpc_levers_bench.py --scenarios push_recovery_3x \\
      --caps 0,2 --scenario_text '{mpc: {keep_last_foothold: true}}'
  PYTHONPATH=$PWD python benchmarks/mpc_levers_bench.py --scenarios push_recovery_3x \\
      --qp_variants 'pre10=preconditioner_iter:10' 'rho1e-8=rho_init:1e-8' \\
      'tau999=tau:0.999' 'delta1e-2=delta_init:1e-2' 'cond=kkt:sparse_ldlt_cond' \\
      'multistage=kkt:sparse_multistage' 'w1e3=price:1e3' 'w1e2=price:1e2'
  PYTHONPATH=$PWD python benchmarks/mpc_levers_bench.py --scenarios obstacle_dead_ahead \
      --qp_variants 'nogap=check_duality_gap:0' 'gaprel5e-9=eps_duality_gap_rel:5e-9' \
      'w1e3=price:1e3' 's1e-2=scale:1e-2' 's1e-4=scale:1e-4'
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from drake_locomotion.planning import qp_solvers, sqp
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]


def _patched(owner, name, make):
    """Replaces owner.name by make(original) and returns a function that restores it."""
    original = getattr(owner, name)
    setattr(owner, name, make(original))
    return lambda: setattr(owner, name, original)


def capped_run(scenario_file: str, cap: int, text: str | None) -> dict:
    """One point-mass run with at most `cap` SQP iterations in the solves started at
    the QP with slacks (0: no cap)."""
    counts = {"qps": 0, "capped": 0}

    def solve(inner):
        def wrapped(self, z0, options=None, multipliers=None, first_stage=None, qp_mode="hard"):
            opts = sqp._options(options)
            started_at_slacks = qp_mode != "hard" and opts.elastic_start
            if cap > 0 and opts.real_time and started_at_slacks:
                opts = dataclasses.replace(opts, max_iterations=min(cap, opts.max_iterations))
                counts["capped"] += 1
            return inner(self, z0, opts, multipliers, first_stage, qp_mode)

        return wrapped

    def qp(inner):
        def wrapped(self, *args, **kwargs):
            counts["qps"] += 1
            return inner(self, *args, **kwargs)

        return wrapped

    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    restore = [_patched(sqp.SqpSolver, "solve", solve), _patched(sqp.SqpSolver, "_qp", qp)]
    cpu = []
    inner = mpc.solve

    def timed(*args, **kwargs):
        t0 = time.process_time()
        out = inner(*args, **kwargs)
        cpu.append(1e3 * (time.process_time() - t0))
        return out

    mpc.solve = timed
    try:
        result = run(scenario, plan, mpc=mpc, progress=False)
    finally:
        for r in restore:
            r()
        vars(mpc).pop("solve", None)
    cpu = np.asarray(cpu)
    return {
        "scenario": scenario_file,
        "cap": cap,
        "solves": int(cpu.size),
        "capped": counts["capped"],
        "failures": result.mpc_failures,
        "success": bool(result.success),
        "cpu_median_ms": float(np.median(cpu)),
        "cpu_p99_ms": float(np.percentile(cpu, 99)),
        "cpu_max_ms": float(cpu.max()),
        "above_10ms": int(np.sum(cpu > 10.0)),
        "qps": counts["qps"],
    }


def recorded_qps(scenario_file: str, hard: bool, text: str | None) -> list[dict]:
    """The QPs of one point-mass run as PIQP received them (elastic ones, or regular
    ones with `hard`), with the settings and the step of the run."""
    records = []

    def solve(inner):
        def wrapped(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight):
            out = inner(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight)
            if out[0] is None or self.elastic == hard:
                return out
            if self.elastic:
                P, c, JE, JI, xl, xu = self._assembly(P, c, JE, JI, xl, xu, weight)
            st = self.solver.settings
            records.append(
                {
                    "qp": [a.copy() for a in (P, c, JE, bE, JI, hl, hu, xl, xu)],
                    "n": len(out[0]),
                    "slacks": 0 if self.slacks is None else self.slacks.shape[1],
                    "step": out[0].copy(),
                    "delta_init": st.delta_init,
                    "kkt": str(st.kkt_solver).split(".")[-1],
                }
            )
            return out

        return wrapped

    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    restore = _patched(qp_solvers._PiqpBackend, "solve", solve)
    try:
        run(scenario, plan, mpc=Mpc(scenario, plan), progress=False)
    finally:
        restore()
    return records


def recorded_run_solver(record: dict, kkt: str):
    """A fresh PIQP SparseSolver with the settings the run's QP path gave the recorded
    QP (`qp_solvers._PiqpBackend`), on the KKT solver `kkt`."""
    import piqp

    solver = piqp.SparseSolver()
    st = solver.settings
    st.eps_abs = st.eps_rel = 1e-8
    st.max_iter = 200
    st.preconditioner_iter = 0
    st.delta_init = record["delta_init"]
    st.verbose = False
    st.kkt_solver = getattr(piqp.KKTSolver, kkt)
    return solver


def solve_variant(record: dict, changes: dict) -> tuple[int, float, np.ndarray]:
    """A fresh PIQP solver on the recorded QP with the run's settings and `changes`:
    (PIQP iterations, CPU of the solve [s], the step)."""

    P, c, JE, bE, JI, hl, hu, xl, xu = record["qp"]
    changes = dict(changes)
    price = changes.pop("price", None)
    if price is not None:
        c = c.copy()
        c[record["n"] :] = float(price)
    scale = changes.pop("scale", None)
    if scale is not None:
        # The slacks in units of `scale` (s = scale s'): their columns and price times
        # scale, the same QP in exact arithmetic (s' >= 0 still).
        D = sp.diags(np.concatenate([np.ones(record["n"]), np.full(len(c) - record["n"], scale)]))
        c, JE, JI = c * D.diagonal(), (JE @ D).tocsc(), (JI @ D).tocsc()
    solver = recorded_run_solver(record, changes.pop("kkt", record["kkt"]))
    st = solver.settings
    for name, value in changes.items():
        setattr(st, name, type(getattr(st, name))(value))
    solver.setup(P, c, JE, bE, JI, hl, hu, xl, xu)
    t0 = time.process_time()
    solver.solve()
    cpu = time.process_time() - t0
    return int(solver.result.info.iter), cpu, solver.result.x[: record["n"]].copy()


def _parse_variant(text: str) -> tuple[str, dict]:
    label, _, spec = text.partition("=")
    changes = {}
    for item in filter(None, spec.split(",")):
        name, _, value = item.partition(":")
        changes[name] = value if name == "kkt" else float(value)
    return label, changes


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenarios", default="push_recovery_3x")
    parser.add_argument("--caps", default=None, help="comma-separated K (0: no cap)")
    parser.add_argument("--qp_variants", nargs="*", default=None, help="label=name:value,...")
    parser.add_argument("--hard", action="store_true", help="the regular QPs, not the elastic")
    parser.add_argument("--every", type=int, default=1, help="every k-th recorded QP")
    parser.add_argument("--scenario_text", default=None, help="YAML merged over each scenario")
    args = parser.parse_args(argv)
    for name in args.scenarios.split(","):
        for cap in [int(k) for k in args.caps.split(",")] if args.caps else []:
            r = capped_run(name, cap, args.scenario_text)
            print(
                f"{name} cap {cap}: {r['solves']} solves ({r['capped']} capped),"
                f" {r['failures']} failed, reached {r['success']}; CPU median"
                f" {r['cpu_median_ms']:.1f} / p99 {r['cpu_p99_ms']:.1f} / max"
                f" {r['cpu_max_ms']:.1f} ms, {r['above_10ms']} above 10 ms; {r['qps']} QPs"
            )
        if args.qp_variants is None:
            continue
        records = recorded_qps(name, args.hard, args.scenario_text)[:: args.every]
        kind = "regular" if args.hard else "elastic"
        print(f"{name}: {len(records)} {kind} QPs")
        for label, changes in [("defaults", {})] + [_parse_variant(v) for v in args.qp_variants]:
            its, cpus, gaps = [], [], []
            for record in records:
                it, cpu, step = solve_variant(record, changes)
                its.append(it)
                cpus.append(cpu)
                gaps.append(float(np.max(np.abs(step - record["step"]))))
            print(
                f"  {label:14s} PIQP iterations median {np.median(its):.0f} max {max(its)};"
                f" CPU per QP median {1e3 * np.median(cpus):.2f} ms; step difference max"
                f" {max(gaps):.1e}, median {np.median(gaps):.1e}"
                + (f"; per QP {its}" if len(its) <= 5 else "")
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
