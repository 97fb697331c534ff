"""Where a multibody push run with a halt goes apart between two variants: runs
push_recovery at `--scale`x its pushes moved `--offset` s (push_shift_bench's
`shifted_scenario`) with each variant (label=YAML merged over the scenario), records
every MPC period's time, halting flag and applied acceleration, and prints per run the
outcome, the halt and re-plan times and the end (the fall's time for a fall); then, for
each variant against the first, the first period whose applied acceleration differs
(> 1e-9 m/s²), the largest difference over the halting periods and after them, and
the CoM gap at the halt's end and at the end of the shorter run. No assertion.

  PYTHONPATH=$PWD python benchmarks/halt_flip_probe.py --scale 3 --offset 0.025 \\
      --jobs 2 --variants 'main={}' 'halt={mpc: {halt_foothold_at_com: true}}' \\
      'halt_up={mpc: {halt_foothold_at_com: true}, task: {start: [1.0e-8, 0.0]}}'
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from push_shift_bench import shifted_scenario  # noqa: E402


def run_variant(job) -> dict:
    label, text, scale, offset = job
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from drake_locomotion.reactive.mpc import Mpc
    from drake_locomotion.simulation import run

    scenario, plan = shifted_scenario(scale, offset, text)
    mpc = Mpc(scenario, plan)
    periods = []
    inner = mpc.solve_adapting_timing

    def recorded(state, *args, t=0.0, halt=False, **kwargs):
        new_state, solution = inner(state, *args, t=t, halt=halt, **kwargs)
        acc = np.asarray(solution.acceleration, dtype=float)
        periods.append((float(t), bool(halt), acc.copy()))
        return new_state, solution

    mpc.solve_adapting_timing = recorded
    result = run(scenario, plan, mpc=mpc, progress=False)
    return {
        "label": label,
        "termination": result.termination,
        "fell": bool(result.fell),
        "success": bool(result.success),
        "end_s": float(result.times[-1]),
        "error_cm": 100.0 * float(result.final_position_error),
        "roll_pitch_deg": float(result.max_roll_pitch_deg),
        "halts": [float(h) for h in result.halt_times],
        "replans": [float(r) for r in result.replan_times],
        "failures": int(result.mpc_failures),
        "t": np.array([p[0] for p in periods]),
        "halt": np.array([p[1] for p in periods]),
        "acc": np.array([p[2] for p in periods]),
        "times": np.asarray(result.times),
        "com": np.asarray(result.com_position),
    }


def _spans(t, halt) -> str:
    """The halting periods as time spans."""
    out, start = [], None
    for i, h in enumerate(halt):
        if h and start is None:
            start = t[i]
        if start is not None and (not h or i == len(halt) - 1):
            out.append(f"{start:.2f}-{t[i - 1] if not h else t[i]:.2f}")
            start = None
    return ", ".join(out) or "none"


def compare(a: dict, b: dict) -> str:
    n = min(len(a["t"]), len(b["t"]))
    same_t = np.allclose(a["t"][:n], b["t"][:n])
    diff = np.max(np.abs(a["acc"][:n] - b["acc"][:n]), axis=1) if same_t else np.full(n, np.inf)
    apart = np.flatnonzero(diff > 1e-9)
    first = f"{a['t'][apart[0]]:.2f} s" if len(apart) else "never"
    halting = a["halt"][:n] | b["halt"][:n]
    m = min(len(a["times"]), len(b["times"]))
    gap = np.linalg.norm(a["com"][:m] - b["com"][:m], axis=1)
    parts, start = [], None
    for i in range(n + 1):  # per span of periods in which either run halts
        if i < n and halting[i] and start is None:
            start = i
        elif start is not None and (i == n or not halting[i]):
            end_t = a["t"][i - 1]
            j = min(int(np.searchsorted(a["times"][:m], end_t)), m - 1)
            parts.append(
                f"halt {a['t'][start]:.2f}-{end_t:.2f} s: largest c̈ gap"
                f" {diff[start:i].max():.3g} m/s², CoM gap at its end {gap[j] * 100:.2f} cm"
            )
            start = None
    return (
        f"applied c̈ first differs at {first}; " + "; ".join(parts) + f"; CoM gap at"
        f" {a['times'][m - 1]:.2f} s {gap[-1] * 100:.1f} cm"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scale", type=float, default=3.0)
    parser.add_argument("--offset", type=float, default=0.0, help="[s]")
    parser.add_argument("--variants", nargs="+", default=["main={}"], help="label=YAML")
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args(argv)
    jobs = [(*v.split("=", 1), args.scale, args.offset) for v in args.variants]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        runs = list(pool.map(run_variant, jobs))
    for r in runs:
        outcome = "fell" if r["fell"] else ("reached" if r["success"] else r["termination"])
        print(
            f"{args.scale:g}x {args.offset:+.3f} {r['label']}: {outcome} at {r['end_s']:.2f} s,"
            f" {r['error_cm']:.1f} cm, {r['roll_pitch_deg']:.1f} deg, {r['failures']} failed;"
            f" halting periods {_spans(r['t'], r['halt'])}; re-plans"
            f" {', '.join(f'{x:.2f}' for x in r['replans']) or 'none'}"
        )
    for r in runs[1:]:
        print(f"  {r['label']} against {runs[0]['label']}: {compare(runs[0], r)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
