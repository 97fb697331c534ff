"""A picture of the multibody quadruped in a jump: runs a scenario's reactive loop under
full physics (`build_multibody_diagram`, drawn in a local Meshcat) to the apex of one
of its flights, writes the scene at that instant as a self-contained HTML replay and
renders it in headless Chromium (`visualization.screenshot`).

Example:
  python benchmarks/jump_screenshot.py --scenario jump_slope --flight 0 \\
      --output docs/multibody/jump_slope_replay.png
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator

from drake_locomotion.diagrams.multibody import build_multibody_diagram
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.terrain import TerrainModel
from drake_locomotion.visualization.live import draw_run_scene, hide_plant_world_geometry
from drake_locomotion.visualization.meshcat_draw import write_static_html
from drake_locomotion.visualization.screenshot import chromium_path, replay_screenshot

ROOT = Path(__file__).resolve().parents[1]


def flight_apex_time(plan, flight: int) -> float:
    """The time of the plan's CoM apex in flight `flight` (0-based) [s]."""
    sos = np.asarray(plan.step_of_sample)
    starts = [k for k in range(len(sos)) if sos[k] < 0 and (k == 0 or sos[k - 1] >= 0)]
    if flight >= len(starts):
        raise ValueError(f"the plan has {len(starts)} flights")
    k = starts[flight]
    vz = float(plan.com_velocity[k][2])
    return float(plan.times[k]) + max(vz, 0.0) / 9.81


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="jump_slope", help="scenario file in scenarios/")
    parser.add_argument("--flight", type=int, default=0, help="which flight (0-based)")
    parser.add_argument("--output", default="outputs/jump_replay.png", help="PNG to write")
    parser.add_argument("--html", default=None, help="also keep the HTML replay here")
    args = parser.parse_args(argv)
    if chromium_path() is None:
        print("error: chromium not installed (apt-get install chromium)", file=sys.stderr)
        return 2
    scenario = load_scenario(ROOT / "scenarios" / f"{args.scenario}.yaml")
    sim = dataclasses.replace(scenario.simulation, plant="multibody")
    scenario = dataclasses.replace(scenario, simulation=sim)
    plan = plan_long_term(scenario, name=args.scenario).plan
    try:
        t_apex = flight_apex_time(plan, args.flight)
    except ValueError as e:
        print(f"error: --flight: {e}", file=sys.stderr)
        return 2
    terrain = TerrainModel(scenario.terrain)
    meshcat = Meshcat(MeshcatParams(host="localhost"))
    draw_run_scene(meshcat, scenario, plan)
    built = build_multibody_diagram(scenario, plan, terrain, meshcat)
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    hide_plant_world_geometry(meshcat, built.loop.plant, built.loop.scene_graph)
    simulator.AdvanceTo(t_apex)
    built.diagram.ForcedPublish(simulator.get_context())
    c = built.loop.plant.CalcCenterOfMassPositionInWorld(
        built.loop.plant.GetMyContextFromRoot(simulator.get_context())
    )
    target = np.array([c[0], c[1], float(terrain.height(c[0], c[1])) + 0.3])
    meshcat.SetCameraPose(target + np.array([0.4, -2.0, 0.5]), target)
    with tempfile.TemporaryDirectory() as tmp:
        html = write_static_html(meshcat, Path(args.html or Path(tmp) / "jump.html"))
        out = Path(args.output)
        out.parent.mkdir(parents=True, exist_ok=True)
        log = replay_screenshot(html, out)
    if not out.is_file():
        print(f"error: chromium wrote no screenshot: {log[-300:]}", file=sys.stderr)
        return 1
    print(f"t = {t_apex:.3f} s, CoM at {np.round(c, 3).tolist()}; wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
