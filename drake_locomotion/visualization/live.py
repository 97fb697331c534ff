"""Everything a run draws on the caller's Meshcat while it runs, and its prefixes: the
scene (environment, long-term plan, camera), the CoM sphere, the MPC's horizon, the
quadruped posed from the current plan (point-mass runs), the multibody robot and its
contact forces, and after the run the reactive path added to the recording.

Nothing here starts a Meshcat server: every function takes the caller's `meshcat`.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    Cylinder,
    Meshcat,
    MeshcatAnimation,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder, LeafSystem, OutputPort
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from drake_locomotion.planning.plan import Plan
from drake_locomotion.quadruped import LegIk, add_quadruped
from drake_locomotion.robots.description import load_description
from drake_locomotion.scenario import Scenario
from drake_locomotion.systems.robot_poser import RobotPoser
from drake_locomotion.terrain import TerrainModel
from drake_locomotion.visualization.meshcat_draw import (
    FOOTHOLD_RGBA,
    LEG_RGBA,
    draw_environment,
    draw_plan,
    set_camera,
)

# Meshcat prefixes: the long-term plan (and the one re-planned during the run), the
# reactive run, the robot model (every MeshcatVisualizer of the quadruped), the contact
# force arrows of a multibody run, and the MPC's current horizon.
LONG_TERM_PREFIX = "long_term"
REPLANNED_PREFIX = "long_term_replanned"
REACTIVE_PREFIX = "reactive"
ROBOT_MODEL_PREFIX = "robot_model"
CONTACT_FORCES_PREFIX = "contact_forces"
MPC_HORIZON_PREFIX = "mpc_horizon"
# Colours: long-term plan black (as in the paper's Fig. 10), re-planned blue, reactive
# run red, the MPC's horizon orange and its CoP magenta.
LONG_TERM_RGBA = Rgba(0.1, 0.1, 0.1, 1.0)
REPLANNED_RGBA = Rgba(0.2, 0.2, 0.8, 1.0)
REACTIVE_RGBA = Rgba(0.9, 0.0, 0.0, 1.0)
HORIZON_RGBA = Rgba(1.0, 0.55, 0.0, 1.0)
HORIZON_FOOTHOLD_RGBA = Rgba(1.0, 0.55, 0.0, 0.9)
HORIZON_COP_RGBA = Rgba(0.9, 0.1, 0.8, 1.0)
# CoM sphere radius [m], leg radius [m] and foothold sphere radius [m] of the run.
COM_RADIUS = 0.05
LEG_RADIUS = 0.01
FOOTHOLD_RADIUS = 0.025
# Length of a contact force arrow per newton [m/N] (standing on two feet, ~0.2 m).
CONTACT_ARROW_METERS_PER_NEWTON = 1e-3


def draw_run_scene(meshcat: Meshcat, scenario: Scenario, plan: Plan) -> None:
    """The scene a run starts in: the environment, the long-term plan (black, under
    LONG_TERM_PREFIX) and the camera pointed at its path."""
    draw_environment(meshcat, scenario)
    draw_plan(meshcat, plan, prefix=LONG_TERM_PREFIX, color=LONG_TERM_RGBA)
    set_camera(meshcat, plan)


class ComMeshcatPublisher(LeafSystem):
    """Moves a CoM sphere in Meshcat every `period` [s] (the live view).

    Input ports:
        com_state (6): (c, ċ) [m, m/s].
    """

    def __init__(self, meshcat: Meshcat, period: float, path: str = f"{REACTIVE_PREFIX}/com"):
        super().__init__()
        self._meshcat = meshcat
        self._path = path
        self.com_state_input = self.DeclareVectorInputPort(name="com_state", size=6)
        self.DeclarePeriodicPublishEvent(period_sec=period, offset_sec=0.0, publish=self._move)
        meshcat.SetObject(path, Sphere(COM_RADIUS), REACTIVE_RGBA)

    def _move(self, context) -> None:
        c = self.com_state_input.Eval(context)[:3]
        self._meshcat.SetTransform(self._path, RigidTransform(c))


class MpcHorizonPublisher(LeafSystem):
    """Draws the MPC's current horizon in Meshcat every `period` [s] (live view): the
    predicted CoM path, the footholds of the steps in the horizon and the CoP of the
    interval being applied.

    Input ports:
        mpc_solution (abstract MpcSolution).
    """

    def __init__(
        self,
        meshcat: Meshcat,
        period: float,
        prefix: str = MPC_HORIZON_PREFIX,
        max_steps: int = 6,
    ):
        super().__init__()
        self._meshcat, self._prefix, self._max_steps = meshcat, prefix, max_steps
        self.mpc_solution_input = self.DeclareAbstractInputPort(
            name="mpc_solution", model_value=AbstractValue.Make(None)
        )
        for i in range(max_steps):
            meshcat.SetObject(f"{prefix}/footholds/{i}", Sphere(0.03), HORIZON_FOOTHOLD_RGBA)
            meshcat.SetProperty(f"{prefix}/footholds/{i}", "visible", False)
        meshcat.SetObject(f"{prefix}/cop", Sphere(0.02), HORIZON_COP_RGBA)
        self.DeclarePeriodicPublishEvent(period_sec=period, offset_sec=0.0, publish=self._draw)

    def _draw(self, context) -> None:
        solution = self.mpc_solution_input.Eval(context)
        if solution is None:
            return
        horizon = solution.horizon
        m = self._meshcat
        path = np.asfortranarray(horizon.com_position.T)
        m.SetLine(f"{self._prefix}/com_path", path, 3.0, HORIZON_RGBA)
        for i in range(self._max_steps):
            path = f"{self._prefix}/footholds/{i}"
            visible = i < len(horizon.footholds)
            m.SetProperty(path, "visible", visible)
            if visible:
                m.SetTransform(path, RigidTransform(horizon.footholds[i]))
        cop = horizon.cop()[0]
        finite = bool(np.all(np.isfinite(cop)))
        m.SetProperty(f"{self._prefix}/cop", "visible", finite)
        if finite:
            m.SetTransform(f"{self._prefix}/cop", RigidTransform(cop))


def add_point_mass_views(
    builder: DiagramBuilder,
    com_state: OutputPort,
    mpc_solution: OutputPort,
    scenario: Scenario,
    terrain: TerrainModel,
    meshcat: Meshcat,
    period: float,
) -> MeshcatVisualizer:
    """The live views of a point-mass run, publishing every `period` [s]: the CoM
    sphere, the MPC's horizon and the quadruped posed from the current plan
    (`add_robot_view`). Returns the robot's visualizer (for recording)."""
    com = builder.AddNamedSystem("com_meshcat", ComMeshcatPublisher(meshcat, period))
    builder.Connect(com_state, com.com_state_input)
    visualizer = add_robot_view(
        builder, com_state, mpc_solution, scenario, terrain, meshcat, period
    )
    horizon = builder.AddNamedSystem("mpc_horizon_meshcat", MpcHorizonPublisher(meshcat, period))
    builder.Connect(mpc_solution, horizon.mpc_solution_input)
    return visualizer


