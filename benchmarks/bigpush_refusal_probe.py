"""Why big_push's periods after the push take 3-4 real-time SQP iterations (issue 9): over
one point-mass closed loop, every iterate the real-time acceptance test
(`SqpSolver._real_time_acceptable`) judges in the periods from `--start` to `--end`, with
the rows past their tolerance by family (`Mpc._quad_row_keys`; linear rows and bounds by
kind), in the first stage or past it, the CoM knots they sit on, and how far the
iterate's first-stage variables (the applied sample) and its horizon's last foothold are
from the period's final iterate; per period also whether the MPC halts (the vector
field's mode), the warm start's last foothold against the final one, and the measured
CoM speed.

  PYTHONPATH=$PWD python benchmarks/bigpush_refusal_probe.py --scenario big_push \
      --start 1.6 --end 2.4 [--scenario_text '{mpc: {...}}']

prints one block per period: its time, halt flag, QPs, the guess's last-foothold gap to
the final iterate's, then one line per judged iterate (accepted / refused, first-stage
max violation, largest gap of the applied acceleration to the final one) and per refusing
family its stage, row count, knots and largest violation against its tolerance.

With `--converged`, each halting period's solve is repeated from the same warm start in
the converged mode (real_time off, 60 iterations, after the real-time solve, whose
result is the one applied) and one line per period gives the real-time iterate's cost
against the converged one's and the gap of their applied accelerations.
"""

from __future__ import annotations

import argparse
import inspect
from dataclasses import replace
from pathlib import Path

import numpy as np
from mpc_soft_iterates import row_families, run_patched

import drake_locomotion.planning.sqp as sqp
import drake_locomotion.reactive.mpc as mpc_module
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

ROOT = Path(__file__).resolve().parents[1]


def converged_gaps(scenario_file: str, text: str | None) -> None:
    """Per halting period: the real-time iterate against the converged solution from the
    same warm start (printed)."""
    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    inner, flag = mpc_module.solve, {}

    def solve(form, config, initial_guess=None, **kwargs):
        out = inner(form, config, initial_guess=initial_guess, **kwargs)
        if flag.get("halt"):
            sqp_opts = replace(config.sqp, real_time=False, max_iterations=60)
            conv = inner(
                form,
                replace(config, sqp=sqp_opts),
                initial_guess=initial_guess,
                **{**kwargs, "first_stage": None},
            )
            ia = np.array([form.x.ia(0, j) for j in range(3)])
            print(
                f"t={flag['t']:.2f} real-time {out.info['iterations']} iterations, cost"
                f" {out.cost:.4f}; converged mode: {conv.status}, {conv.info['iterations']}"
                f" iterations, cost {conv.cost:.4f}; |a0 - a0 converged|"
                f" {np.abs(out.z[ia] - conv.z[ia]).max():.4f} m/s²"
            )
        return out

    outer = mpc.solve

    def timed(state, c0, v0, desired, tau, t=0.0, halt=False, **kwargs):
        flag.update(halt=halt, t=t)
        return outer(state, c0, v0, desired, tau, t, halt, **kwargs)

    mpc_module.solve, mpc.solve = solve, timed
    try:
        run(scenario, plan, mpc=mpc, progress=False)
    finally:
        mpc_module.solve = inner


def probe(scenario_file: str, text: str | None, start: float, end: float) -> list[dict]:
    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    original = sqp.SqpSolver._real_time_acceptable
    periods: list[dict] = []
    current: dict = {}

    def acceptable(self, viol, stage, opts):
        ok = original(self, viol, stage, opts)
        if not current or stage is None:
            return ok
        z = inspect.currentframe().f_back.f_locals.get("z")
        names, knots, form = row_families(mpc, self)
        tol = self._horizon_tolerances(opts)
        tol = np.full(viol.shape, tol) if isinstance(tol, float) else tol
        rows = []
        for where, bad, t in (
            ("first", stage & (viol > opts.real_time_tolerance), opts.real_time_tolerance),
            ("past", ~stage & (viol > tol), None),
        ):
            for f in sorted(set(names[bad])):
                sel = bad & (names == f)
                k = knots[sel]
                rows.append(
                    (
                        f,
                        where,
                        int(sel.sum()),
                        int(k.min()),
                        int(k.max()),
                        float(viol[sel].max()),
                        t if t else float(tol[sel].max()),
                    )
                )
        current["iterates"].append(
            {
                "ok": ok,
                "stage_max": float(viol[stage].max(initial=0.0)),
                "z": None if z is None else np.array(z),
                "rows": rows,
            }
        )
        current["form"] = form
        return ok

    solve = Mpc.solve

    def timed(self, state, c0, v0, desired, tau, t=0.0, halt=False, **kwargs):
        current.clear()
        record = start - 1e-9 <= t <= end + 1e-9
        if record:
            current.update(t=t, halt=halt, iterates=[], speed=float(np.hypot(*v0[:2])))
            spec_of = self._spec
            seen = {}

            def spec(*a, **k):
                out = spec_of(*a, **k)
                seen["guess"] = np.array(out.guess_footholds)
                return out

            self._spec = spec
        try:
            new_state, solution = solve(self, state, c0, v0, desired, tau, t, halt, **kwargs)
        finally:
            if record:
                del self._spec
        if record:
            current["guess"] = seen.get("guess")
            current["success"] = solution.success
            if solution.success:
                current["final_feet"] = np.array(solution.horizon.footholds)
            periods.append(dict(current))
        current.clear()
        return new_state, solution

    run_patched(scenario, plan, mpc, acceptable, timed)
    return periods


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="big_push", help="scenario file stem")
    parser.add_argument("--scenario_text", default=None, help="scenario override (YAML)")
    parser.add_argument("--start", type=float, default=1.6)
    parser.add_argument("--end", type=float, default=2.4)
    parser.add_argument("--converged", action="store_true", help="see the docstring")
    args = parser.parse_args(argv)
    if args.converged:
        converged_gaps(args.scenario, args.scenario_text)
        return 0
    for p in probe(args.scenario, args.scenario_text, args.start, args.end):
        its = p["iterates"]
        final = its[-1]["z"] if its else None
        form = p.get("form")
        gap = ""
        if p.get("guess") is not None and "final_feet" in p:
            g, f = p["guess"], p["final_feet"]
            gaps = np.hypot(*(g[:, :2] - f[:, :2]).T)
            gap = " foothold guess - final (x-y) " + " ".join(f"{x:.3f}" for x in gaps)
        print(
            f"t={p['t']:.2f} halt={p['halt']} speed={p['speed']:.2f} m/s"
            f" iterates judged {len(its)} success {p['success']};{gap}"
        )
        for i, it in enumerate(its):
            da = ""
            if form is not None and final is not None and it["z"] is not None:
                x = form.x
                ia = np.array([x.ia(0, j) for j in range(3)])
                ip = np.array([x.ip(x.num_steps - 1, j) for j in range(2)])
                da = (
                    f" |a0 - final a0| {np.max(np.abs(it['z'][ia] - final[ia])):.3g},"
                    f" last foothold - final {np.hypot(*(it['z'][ip] - final[ip])):.3f} m"
                )
            print(
                f"   it {i + 1}: {'accepted' if it['ok'] else 'refused '} first-stage max"
                f" {it['stage_max']:.3g}{da}"
            )
            for f, where, n, k0, k1, v, t in it["rows"]:
                print(
                    f"      {f:26s} {where:5s} {n:3d} rows knots {k0}-{k1} largest {v:.3g} > {t:g}"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
