"""What the MultibodyPlant's step costs at a fixed state of a full-physics run, and what
two geometry cuts that keep the physics would save: the robot's visual geometry removed
from SceneGraph (`no_visual`: nothing draws in a benchmark run, but SceneGraph updates
every geometry's pose at every step), and the foot spheres' pairs among themselves
filtered (`foot_filter`: the feet never touch each other; only their pairs with the
ground are left as collision candidates).

The reactive loop of apps/simulate.py (`build_multibody_diagram`) is built with the
variant and simulated to each of `--times`; there the plant's state is set again (which
invalidates its caches: the cost of that call is timed apart and subtracted) and its
step (`CalcForcedUnrestrictedUpdate`: SAP's contact problem and solve, the point-pair
query, the sampled output ports' reaction forces) is repeated `--steps` times, best of
`--repeats` rounds, CPU time. With `--output F` the variant's torques, measured
footholds and plant states of a `--duration` run are written as
`multibody_torques.py --output` writes them (compare with its `--compare`). Nothing is
asserted.

Examples:
  python benchmarks/plant_step_probe.py --variants default,no_visual,foot_filter
  python benchmarks/plant_step_probe.py --variants no_visual --output /tmp/nv.npz --duration 6

Prints the geometry counts (all, proximity, collision candidates) per variant and the
plant's step in us at each time, with the point-pair query alone.
"""

from __future__ import annotations

import argparse
import contextlib
import time
from pathlib import Path

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet, Role
from pydrake.systems.analysis import Simulator

import drake_locomotion
import drake_locomotion.diagrams.multibody as multibody_diagrams
from drake_locomotion.diagrams.multibody import build_multibody_diagram
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.robots.description import load_description
from drake_locomotion.scenario import load_scenario
from drake_locomotion.terrain import TerrainModel

ROOT = Path(drake_locomotion.__file__).resolve().parents[1]
VARIANTS = ("default", "no_visual", "foot_filter", "both")
# The geometry counts of the last plant built: (all, proximity, candidate pairs).
COUNTS: dict[str, tuple] = {}


def _cut(variant: str, scenario, plant, scene_graph, model) -> None:
    """Applies `variant`'s geometry cut to a finalized plant's SceneGraph model."""
    inspector = scene_graph.model_inspector()
    if variant in ("no_visual", "both"):
        for index in plant.GetBodyIndices(model):
            for geometry_id in plant.GetVisualGeometriesForBody(plant.get_body(index)):
                if inspector.GetProximityProperties(geometry_id) is None:
                    scene_graph.RemoveGeometry(plant.get_source_id(), geometry_id)
    if variant in ("foot_filter", "both"):
        feet = [
            g
            for name in load_description(scenario.robot.model).foot_bodies
            for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name, model))
        ]
        declaration = CollisionFilterDeclaration().ExcludeWithin(GeometrySet(feet))
        scene_graph.collision_filter_manager().Apply(declaration)
    COUNTS[variant] = (
        inspector.num_geometries(),
        inspector.NumGeometriesWithRole(Role.kProximity),
        len(inspector.GetCollisionCandidates()),
    )


@contextlib.contextmanager
def patched(variant: str):
    """`build_multibody_diagram` adds the plant with `variant`'s cut while active."""
    add = multibody_diagrams.add_multibody_quadruped

    def add_cut(builder, scenario, **kwargs):
        plant, scene_graph, model = add(builder, scenario, **kwargs)
        _cut(variant, scenario, plant, scene_graph, model)
        return plant, scene_graph, model

    multibody_diagrams.add_multibody_quadruped = add_cut
    try:
        yield
    finally:
        multibody_diagrams.add_multibody_quadruped = add


def _best(fn, steps: int, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.process_time()
        for _ in range(steps):
            fn()
        best = min(best, (time.process_time() - start) / steps)
    return best


def _step_us(plant, ctx, steps: int, repeats: int) -> tuple[float, float]:
    """(step, point-pair query) [us] at `ctx`'s state, the state reset's cost taken off."""
    x = plant.GetPositionsAndVelocities(ctx).copy()
    scratch = plant.CreateDefaultContext()  # holds the step's output state
    state = scratch.get_mutable_state()
    query_port = plant.get_geometry_query_input_port()

    def reset():
        plant.SetPositionsAndVelocities(ctx, x)

    def step():
        reset()
        plant.CalcForcedUnrestrictedUpdate(ctx, state)

    def query():
        reset()
        query_port.Eval(ctx).ComputePointPairPenetration()

    base = _best(reset, steps, repeats)
    return 1e6 * (_best(step, steps, repeats) - base), 1e6 * (_best(query, steps, repeats) - base)


def step_times(scenario, plan, variant: str, times, steps: int, repeats: int) -> list:
    """(t, step us, point-pair query us) of `variant` at each of `times`."""
    with patched(variant):
        built = build_multibody_diagram(scenario, plan, TerrainModel(scenario.terrain))
    plant = built.loop.plant
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    out = []
    for t in times:
        simulator.AdvanceTo(t)
        ctx = plant.GetMyContextFromRoot(simulator.get_context())
        out.append((t, *_step_us(plant, ctx, steps, repeats)))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="push_recovery", help="scenario file in scenarios/")
    parser.add_argument("--variants", default="default,no_visual", help=", ".join(VARIANTS))
    parser.add_argument("--times", default="1.0,2.5", help="simulated times [s] of the states")
    parser.add_argument("--steps", type=int, default=300, help="steps per round")
    parser.add_argument("--repeats", type=int, default=5, help="rounds (the best is kept)")
    parser.add_argument("--output", default=None, help="write the variant's torques (.npz)")
    parser.add_argument("--duration", type=float, default=6.0, help="the --output run [s]")
    args = parser.parse_args(argv)
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    if any(v not in VARIANTS for v in variants):
        parser.error(f"--variants: each of {', '.join(VARIANTS)}")
    scenario = load_scenario(ROOT / "scenarios" / f"{args.scenario}.yaml")
    if args.output:
        if len(variants) != 1:
            parser.error("--output takes one variant")
        import multibody_torques  # benchmarks/ is the script's directory

        with patched(variants[0]):
            out = multibody_torques.record(args.scenario, args.duration)
        np.savez(args.output, **out)
        print(
            f"{variants[0]}: {len(out['time'])} ticks, CPU {float(out['cpu_s']):.2f} s, "
            f"geometries {COUNTS[variants[0]]} -> {args.output}"
        )
        return 0
    plan = plan_long_term(scenario, name=args.scenario).plan
    times = [float(s) for s in args.times.split(",") if s.strip()]
    for variant in variants:
        rows = step_times(scenario, plan, variant, times, args.steps, args.repeats)
        n_all, n_proximity, n_pairs = COUNTS[variant]
        print(
            f"{variant}: geometries {n_all}, proximity {n_proximity}, "
            f"collision candidates {n_pairs}"
        )
        for t, step_us, query_us in rows:
            print(f"  t = {t:.2f} s: step {step_us:6.1f} us, point-pair query {query_us:5.1f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
