"""The reactive closed loop on the quadruped as a discrete MultibodyPlant with contact:

    plant --state--> StateEstimator --com_state--> (VectorFieldSystem, MpcSystem)
    MpcSystem --mpc_solution--> QuadrupedController --actuation--> plant
    plant --state--> QuadrupedController
    PerturbationSource --(PushSteps)--> disturbance_acceleration --> MultibodyPerturbation
        --applied_spatial_force--> plant

`add_multibody_loop` adds the plant side alone (plant, estimator, controller, push
converter), for driving the controller by other sources (a plan played back).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from pydrake.geometry import Meshcat, SceneGraph
from pydrake.multibody.meshcat import ContactVisualizer
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder

from drake_locomotion.diagrams.reactive_planner import (
    ClosedLoop,
    add_reactive_planner,
    add_run_loggers,
    connect_com_state,
)
from drake_locomotion.multibody_world import (
    add_multibody_quadruped,
    standing_com_offset,
    standing_positions_for_plan,
)
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.plan import Plan
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import Scenario
from drake_locomotion.systems.controller_gains import gains_for_plant, scenario_gains
from drake_locomotion.systems.perturbation import MultibodyPerturbation, PushSteps
from drake_locomotion.systems.quadruped_controller import ControllerGains, QuadrupedController
from drake_locomotion.systems.state_estimator import StateEstimator
from drake_locomotion.terrain import TerrainModel
from drake_locomotion.visualization.live import add_multibody_visualizers


@dataclass
class MultibodyLoop:
    """The systems `add_multibody_loop` added."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    model: ModelInstanceIndex
    estimator: StateEstimator
    controller: QuadrupedController
    perturbation: MultibodyPerturbation


def add_multibody_loop(
    builder: DiagramBuilder,
    scenario: Scenario,
    terrain: TerrainModel | None = None,
    *,
    gains: ControllerGains | None = None,
    obstacles_collide: bool = True,
) -> MultibodyLoop:
    """Adds the plant (`multibody_world.add_multibody_quadruped`), the estimator, the
    controller and the push converter, and wires plant → estimator, plant → controller
    → plant, perturbation → plant. Left for the caller: the controller's
    `mpc_solution` input, the perturbation's `disturbance_acceleration` input, and the
    estimator's `com_state` output. `terrain`: the run's TerrainModel (built if None)."""
    terrain = terrain or TerrainModel(scenario.terrain)
    plant, scene_graph, model = add_multibody_quadruped(
        builder, scenario, terrain=terrain, obstacles_collide=obstacles_collide
    )
    offset = standing_com_offset(plant)
    gains = scenario_gains(scenario, gains or gains_for_plant(plant))
    estimator = builder.AddNamedSystem(
        "state_estimator", StateEstimator(plant, com_height_offset=offset)
    )
    controller = builder.AddNamedSystem(
        "quadruped_controller",
        QuadrupedController(
            plant,
            scenario.robot,
            terrain,
            obstacles=scenario.obstacles,
            swing_height=scenario.simulation.swing_height,
            gains=gains,
            com_height_offset=offset,
            period=scenario.simulation.controller_period,
        ),
    )
    perturbation = builder.AddNamedSystem("multibody_perturbation", MultibodyPerturbation(plant))
    builder.Connect(plant.get_state_output_port(), estimator.plant_state_input)
    builder.Connect(plant.get_state_output_port(), controller.plant_state_input)
    builder.Connect(controller.actuation_output, plant.get_actuation_input_port())
    builder.Connect(perturbation.applied_force_output, plant.get_applied_spatial_force_input_port())
    return MultibodyLoop(plant, scene_graph, model, estimator, controller, perturbation)


@dataclass
class MultibodyDiagram(ClosedLoop):
    """The built full-physics loop (`ClosedLoop`: its recorder is the robot's
    MeshcatVisualizer) and its plant side."""

    loop: MultibodyLoop | None = None
    # With a meshcat: the ContactVisualizer of the plant's contact forces.
    contact_visualizer: ContactVisualizer | None = None


def build_multibody_diagram(
    scenario: Scenario,
    plan: Plan,
    terrain: TerrainModel,
    meshcat: Meshcat | None = None,
    *,
    mpc: Mpc | None = None,
    planner: Callable = plan_long_term,
    gains: ControllerGains | None = None,
    obstacles_collide: bool = True,
    measured_footholds: bool = True,
) -> MultibodyDiagram:
    """The reactive loop of the paper on the multibody robot (see the module
    docstring). The plant's default state stands the robot where the plan starts
    (`standing_positions_for_plan`). With a `meshcat` (the caller's) the robot and its
    contact forces are drawn (`visualization.live.add_multibody_visualizers`, every
    `simulation.visualizer_publish_period`). `mpc`,
    `planner`: as in `add_reactive_planner`; `obstacles_collide`: see
    `add_multibody_quadruped`; `terrain`: the run's TerrainModel; `measured_footholds`:
    the MPC replaces its foothold of the step in stance by the feet's (the controller's
    `measured_foothold` output)."""
    builder = DiagramBuilder()
    loop = add_multibody_loop(
        builder, scenario, terrain, gains=gains, obstacles_collide=obstacles_collide
    )
    loop.plant.SetDefaultPositions(standing_positions_for_plan(loop.plant, plan, scenario, terrain))
    reactive = add_reactive_planner(builder, scenario, plan, mpc=mpc, planner=planner)
    com_state = loop.estimator.com_state_output
    connect_com_state(builder, com_state, reactive)
    builder.Connect(reactive.mpc.GetOutputPort("mpc_solution"), loop.controller.mpc_solution_input)
    if measured_footholds:
        builder.Connect(
            loop.controller.measured_foothold_output,
            reactive.mpc.GetInputPort("measured_foothold"),
        )
    # The pushes switched at the plant's steps (PushSteps), not computed at every step.
    pushes = builder.AddNamedSystem(
        "push_steps", PushSteps(reactive.pushes, loop.plant.time_step())
    )
    builder.Connect(pushes.disturbance_output, loop.perturbation.disturbance_input)
    loggers = add_run_loggers(builder, com_state, reactive)
    visualizer = contact = None
    if meshcat is not None:
        visualizer, contact = add_multibody_visualizers(
            builder,
            loop.scene_graph,
            loop.plant,
            meshcat,
            publish_period=scenario.simulation.visualizer_publish_period,
        )
    diagram = builder.Build()
    diagram.set_name("multibody_locomotion")
    return MultibodyDiagram(diagram, reactive, loggers, visualizer, loop, contact)
