"""Is a multibody push run's fall the solver variant's doing, or chaos? push_recovery at
2x or 3x the paper's pushes under full physics (benchmarks/multibody_scenarios.py's
push_recovery_2x/3x), with every push window moved by each of a few offsets on the
nominal step clock (the same pushes arriving at another phase of the step), run with
each solver variant (a YAML text merged over the scenario). A variant that falls at
one offset and reaches at the neighbouring ones, where the other variant does the
same at other offsets, is a chaotic flip; one that falls (or ends further off) at most
offsets is a worse control. No assertion on anything.

  PYTHONPATH=$PWD python benchmarks/push_shift_bench.py --scale 2 \\
      --offsets=-0.1,-0.05,0,0.05,0.1 --jobs 2 \\
      --variants 'default={}' 'elastic_start_off={mpc: {solver: {sqp: {elastic_start: false}}}}'

`--scales 2,3` runs several scales in one pool; `--jsonl F` appends each run to F as it
finishes (a run cut short keeps what finished), and a line per run is printed then.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from drake_locomotion.cli import write_json
from drake_locomotion.diagrams.reactive_planner import nominal_step_duration
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import Push, load_scenario
from drake_locomotion.simulation import run
from drake_locomotion.systems.perturbation import resolve_push

ROOT = Path(__file__).resolve().parents[1]


def shifted_scenario(scale: float, offset: float, text: str):
    """push_recovery under multibody, `text` merged over it, its pushes scaled by
    `scale` and moved `offset` [s] later; and its long-term plan."""
    base = load_scenario(ROOT / "scenarios" / "push_recovery.yaml", scenario_text=text)
    plan = plan_long_term(base, name="push_recovery").plan
    pushes = []
    for p in base.simulation.pushes:
        w = resolve_push(p, plan.step_start_times(), nominal_step_duration(base.gait))
        a = scale * np.asarray(w.acceleration, dtype=float)
        pushes.append(Push(time_window=[w.t0 + offset, w.t1 + offset], acceleration=a.tolist()))
    sim = dataclasses.replace(base.simulation, plant="multibody", pushes=pushes)
    return dataclasses.replace(base, simulation=sim), plan


def run_one(job) -> dict:
    label, text, scale, offset = job
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    scenario, plan = shifted_scenario(scale, offset, text)
    cpu = time.process_time()
    result = run(scenario, plan, progress=False)
    s = result.summary()
    return {
        "variant": label,
        "scale": scale,
        "offset_s": offset,
        "success": bool(s["success"]),
        "fell": bool(s["fell"]),
        "final_position_error": float(s["final_position_error"]),
        "mpc_failures": int(s.get("mpc_failures", 0)),
        "replans": int(s.get("replans", 0)),
        "termination": result.termination,
        "cpu_s": time.process_time() - cpu,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scale", type=float, default=2.0, help="push magnitude factor [-]")
    parser.add_argument("--scales", default=None, help="several factors, e.g. 2,3 (over --scale)")
    parser.add_argument("--offsets", default="-0.1,-0.05,0,0.05,0.1", help="[s]")
    parser.add_argument("--variants", nargs="+", default=["main={}"], help="label=YAML")
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--json", default=None)
    parser.add_argument("--jsonl", default=None, help="append each run here as it finishes")
    args = parser.parse_args(argv)
    offsets = [float(o) for o in args.offsets.split(",")]
    scales = [float(s) for s in args.scales.split(",")] if args.scales else [args.scale]
    variants = [v.split("=", 1) for v in args.variants]
    jobs = [(label, text, s, o) for o in offsets for s in scales for label, text in variants]
    print(f"load {os.getloadavg()[0]:.2f}; {len(jobs)} runs, {args.jobs} at once")
    rows = []
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for done in as_completed([pool.submit(run_one, job) for job in jobs]):
            r = done.result()
            rows.append(r)
            word = "fell" if r["fell"] else ("reached" if r["success"] else r["termination"])
            print(f"  {r['variant']} {r['scale']:g}x {r['offset_s']:+.3f} s: {word}", flush=True)
            if args.jsonl:
                with open(args.jsonl, "a") as f:
                    f.write(json.dumps(r) + "\n")
    for scale in scales:
        print(f"scale {scale:g}")
        print("| offset [s] | " + " | ".join(label for label, _ in variants) + " |")
        print("|---|" + "---|" * len(variants))
        for o in offsets:
            cells = []
            for label, _ in variants:
                r = next(
                    r
                    for r in rows
                    if r["variant"] == label and r["offset_s"] == o and r["scale"] == scale
                )
                word = "fell" if r["fell"] else ("reached" if r["success"] else r["termination"])
                cells.append(f"{word} {100 * r['final_position_error']:.1f} cm")
            print(f"| {o:+.3f} | " + " | ".join(cells) + " |")
    if args.json:
        print(f"wrote {write_json(args.json, {'rows': rows})}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
