"""Before/after equality of the simulation wing's re-layout (issue 10).

For every scenario in scenarios/ it records the long-term plan's cost and the summary
of a short point-mass closed-loop run, and for walk_flat a short multibody run; it
writes them to a JSON file (`--record PATH`) or compares them with one written before
(`--compare PATH`, exit 1 when a figure differs beyond the tolerance). Wall-clock
figures (solve times, real-time factor) are reported but not compared.

    PYTHONPATH=$PWD python benchmarks/relayout_equality.py --record /tmp/relayout_baseline.json
    PYTHONPATH=$PWD python benchmarks/relayout_equality.py --compare /tmp/relayout_baseline.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario, scenario_names

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
# Simulated time of each point-mass run [s] and of the multibody walk_flat run [s].
POINT_MASS_TIME_LIMIT = 4.0
MULTIBODY_TIME_LIMIT = 3.0
# Figures measured on the wall clock: reported, never compared.
WALL_CLOCK_KEYS = {
    "mpc_solve_time_median_s",
    "mpc_solve_time_p95_s",
    "mpc_solve_time_max_s",
    "realtime_factor",
    "wall_time_s",
}
# Relative and absolute tolerance of a compared figure (solver tolerance) [-, same unit].
RTOL, ATOL = 1e-6, 1e-7


def _run(scenario, plan):
    try:
        from drake_locomotion.simulation import run
    except ImportError:  # the code before the re-layout (diagram.run_reactive)
        from drake_locomotion.diagram import run_reactive as run  # noqa: I001
    return run(scenario, plan, meshcat=None, progress=False)


def _short(scenario, plant: str, time_limit: float):
    sim = dataclasses.replace(scenario.simulation, plant=plant, time_limit=time_limit)
    return dataclasses.replace(scenario, simulation=sim)


def _figures(run) -> dict:
    out = dict(run.summary())
    out["termination"] = run.termination
    out["sim_time_s"] = run.sim_time_s
    out["final_com"] = run.com_position[-1].tolist()
    out["com_path_sum"] = float(np.sum(run.com_position))
    out["num_samples"] = len(run.times)
    return out


def record() -> dict:
    data = {}
    for path in sorted(SCENARIOS.glob("*.yaml")):
        for name in scenario_names(path):
            key = f"{path.stem}:{name}"
            scenario = load_scenario(path, name)
            res = plan_long_term(scenario)
            entry = {"plan_success": bool(res.success), "plan_cost": float(res.result.cost)}
            if res.success:
                entry["point_mass"] = _figures(
                    _run(_short(scenario, "point_mass", POINT_MASS_TIME_LIMIT), res.plan)
                )
                if name == "walk_flat":
                    entry["multibody"] = _figures(
                        _run(_short(scenario, "multibody", MULTIBODY_TIME_LIMIT), res.plan)
                    )
            data[key] = entry
            print(key, json.dumps(entry, default=str)[:200], flush=True)
    return data


def _differences(before, after, where="") -> list[str]:
    if isinstance(before, dict):
        out = []
        for k in sorted(set(before) | set(after)):
            if k in WALL_CLOCK_KEYS:
                continue
            if k not in before or k not in after:
                out.append(f"{where}/{k}: only in {'after' if k in after else 'before'}")
            else:
                out += _differences(before[k], after[k], f"{where}/{k}")
        return out
    if isinstance(before, list):
        if len(before) != len(after):
            return [f"{where}: length {len(before)} != {len(after)}"]
        return [
            d
            for i, (b, a) in enumerate(zip(before, after))
            for d in _differences(b, a, f"{where}[{i}]")
        ]
    if isinstance(before, float) or isinstance(after, float):
        if before is None or after is None:
            return [] if before == after else [f"{where}: {before} != {after}"]
        if not math.isclose(before, after, rel_tol=RTOL, abs_tol=ATOL):
            return [f"{where}: {before!r} != {after!r}"]
        return []
    return [] if before == after else [f"{where}: {before!r} != {after!r}"]


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--record", help="write the figures to this JSON file")
    group.add_argument("--compare", help="compare the figures with this JSON file")
    parser.add_argument(
        "--save", default=None, help="with --compare: also write the new figures here"
    )
    args = parser.parse_args()
    data = json.loads(
        json.dumps(record(), default=lambda v: v.item() if hasattr(v, "item") else str(v))
    )
    if args.record:
        Path(args.record).write_text(json.dumps(data, indent=1) + "\n")
        print(f"wrote {args.record}")
        return 0
    if args.save:
        Path(args.save).write_text(json.dumps(data, indent=1) + "\n")
    before = json.loads(Path(args.compare).read_text())
    diffs = _differences(before, data)
    for d in diffs:
        print("DIFF", d)
    compared = sum(1 for k in before if k in data)
    print(f"{compared} scenarios compared, {len(diffs)} differences (rtol {RTOL}, atol {ATOL})")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
