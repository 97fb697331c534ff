"""Records what the MPC applies over a point-mass closed loop, to compare two versions
of the code bit for bit: every solve's applied acceleration, the CoM trajectory and the
footholds, written to an .npz; `--compare A B` prints the largest difference of each
(0 means bit-identical) and exits 1 when they differ by more than `--tolerance`.

Examples (the same scenario with two checkouts of the package):
  PYTHONPATH=/path/to/main python benchmarks/mpc_applied_controls.py \
      --scenario jump_slope --output /tmp/main.npz
  python benchmarks/mpc_applied_controls.py --scenario jump_slope --output /tmp/new.npz
  python benchmarks/mpc_applied_controls.py --compare /tmp/main.npz /tmp/new.npz
  python benchmarks/mpc_applied_controls.py --scenario jump_slope --output /tmp/scaled.npz \
      --scenario_text '{mpc: {solver: {sqp: {qp_scaling: true}}}}'

`--scenario_text` (YAML) is merged over the scenario (an opt-in option against the
defaults); the line printed after a run gives its target error too.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FIELDS = ("applied_acceleration", "com_position", "com_velocity", "footholds")


def record(scenario_file: Path, output: str, scenario_text: str | None = None) -> None:
    from drake_locomotion.planning.long_term import plan_long_term
    from drake_locomotion.reactive.mpc import Mpc
    from drake_locomotion.scenario import load_scenario
    from drake_locomotion.simulation import run

    scenario = load_scenario(scenario_file, scenario_text=scenario_text)
    plan = plan_long_term(scenario).plan
    c0 = time.process_time()
    mpc = Mpc(scenario, plan)
    build = time.process_time() - c0
    applied = []
    inner = mpc.solve

    def recorded(*args, **kwargs):
        state, solution = inner(*args, **kwargs)
        applied.append(np.asarray(solution.acceleration, dtype=float).copy())
        return state, solution

    mpc.solve = recorded
    result = run(scenario, plan, mpc=mpc, progress=False)
    vars(mpc).pop("solve")
    arrays = dict(
        applied_acceleration=np.array(applied),
        com_position=result.com_position,
        com_velocity=result.com_velocity,
        footholds=result.footholds,
    )
    tmp = Path(output).with_suffix(".tmp.npz")
    np.savez(tmp, **arrays)
    tmp.replace(output)
    print(
        f"{scenario_file.stem}: {len(mpc._cache)} structures built in {build:.2f} s of CPU,"
        f" {len(applied)} solves, {result.termination}, {result.mpc_failures} failed periods,"
        f" final error {result.final_position_error:.6g} m"
    )


def compare(a_path: str, b_path: str, tolerance: float) -> int:
    a, b = np.load(a_path), np.load(b_path)
    worst = 0.0
    for field in FIELDS:
        if a[field].shape != b[field].shape:
            print(f"{field}: shapes differ, {a[field].shape} against {b[field].shape}")
            return 1
        diff = float(np.max(np.abs(a[field] - b[field]), initial=0.0))
        worst = max(worst, diff)
        print(f"{field}: largest difference {diff:.3g}")
    return 0 if worst <= tolerance else 1


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="jump_slope", help="scenario file stem")
    parser.add_argument("--output", help="the .npz to write")
    parser.add_argument("--compare", nargs=2, metavar=("A", "B"), help="two .npz to compare")
    parser.add_argument("--tolerance", type=float, default=0.0)
    parser.add_argument("--scenario_text", default=None, help="YAML merged over the scenario")
    args = parser.parse_args(argv)
    if args.compare:
        return compare(*args.compare, args.tolerance)
    if not args.output:
        parser.error("--output is required unless --compare is given")
    scenario_file = ROOT / "scenarios" / f"{args.scenario}.yaml"
    if not scenario_file.is_file():
        parser.error(f"no scenario file {scenario_file}")
    record(scenario_file, args.output, args.scenario_text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
