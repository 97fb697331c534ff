"""The reactive closed loop on the point mass of Eq. (1) as a Drake Diagram:

    PerturbationSource --disturbance_acceleration--> PointMassPlant
    PointMassPlant --com_state--> VectorFieldSystem --guidance--> MpcSystem
    PointMassPlant --com_state--> MpcSystem --force--> PointMassPlant

(`reactive_planner.add_reactive_planner` adds the plant-independent part). The Diagram
exports `com_state` and `mpc_solution`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from pydrake.geometry import Meshcat
from pydrake.systems.framework import DiagramBuilder

from drake_locomotion.diagrams.reactive_planner import (
    ClosedLoop,
    add_reactive_planner,
    add_run_loggers,
    connect_com_state,
)
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.plan import Plan
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import Scenario
from drake_locomotion.systems.point_mass_plant import PointMassPlant
from drake_locomotion.terrain import TerrainModel
from drake_locomotion.visualization.live import add_point_mass_views


@dataclass
class PointMassDiagram(ClosedLoop):
    """The built point-mass loop (`ClosedLoop`) and its plant."""

    plant: PointMassPlant | None = None


def build_point_mass_diagram(
    scenario: Scenario,
    plan: Plan,
    terrain: TerrainModel,
    meshcat: Meshcat | None = None,
    *,
    mpc: Mpc | None = None,
    planner: Callable = plan_long_term,
) -> PointMassDiagram:
    """The point-mass loop tracking the long-term `plan` from its first knot (see the
    module docstring; `mpc` and `planner` as in `add_reactive_planner`; `terrain`: the
    run's TerrainModel of `scenario.terrain`). With a `meshcat` (the caller's) the live
    views of `visualization.live.add_point_mass_views` are added."""
    builder = DiagramBuilder()
    reactive = add_reactive_planner(builder, scenario, plan, mpc=mpc, planner=planner)
    plant = builder.AddNamedSystem(
        "plant",
        PointMassPlant(
            scenario.robot.mass,
            initial_position=plan.com_position[0],
            initial_velocity=plan.com_velocity[0],
        ),
    )
    com_state = plant.GetOutputPort("com_state")
    builder.Connect(
        reactive.pushes.GetOutputPort("disturbance_acceleration"),
        plant.GetInputPort("disturbance_acceleration"),
    )
    connect_com_state(builder, com_state, reactive)
    builder.Connect(reactive.mpc.GetOutputPort("force"), plant.GetInputPort("force"))
    loggers = add_run_loggers(builder, com_state, reactive)
    recorder = None
    if meshcat is not None:
        mpc_solution = reactive.mpc.GetOutputPort("mpc_solution")
        recorder = add_point_mass_views(
            builder, com_state, mpc_solution, scenario, terrain, meshcat, reactive.dt
        )
    diagram = builder.Build()
    diagram.set_name("reactive_locomotion")
    return PointMassDiagram(diagram, reactive, loggers, recorder, plant)