def add_robot_view(
    builder: DiagramBuilder,
    com_state: OutputPort,
    mpc_solution: OutputPort,
    scenario: Scenario,
    terrain: TerrainModel,
    meshcat: Meshcat,
    period: float,
) -> MeshcatVisualizer:
    """Adds a RobotPoser on the given ports, its kinematic quadruped plant registered
    with a SceneGraph of its own, a MultibodyPositionToGeometryPose and a
    MeshcatVisualizer (ROBOT_MODEL_PREFIX, publishing every `period` [s]), so that the
    robot is posed from the current plan at every publish. The poser's IK owns the
    plant. Returns the visualizer (for recording)."""
    scene_graph = builder.AddNamedSystem("robot_view_scene_graph", SceneGraph())
    plant = MultibodyPlant(0.0)
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    add_quadruped(plant, description=load_description(scenario.robot.model))
    plant.Finalize()
    poser = builder.AddNamedSystem(
        "robot_poser",
        RobotPoser(
            scenario.robot, terrain, scenario.simulation.swing_height, period, ik=LegIk(plant)
        ),
    )
    builder.Connect(com_state, poser.com_state_input)
    builder.Connect(mpc_solution, poser.mpc_solution_input)
    to_pose = builder.AddNamedSystem("robot_view_pose", MultibodyPositionToGeometryPose(plant))
    builder.Connect(poser.q_output, to_pose.get_input_port())
    builder.Connect(
        to_pose.get_output_port(), scene_graph.get_source_pose_port(plant.get_source_id())
    )
    params = MeshcatVisualizerParams()
    params.prefix = ROBOT_MODEL_PREFIX
    params.publish_period = period
    return MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)


