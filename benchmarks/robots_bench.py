"""Each real robot on the walk_flat scaled to it (scenarios/robots/walk_flat.yaml): its
derived point-mass parameters, the long-term plan (time, check), the IK replay's
figures, a headless-Chromium screenshot of the HTML replay (docs/robots/<robot>.png)
and, with --physics, the full-physics run (final error, fell). Prints a Markdown table
and writes the figures as JSON. Needs example-robot-data (pip install
'drake_locomotion[robots]'); nothing here is asserted.

    python benchmarks/robots_bench.py --physics --json docs/robots/robots.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from pydrake.geometry import Meshcat

from drake_locomotion.planning.check import TOLERANCE
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.robots.catalog import CATALOG
from drake_locomotion.robots.derive import derive_robot
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run
from drake_locomotion.visualization.replay import write_plan_outputs
from drake_locomotion.visualization.screenshot import chromium_path, replay_screenshot

ROOT = Path(__file__).resolve().parents[1]
SCENARIO_FILE = ROOT / "scenarios" / "robots" / "walk_flat.yaml"


def screenshot(html: Path, png: Path) -> bool:
    """Renders `html` in headless Chromium into `png` (written whole); False without
    Chromium or when it wrote nothing."""
    if chromium_path() is None:
        return False
    png.unlink(missing_ok=True)
    replay_screenshot(html, png)
    return png.is_file()


def bench_robot(model: str, *, physics: bool, shots: Path | None) -> dict:
    derived = derive_robot(model)
    scenario = load_scenario(SCENARIO_FILE, model)
    start = time.process_time()
    res = plan_long_term(scenario)
    plan_cpu = time.process_time() - start
    worst = max(res.violations.values(), default=0.0)
    row = {
        "robot": model,
        "mass_kg": derived.fields["mass"],
        "reach_m": round(derived.reach, 4),
        **{k: v for k, v in derived.fields.items() if k != "mass"},
        "target_m": list(scenario.task.target),
        "stance_s": scenario.gait.segments[0].stance_duration,
        "plan_success": bool(res.result.success),
        "plan_check_ok": worst <= TOLERANCE,
        "plan_cpu_s": round(plan_cpu, 3),
    }
    with tempfile.TemporaryDirectory() as tmp:
        outputs = write_plan_outputs(res.plan, scenario, Path(tmp), meshcat=Meshcat())
        row.update({f"ik_{k}": v for k, v in outputs.robot.items()})
        if shots is not None:
            row["screenshot"] = screenshot(outputs.replay, shots / f"{model}.png")
    if physics:
        multibody = dataclasses.replace(
            scenario, simulation=dataclasses.replace(scenario.simulation, plant="multibody")
        )
        result = run(multibody, res.plan, progress=False)
        row.update(
            {
                "physics_termination": result.termination,
                "physics_fell": bool(result.fell),
                "physics_final_error_m": round(float(result.final_position_error), 4),
                "physics_sim_time_s": round(float(result.sim_time_s), 3),
                "physics_max_roll_pitch_deg": round(float(result.max_roll_pitch_deg), 1),
                "physics_max_torque_ratio": round(float(result.max_torque_ratio), 3),
            }
        )
    return row


def markdown(rows: list[dict]) -> str:
    head = (
        "| robot | mass [kg] | R [m] | nominal h [m] | leg length [m] | hips L, W [m] |"
        " step fwd [m] | CoP box [m] | plan (CPU) | full physics |"
    )
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        physics = "-"
        if "physics_termination" in r:
            physics = f"{r['physics_termination']}, error {r['physics_final_error_m']:.3f} m"
        plan = f"{'ok' if r['plan_success'] and r['plan_check_ok'] else 'FAILED'}"
        lines.append(
            f"| {r['robot']} | {r['mass_kg']:.1f} | {r['reach_m']:.3f} |"
            f" {r['nominal_com_height']:.3f} |"
            f" {r['leg_length_min']:.3f}-{r['leg_length_max']:.3f} |"
            f" {r['hip_half_length']:.3f}, {r['hip_half_width']:.3f} |"
            f" {r['step_forward_min']:.3f}, {r['step_forward_max']:.3f} |"
            f" ±{r['cop_forward_max']:.3f} x ±{r['cop_lateral_max']:.3f} |"
            f" {plan}, {r['plan_cpu_s']:.2f} s | {physics} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robots", default=",".join(CATALOG), help="comma-separated models")
    parser.add_argument("--physics", action="store_true", help="also run full physics")
    parser.add_argument(
        "--screenshots", default=str(ROOT / "docs" / "robots"), help="folder for the PNGs"
    )
    parser.add_argument("--json", default=None, help="write the rows to this JSON file")
    args = parser.parse_args(argv)
    rows = []
    for model in args.robots.split(","):
        rows.append(bench_robot(model, physics=args.physics, shots=Path(args.screenshots) or None))
        print(f"{model}: done", file=sys.stderr)
    print(markdown(rows))
    if args.json:
        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(rows, indent=2) + "\n")
        os.replace(tmp, path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
