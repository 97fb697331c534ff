"""Is a multibody row's outcome the option's doing, or chaos? Cases of
benchmarks/multibody_scenarios.py run under full physics with the start moved by each of
a few small shifts (`task.start` + (dx, dy)), once per variant (a YAML text merged over
the case), paired by (case, shift): a variant's flips against the first variant that
the null shifts also show are noise (the decision rule of docs/notes/speed.md, round 15).
No assertion on anything.

  PYTHONPATH=$PWD python benchmarks/start_shift_sample.py \\
      --cases obstacle_target,obstacle_dead_ahead --jobs 2 \\
      --shifts 0:0,1e-8:0,-1e-8:0,1e-3:0,-1e-3:0,0:1e-8 \\
      --variants 'main={}' 'guess={mpc: {last_step_guess_full_middle: true}}' \\
      --jsonl /tmp/sample.jsonl

`--shifts` takes dx:dy pairs [m] separated by commas (`--shifts=-1e-8:0` when the
first is negative). Prints a line per run as it
finishes (case, variant, shift, reached / fell / gave up, final error [cm], failed
periods, largest deviation from the plan's path [cm], smallest obstacle clearance [cm],
re-plans) and at the end a table per case with a column per variant; `--jsonl F`
appends each run's summary to F as it finishes, and the runs F already holds are not
run again (a cut sample resumes). Runs go shift by shift (every case and variant of a
shift before the next shift), so a sample cut short stays paired.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from multibody_scenarios import case_names, case_scenario, run_case  # noqa: E402


def shifted_text(case: str, text: str, dx: float, dy: float) -> str:
    """`text` with the case's start moved by (dx, dy) [m] (a YAML mapping)."""
    merged = yaml.safe_load(text) or {}
    start = case_scenario(case, text).task.start
    task = dict(merged.get("task", {}))
    task["start"] = [float(start[0]) + dx, float(start[1]) + dy]
    merged["task"] = task
    return yaml.safe_dump(merged, default_flow_style=True).strip()


def outcome(row: dict) -> str:
    """reached / fell / gave up (or the plan's error)."""
    if "error" in row:
        return row["error"]
    return "reached" if row["success"] else ("fell" if row["fell"] else "gave up")


def run_job(job) -> dict:
    case, label, text, dx, dy = job
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    row = run_case(case, shifted_text(case, text, dx, dy))
    row.update(variant=label, dx=dx, dy=dy, outcome=outcome(row))
    return row


def _key(r: dict) -> tuple:
    return r["case"], r["variant"], r["dx"], r["dy"]


def line(r: dict) -> str:
    if "error" in r:
        return f"{r['case']} {r['variant']} ({r['dx']:g}, {r['dy']:g}): {r['error']}"
    clearance = r["smallest_obstacle_clearance"]  # None: the case has no obstacle
    clearance = "none" if clearance is None else f"{100 * clearance:.1f} cm"
    return (
        f"{r['case']} {r['variant']} ({r['dx']:g}, {r['dy']:g}): {r['outcome']} "
        f"{100 * r['final_position_error']:.2f} cm, {r['mpc_failures']} failed, "
        f"dev {100 * r['max_deviation']:.1f} cm, clearance {clearance}, "
        f"{r['replans']} re-plans, {r['max_roll_pitch_deg']:.1f} deg"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--cases", required=True, help="comma-separated cases")
    parser.add_argument("--shifts", default="0:0", help="dx:dy pairs [m], comma-separated")
    parser.add_argument("--variants", nargs="+", default=["main={}"], help="label=YAML")
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--jsonl", default=None, help="append each run to this file")
    args = parser.parse_args(argv)
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = sorted(set(cases) - set(case_names()))
    if unknown:
        parser.error(f"unknown cases {unknown}")
    shifts = [tuple(float(v) for v in s.split(":")) for s in args.shifts.split(",")]
    variants = [v.split("=", 1) for v in args.variants]
    # Shift-major, so that a run cut short stays paired and balanced over the cases.
    jobs = [(c, lab, txt, dx, dy) for dx, dy in shifts for c in cases for lab, txt in variants]
    rows = []
    if args.jsonl and Path(args.jsonl).exists():  # resume: the runs already there are kept
        rows = [json.loads(t) for t in Path(args.jsonl).read_text().splitlines() if t.strip()]
        done = {_key(r) for r in rows}
        jobs = [j for j in jobs if (j[0], j[1], j[3], j[4]) not in done]
    print(f"load {os.getloadavg()[0]:.2f}, {len(jobs)} runs, {args.jobs} at once", flush=True)
    t0 = time.time()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for future in as_completed([pool.submit(run_job, j) for j in jobs]):
            r = future.result()
            rows.append(r)
            if args.jsonl:  # kept first: a run is not lost to its printing
                with open(args.jsonl, "a") as f:
                    f.write(json.dumps({k: v for k, v in r.items() if k != "flights"}) + "\n")
            print(f"[{time.time() - t0:5.0f} s] {line(r)}", flush=True)
    for case in cases:
        print(f"\n{case}: outcome, final error [cm], failed periods, max deviation [cm]")
        print("| shift (dx, dy) [m] | " + " | ".join(lab for lab, _ in variants) + " |")
        print("|---" * (len(variants) + 1) + "|")
        for dx, dy in shifts:
            cells = []
            for lab, _ in variants:
                key = (case, lab, dx, dy)
                r = next((r for r in rows if _key(r) == key), None)
                cells.append(
                    "-"
                    if r is None
                    else r.get("error")
                    or f"{r['outcome']} {100 * r['final_position_error']:.1f}, "
                    f"{r['mpc_failures']}, {100 * r['max_deviation']:.1f}"
                )
            print(f"| ({dx:g}, {dy:g}) | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
