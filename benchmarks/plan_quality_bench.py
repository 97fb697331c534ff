"""Per scenario: long-term plan cost, solve time, SQP iterations, and how far the CoP
leaves the support line (Eq. 13) and the CoP box (Eq. 12) inside each stance sample.

The CoP figures are evaluated from the plan's own arrays at three instants of every
stance sample (its start, its midpoint and its end, c(τ) = c_k + ċ_k τ + ½ c̈_k τ²
with the sample's constant c̈_k), against the line through the two supporting feet at
their terrain heights (p^f ± r_xy/2, z = f_terr). "off-line" is |μ(τ)·r̂| / (c̈_z + g)
[m]: for a horizontal line, the CoP's distance from it in the support plane. No
assertion on time.

With --cylinders, also the single vertical cylinder cases of issue 11 (16 walking steps
from (0, 0) to (2.5, 0), r_obs 0.15 m, r_sec 0.05 m, the center on or near the line).
Times are the median over --repeats plans (each plan includes every solve it made:
both detour guesses round a cylinder); iterations are the SQP iterations of all of them.

Examples:
  python benchmarks/plan_quality_bench.py --json outputs/plan_quality.json
  python benchmarks/plan_quality_bench.py --scenarios none --cylinders --repeats 3
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from drake_locomotion.cli import write_json
from drake_locomotion.planning.check import cop_line_and_box_at
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario, scenario_names

ROOT = Path(__file__).resolve().parents[1]


# Centers (x, y) of the single-cylinder cases [m].
CYLINDERS = [(1.25, 0.0), (1.2, -0.05), (1.26, 0.0), (0.8, 0.0), (1.7, 0.08), (1.25, 0.15)]
CYLINDER_CASE = (
    "{gait: {segments: [{kind: walking_trot, steps: 16, stance_duration: 0.5}]},"
    " task: {target: [2.5, 0.0]},"
    " obstacles: [{kind: vertical, center: [%g, %g], radius: 0.15, security_radius: 0.05}]}"
)


def measure(name, scenario, repeats: int = 1) -> dict:
    times, walls = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = plan_long_term(scenario, name=name)
        walls.append(time.perf_counter() - t0)
        # Every solve of the plan (both detour guesses round a cylinder).
        times.append(res.plan.metadata["solve_time_s"])
    row = {
        "scenario": name,
        "success": res.success,
        "cost": res.result.cost,
        "solve_time_s": statistics.median(times),
        "wall_time_s": statistics.median(walls),
        "iterations": res.plan.metadata.get("iterations_total", res.result.info.get("iterations")),
    }
    for where, tau in (("start", 0.0), ("mid", 0.5), ("end", 1.0)):
        line, box = cop_line_and_box_at(res.plan, res.spec, tau)
        row[f"offline_{where}_m"] = line
        row[f"cop_box_{where}_m"] = box
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenarios", default=None, help="comma-separated stems (default: all)")
    parser.add_argument("--cylinders", action="store_true", help="add the single-cylinder cases")
    parser.add_argument("--repeats", type=int, default=1, help="plans per case (median time)")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    files = sorted((ROOT / "scenarios").glob("*.yaml"))
    if args.scenarios:
        keep = set(args.scenarios.split(","))
        files = [f for f in files if f.stem in keep]
    cases = []
    for path in files:
        names = scenario_names(path)
        for n in names:
            cases.append(
                (
                    n if len(names) == 1 else f"{path.stem}:{n}",
                    lambda path=path, n=n: load_scenario(path, n),
                )
            )
    if args.cylinders:
        for x, y in CYLINDERS:
            text = CYLINDER_CASE % (x, y)
            cases.append(
                (f"cylinder ({x}, {y})", lambda text=text: load_scenario(scenario_text=text))
            )
    rows = []
    head = (
        f"{'scenario':34s} ok  {'cost':>9s} {'solve s':>8s} {'it':>4s} {'off@start':>10s}"
        f" {'off@mid':>10s} {'off@end':>10s} {'box@mid':>9s} {'box@end':>9s}"
    )
    print(head)
    for label, load in cases:
        row = measure(label, load(), args.repeats)
        rows.append(row)
        print(
            f"{label:34s} {'y' if row['success'] else 'n':2s} {row['cost']:9.5f}"
            f" {row['solve_time_s']:8.3f}"
            f" {str(row['iterations']):>4s} {row['offline_start_m']:10.2e}"
            f" {row['offline_mid_m']:10.2e}"
            f" {row['offline_end_m']:10.2e} {row['cop_box_mid_m']:9.2e}"
            f" {row['cop_box_end_m']:9.2e}",
            flush=True,
        )
    if args.json:
        write_json(args.json, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