def add_multibody_visualizers(
    builder: DiagramBuilder,
    scene_graph: SceneGraph,
    plant: MultibodyPlant,
    meshcat: Meshcat,
    *,
    publish_period: float,
) -> tuple[MeshcatVisualizer, ContactVisualizer]:
    """Adds a MeshcatVisualizer of the plant's SceneGraph (illustration role, prefix
    ROBOT_MODEL_PREFIX) and a ContactVisualizer drawing each contact force as a green
    arrow (prefix CONTACT_FORCES_PREFIX, CONTACT_ARROW_METERS_PER_NEWTON), both
    publishing every `publish_period` [s] (`simulation.visualizer_publish_period`:
    publishing at the plant's 1 kHz would make a 10 s replay of 10 000 frames). Meshcat
    shows no HalfSpace: on flat ground the ground drawn is `draw_run_scene`'s."""
    params = MeshcatVisualizerParams()
    params.role = Role.kIllustration
    params.prefix = ROBOT_MODEL_PREFIX
    params.publish_period = publish_period
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    contact_params = ContactVisualizerParams()
    contact_params.prefix = CONTACT_FORCES_PREFIX
    contact_params.publish_period = publish_period
    contact_params.newtons_per_meter = 1.0 / CONTACT_ARROW_METERS_PER_NEWTON
    contact_params.radius = 0.012
    contact_params.force_threshold = 1.0
    contact = ContactVisualizer.AddToBuilder(builder, plant, meshcat, contact_params)
    return visualizer, contact


def hide_plant_world_geometry(
    meshcat: Meshcat, plant: MultibodyPlant, scene_graph: SceneGraph
) -> None:
    """Hides the plant's own drawing of the ground and obstacles (world-body
    illustration geometry), which `draw_run_scene` draws already: two coincident
    surfaces flicker. Call after the visualizer's first publish."""
    inspector = scene_graph.model_inspector()
    for geometry_id in plant.GetVisualGeometriesForBody(plant.world_body()):
        name = inspector.GetName(geometry_id).split("::")[-1]
        path = f"{ROBOT_MODEL_PREFIX}/{name}"
        if meshcat.HasPath(path):
            meshcat.SetProperty(path, "visible", False)


def draw_run(
    meshcat: Meshcat, run, dt: float, animation: MeshcatAnimation | None = None
) -> MeshcatAnimation:
    """Draws a RunResult `run`: the reactive CoM path (red line) and footholds (green)
    under REACTIVE_PREFIX, the final long-term plan if it was re-planned, and sets an
    animation at 1/dt frames per second: the CoM sphere, each foothold shown from its
    first use, and the leg from the supporting foothold to the CoM. Returns the
    animation.

    With an `animation` (e.g. a MeshcatVisualizer's recording) the key frames are added
    to it instead, at its own frame rate (log sample k at frame round(t_k fps)), and it
    is not handed to Meshcat: the caller publishes it."""
    meshcat.SetLine(
        f"{REACTIVE_PREFIX}/com_path", np.asfortranarray(run.com_position.T), 3.0, REACTIVE_RGBA
    )
    if run.replans:
        draw_plan(meshcat, run.final_plan, prefix=REPLANNED_PREFIX, color=REPLANNED_RGBA)
    if animation is None:
        anim = MeshcatAnimation(frames_per_second=1.0 / dt)
        frames = np.arange(len(run.times))
    else:
        anim = animation
        frames = np.rint(np.asarray(run.times) * anim.frames_per_second()).astype(int)
    com_path, leg_path = f"{REACTIVE_PREFIX}/com", f"{REACTIVE_PREFIX}/leg"
    meshcat.SetObject(com_path, Sphere(COM_RADIUS), REACTIVE_RGBA)
    meshcat.SetObject(f"{leg_path}/cylinder", Cylinder(LEG_RADIUS, 1.0), LEG_RGBA)
    first_use = {}
    for k, i in enumerate(run.support):
        if i >= 0:
            first_use.setdefault(int(i), int(frames[k]))
    for j, p in enumerate(run.footholds):
        path = f"{REACTIVE_PREFIX}/footholds/{j}"
        meshcat.SetObject(path, Sphere(FOOTHOLD_RADIUS), FOOTHOLD_RGBA)
        meshcat.SetTransform(path, RigidTransform(p))
        anim.SetProperty(0, path, "visible", first_use.get(j, 0) == 0)
        anim.SetProperty(first_use.get(j, 0), path, "visible", True)
    for k, c in enumerate(run.com_position):
        frame = int(frames[k])
        anim.SetTransform(frame, com_path, RigidTransform(c))
        i = int(run.support[k])
        anim.SetProperty(frame, leg_path, "visible", i >= 0)
        if i >= 0:
            pose, length = _leg_pose(run.footholds[i], c)
            anim.SetTransform(frame, leg_path, pose)
            anim.SetProperty(frame, leg_path, "scale", [1.0, 1.0, length])
    if animation is None:
        meshcat.SetAnimation(anim)
    return anim


def _leg_pose(foot: np.ndarray, com: np.ndarray) -> tuple[RigidTransform, float]:
    """The pose that puts a unit-length cylinder (axis z, centred) at the midpoint of
    the leg r = com - foot with z along r, and the z scale |r| that stretches it."""
    r = com - foot
    length = float(np.linalg.norm(r))
    R = RotationMatrix.MakeFromOneVector(r / max(length, 1e-9), 2)
    return RigidTransform(R, foot + 0.5 * r), length
