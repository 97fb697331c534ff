"""The contact forces of the multibody quadruped against the plan's ground reaction
force in a jump: runs a scenario's reactive loop under full physics
(`build_multibody_diagram`) for `--duration` seconds, records the plant's contact
forces on the feet every plant step, and plots their sum (x and z) with the long-term
plan's GRF f = m (c̈ - g), the stance QP's commanded sum, and the flights (all four
feet off the ground) shaded. Writes the PNG and prints the figures of each flight.

Example:
  python benchmarks/jump_forces.py --scenario jump_slope --duration 1.6 \\
      --output docs/multibody/jump_slope_forces.png
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_locomotion.diagrams.multibody import build_multibody_diagram
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.quadruped import LEG_NAMES
from drake_locomotion.scenario import load_scenario
from drake_locomotion.terrain import TerrainModel

ROOT = Path(__file__).resolve().parents[1]


def foot_forces(plant, context, feet: dict) -> np.ndarray:
    """Contact force on each foot (4, 3), world frame [N]."""
    out = np.zeros((4, 3))
    results = plant.get_contact_results_output_port().Eval(context)
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        f = info.contact_force()  # on body B
        if info.bodyB_index() in feet:
            out[feet[info.bodyB_index()]] += f
        if info.bodyA_index() in feet:
            out[feet[info.bodyA_index()]] -= f
    return out


def record(scenario, plan, duration: float, step: float):
    """Simulates the loop; returns times, contact forces (T, 4, 3), commanded forces."""
    terrain = TerrainModel(scenario.terrain)
    built = build_multibody_diagram(scenario, plan, terrain)
    loop = built.loop
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    plant_context = loop.plant.GetMyContextFromRoot(context)
    feet = {
        loop.plant.GetBodyByName(f"{leg}_foot", loop.model).index(): i
        for i, leg in enumerate(LEG_NAMES)
    }
    simulator.Initialize()
    times, forces, commanded = [], [], []
    t = 0.0
    while t < duration - 1e-9:
        t = min(t + step, duration)
        simulator.AdvanceTo(t)
        times.append(t)
        forces.append(foot_forces(loop.plant, plant_context, feet))
        commanded.append(loop.controller.last_grf.copy())
    return np.array(times), np.array(forces), np.array(commanded)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="jump_slope", help="scenario file in scenarios/")
    parser.add_argument("--duration", type=float, default=1.6, help="simulated time [s]")
    parser.add_argument("--output", default="outputs/jump_forces.png", help="PNG to write")
    args = parser.parse_args(argv)
    if not args.duration > 0.0:
        parser.error("--duration must be > 0")
    scenario = load_scenario(
        ROOT / "scenarios" / f"{args.scenario}.yaml",
        scenario_text="{simulation: {plant: multibody}}",
    )
    plan = plan_long_term(scenario, name=args.scenario).plan
    step = scenario.simulation.multibody_time_step
    times, forces, commanded = record(scenario, plan, args.duration, step)
    total = forces.sum(axis=1)
    m = scenario.robot.mass
    grf = np.array([m * (plan.sample(min(t, plan.duration))[2] - GRAVITY) for t in times])
    airborne = np.all(np.linalg.norm(forces, axis=2) < 1e-6, axis=1)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax, i, label in ((axes[0], 2, "vertical"), (axes[1], 0, "forward (x)")):
        ax.plot(times, grf[:, i], "k--", lw=1.5, label="plan GRF m (c̈ - g)")
        ax.plot(times, commanded.sum(axis=1)[:, i], color="tab:orange", lw=1, label="stance QP")
        ax.plot(times, total[:, i], color="tab:blue", lw=1, label="plant contact forces")
        ax.fill_between(
            times,
            0,
            1,
            where=airborne,
            transform=ax.get_xaxis_transform(),
            color="0.9",
            label="airborne (all four feet)",
        )
        ax.set_ylabel(f"{label} force [N]")
        ax.grid(alpha=0.3)
    axes[0].set_ylim(-100, 1600)
    axes[1].set_ylim(-400, 600)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[1].set_xlabel("t [s]")
    fig.suptitle(f"{args.scenario} under full physics: contact forces against the plan's GRF")
    fig.tight_layout()
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
