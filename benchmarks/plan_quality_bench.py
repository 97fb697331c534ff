"""Per scenario: long-term plan cost, solve time, SQP iterations, and how far the CoP
leaves the support line (Eq. 13) and the CoP box (Eq. 12) inside each stance sample.

The CoP figures are evaluated from the plan's own arrays at three instants of every
stance sample (its start, its midpoint and its end, c(τ) = c_k + ċ_k τ + ½ c̈_k τ²
with the sample's constant c̈_k), against the line through the two supporting feet at
their terrain heights (p^f ± r_xy/2, z = f_terr). "off-line" is |μ(τ)·r̂| / (c̈_z + g)
[m]: for a horizontal line, the CoP's distance from it in the support plane. No
assertion on time.

Example:
  python benchmarks/plan_quality_bench.py --json outputs/plan_quality.json
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from drake_locomotion.cli import write_json
from drake_locomotion.planning.check import cop_line_and_box_at
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario, scenario_names

ROOT = Path(__file__).resolve().parents[1]


def measure(name, scenario) -> dict:
    t0 = time.perf_counter()
    res = plan_long_term(scenario, name=name)
    wall = time.perf_counter() - t0
    row = {
        "scenario": name,
        "success": res.success,
        "cost": res.result.cost,
        # Every solve of the plan (both detour guesses round a cylinder).
        "solve_time_s": res.plan.metadata["solve_time_s"],
        "wall_time_s": wall,
        "iterations": res.plan.metadata.get("iterations_total", res.result.info.get("iterations")),
    }
    for where, tau in (("start", 0.0), ("mid", 0.5), ("end", 1.0)):
        line, box = cop_line_and_box_at(res.plan, res.spec, tau)
        row[f"offline_{where}_m"] = line
        row[f"cop_box_{where}_m"] = box
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenarios", default=None, help="comma-separated stems (default: all)")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    files = sorted((ROOT / "scenarios").glob("*.yaml"))
    if args.scenarios:
        keep = set(args.scenarios.split(","))
        files = [f for f in files if f.stem in keep]
    rows = []
    head = f"{'scenario':34s} ok  {'cost':>9s} {'solve s':>8s} {'it':>4s} {'off@start':>10s} {'off@mid':>10s} {'off@end':>10s} {'box@mid':>9s} {'box@end':>9s}"
    print(head)
    for path in files:
        names = scenario_names(path)
        for n in names:
            label = n if len(names) == 1 else f"{path.stem}:{n}"
            row = measure(label, load_scenario(path, n))
            rows.append(row)
            print(
                f"{label:34s} {'y' if row['success'] else 'n':2s} {row['cost']:9.5f} {row['solve_time_s']:8.3f}"
                f" {str(row['iterations']):>4s} {row['offline_start_m']:10.2e} {row['offline_mid_m']:10.2e}"
                f" {row['offline_end_m']:10.2e} {row['cop_box_mid_m']:9.2e} {row['cop_box_end_m']:9.2e}",
                flush=True,
            )
    if args.json:
        write_json(args.json, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
