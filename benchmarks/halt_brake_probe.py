"""How each variant's halting horizon brakes: runs point-mass `--scenario` (default
big_push) or, with `--push S,O`, multibody push_recovery at S x its pushes moved O s
(push_shift_bench's `shifted_scenario`), once per variant (label=YAML merged over the
scenario), and records every MPC period. Prints per variant the outcome, and per
halting period: t, the measured CoM speed |v0| [m/s], the QPs of the period, the
applied c̈ (x, y) [m/s²], the warm start's and the solution's last foothold ahead of
the measured CoM along v0 [m], the horizon's planned braking distance (c_N - c0 along
v0) [m] and end speed |v_N|; then per halting span the measured CoM travel and speed
at its end and the CoM state at the next re-plan. No assertion.

  PYTHONPATH=$PWD python benchmarks/halt_brake_probe.py --jobs 2 --variants 'main={}' \\
      'after_first={mpc: {halt_foothold_at_com_after_first: true}}'
  PYTHONPATH=$PWD python benchmarks/halt_brake_probe.py --push 3,0.025 --jobs 2 \\
      --variants 'main={}' 'after_first={mpc: {halt_foothold_at_com_after_first: true}}'
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
ROOT = Path(__file__).resolve().parents[1]


def run_variant(job) -> dict:
    label, text, scenario_name, push = job
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from drake_locomotion.planning import qp_solvers
    from drake_locomotion.planning.long_term import plan_long_term
    from drake_locomotion.reactive.mpc import Mpc
    from drake_locomotion.scenario import load_scenario
    from drake_locomotion.simulation import run

    if push is not None:
        from push_shift_bench import shifted_scenario

        scenario, plan = shifted_scenario(push[0], push[1], text)
    else:
        path = ROOT / "scenarios" / f"{scenario_name}.yaml"
        scenario = load_scenario(path, scenario_text=text)
        plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    qps = [0]
    backend = qp_solvers._PiqpBackend.solve

    def counted(self, *a, **k):
        qps[0] += 1
        return backend(self, *a, **k)

    qp_solvers._PiqpBackend.solve = counted
    spec_of, solve = mpc._spec, mpc.solve
    periods, guess = [], {}

    def spec(*args):
        out = spec_of(*args)
        guess["last"] = np.array(out.guess_footholds[-1]) if len(out.guess_footholds) else None
        return out

    def recorded(state, c0, v0, *args, halt=False, t=0.0, **kwargs):
        qps[0] = 0
        guess.clear()
        new_state, sol = solve(state, c0, v0, *args, halt=halt, t=t, **kwargs)
        h = sol.horizon if sol.success else None
        periods.append(
            {
                "t": float(t),
                "halt": bool(halt),
                "ok": bool(sol.success),
                "qps": qps[0],
                "acc": np.asarray(sol.acceleration, dtype=float).copy(),
                "c0": np.asarray(c0, dtype=float).copy(),
                "v0": np.asarray(v0, dtype=float).copy(),
                "guess": guess.get("last"),
                "last": None if h is None else h.footholds[-1].copy(),
                "cN": None if h is None else h.com_position[-1].copy(),
                "vN": None if h is None else h.com_velocity[-1].copy(),
            }
        )
        return new_state, sol

    replans = []

    def planner(*args, **kwargs):
        out = plan_long_term(*args, **kwargs)
        if out.success:
            p = out.plan
            replans.append(
                {
                    k: kwargs.get(k)
                    for k in (
                        "from_step",
                        "start",
                        "start_velocity",
                        "first_foothold",
                        "previous_foothold",
                    )
                }
                | {"footholds": np.array(p.footholds[:4]), "duration": float(p.duration)}
            )
        return out

    mpc._spec, mpc.solve = spec, recorded
    result = run(scenario, plan, mpc=mpc, progress=False, planner=planner)
    return {
        "label": label,
        "fell": bool(result.fell),
        "success": bool(result.success),
        "termination": result.termination,
        "end_s": float(result.times[-1]),
        "error_cm": 100.0 * float(result.final_position_error),
        "replans": [float(r) for r in result.replan_times],
        "periods": periods,
        "replanned": replans,
        "times": np.asarray(result.times),
        "com": np.asarray(result.com_position),
    }


def _ahead(p, c0, v0) -> float:
    """The xy distance of p ahead of c0 along the direction of v0 [m]."""
    if p is None:
        return float("nan")
    d = v0[:2] / max(np.linalg.norm(v0[:2]), 1e-9)
    return float(d @ (np.asarray(p)[:2] - c0[:2]))


def report(r: dict) -> list[str]:
    outcome = "fell" if r["fell"] else ("reached" if r["success"] else r["termination"])
    lines = [
        f"{r['label']}: {outcome} at {r['end_s']:.2f} s, {r['error_cm']:.1f} cm; re-plans"
        f" {', '.join(f'{x:.2f}' for x in r['replans']) or 'none'}"
    ]
    ps, spans, start = r["periods"], [], None
    for i, p in enumerate(ps + [{"halt": False}]):
        if p["halt"] and start is None:
            start = i
        elif not p["halt"] and start is not None:
            spans.append((start, i))
            start = None
    times, com = r["times"], r["com"]
    vel = np.gradient(com, times, axis=0) if len(times) > 2 else np.zeros_like(com)
    for a, b in spans:
        lines.append("   t     |v0|  QPs  c̈x     c̈y    guess  last   brake  |vN|")
        for p in ps[a:b]:
            c0, v0 = p["c0"], p["v0"]
            brake = _ahead(p["cN"], c0, v0)
            vn = float("nan") if p["vN"] is None else float(np.linalg.norm(p["vN"][:2]))
            lines.append(
                f"  {p['t']:5.2f} {np.linalg.norm(v0[:2]):5.3f} {p['qps']:3d}"
                f" {p['acc'][0]:+6.3f} {p['acc'][1]:+6.3f} {_ahead(p['guess'], c0, v0):+6.3f}"
                f" {_ahead(p['last'], c0, v0):+6.3f} {brake:+6.3f} {vn:5.3f}"
                + ("" if p["ok"] else " FAILED")
            )
        t0, t1 = ps[a]["t"], ps[b - 1]["t"]
        i0, i1 = (min(int(np.searchsorted(times, x)), len(times) - 1) for x in (t0, t1))
        travel = float(np.linalg.norm(com[i1, :2] - com[i0, :2]))
        nxt = [x for x in r["replans"] if x >= t1 - 1e-9]
        line = (
            f"  span {t0:.2f}-{t1:.2f} s: CoM travel {travel:.3f} m, speed at its end"
            f" {np.linalg.norm(vel[i1, :2]):.3f} m/s, QPs {sum(p['qps'] for p in ps[a:b])}"
        )
        if nxt:
            j = min(int(np.searchsorted(times, nxt[0])), len(times) - 1)
            line += (
                f"; at the re-plan {nxt[0]:.2f} s CoM ({com[j, 0]:.3f}, {com[j, 1]:.3f},"
                f" {com[j, 2]:.3f}) m, velocity ({vel[j, 0]:+.3f}, {vel[j, 1]:+.3f}) m/s"
            )
        lines.append(line)
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="big_push")
    parser.add_argument("--push", default=None, help="S,O: multibody push_recovery")
    parser.add_argument("--variants", nargs="+", default=["main={}"], help="label=YAML")
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args(argv)
    push = None if args.push is None else tuple(float(v) for v in args.push.split(","))
    jobs = [(*v.split("=", 1), args.scenario, push) for v in args.variants]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        runs = list(pool.map(run_variant, jobs))
    for r in runs:
        print("\n".join(report(r)))
        for q in r["replanned"]:
            print(
                f"  re-plan from step {q['from_step']}: start {np.round(q['start'], 4)},"
                f" velocity {np.round(q['start_velocity'], 4)}, first foothold"
                f" {None if q['first_foothold'] is None else np.round(q['first_foothold'], 4)},"
                f" duration {q['duration']:.3f} s, footholds"
                f" {np.round(q['footholds'][:, :2], 3).tolist()}"
            )
    for r in runs[1:]:
        a, b = runs[0], r
        m = min(len(a["times"]), len(b["times"]))
        gap = np.linalg.norm(a["com"][:m] - b["com"][:m], axis=1)
        marks = [x for x in np.arange(1.0, a["times"][m - 1], 0.5)]
        idx = [min(int(np.searchsorted(a["times"][:m], x)), m - 1) for x in marks]
        print(
            f"  {b['label']} against {a['label']}, CoM gap [mm] per 0.5 s: "
            + ", ".join(f"{x:.1f}:{1000 * gap[i]:.2f}" for x, i in zip(marks, idx))
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
