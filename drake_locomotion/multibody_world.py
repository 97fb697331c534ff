"""The multibody world of a full-physics run: the discrete MultibodyPlant holding the
quadruped, the ground f_terr(x, y) and the obstacle cylinders as contact geometry, and
the robot's standing posture (on flat ground, or where a plan starts).

The point-mass c of the planners vs. the multibody CoM. The planners put c at the hip
height (0.54 m, `Robot.nominal_com_height`), but this robot's legs carry 18 of its 40 kg,
so its true CoM stands ~8 cm below the hips. The StateEstimator and the
QuadrupedController therefore work with the point c = p_WCcm + h ẑ, h =
`com_height_offset` (by default `standing_com_offset`: torso height minus CoM height in
the standing posture). A constant offset leaves the point-mass dynamics m c̈ = f + m g
exact; only the moment of f about the true CoM changes a little (h ẑ × f), and the
attitude feedback takes it up. Pass 0.0 for the true CoM.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import (
    Box,
    Capsule,
    CollisionFilterDeclaration,
    Cylinder,
    GeometrySet,
    HalfSpace,
    ProximityProperties,
    RoleAssign,
    SceneGraph,
    SceneGraphConfig,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder

from drake_locomotion.foot_placement import feet_from_plan
from drake_locomotion.planning.plan import Plan
from drake_locomotion.point_mass import rotation_z
from drake_locomotion.quadruped import (
    FOOT_RADIUS,
    LOWER_LEG_LENGTH,
    UPPER_LEG_LENGTH,
    LegIk,
    add_quadruped,
    robot_in_plant,
)
from drake_locomotion.robots.catalog import BUILTIN
from drake_locomotion.robots.description import load_description
from drake_locomotion.scenario import Obstacle, Scenario, Terrain
from drake_locomotion.terrain import TerrainModel

# Contact model of the plant (MultibodyPlantConfig); its discrete contact
# approximation is `simulation.contact_approximation` (lagged by default).
CONTACT_MODEL = "point"
# Colours of the ground and of the obstacles (RGBA).
GROUND_COLOR = np.array([0.55, 0.6, 0.5, 1.0])
OBSTACLE_COLOR = np.array([0.8, 0.35, 0.2, 0.6])
# Half-extent of the ground boxes in x and y [m] and their thickness [m].
GROUND_HALF_EXTENT = 20.0
GROUND_THICKNESS = 1.0
# Height of a vertical cylinder obstacle [m] and length of a horizontal one [m].
VERTICAL_OBSTACLE_HEIGHT = 1.5
HORIZONTAL_OBSTACLE_LENGTH = 10.0


def add_multibody_quadruped(
    builder: DiagramBuilder,
    scenario: Scenario,
    *,
    terrain: TerrainModel | None = None,
    obstacles_collide: bool = True,
) -> tuple[MultibodyPlant, SceneGraph, ModelInstanceIndex]:
    """Adds a finalized discrete MultibodyPlant (`multibody_plant_config(scenario)`: time
    step `scenario.simulation.multibody_time_step`, point contact, the discrete
    contact approximation `scenario.simulation.contact_approximation`) holding the
    robot of `scenario.robot.model` in its standing posture and the scenario's ground
    and obstacles (collision and visual geometry; obstacles visual only when
    `obstacles_collide` is False), every contact with friction
    `scenario.robot.friction_coefficient`. Only the feet touch the ground (the built-in
    URDF gives the torso and legs no collision geometry; a real robot's is replaced by
    foot spheres, `robots.description`); with colliding obstacles the torso and legs
    touch the obstacles too (`add_body_obstacle_collision`). The long-term planner keeps
    the CoM and the supporting feet out of a vertical cylinder, but the straight swing
    path between two footholds can cross it: `QuadrupedController` bends the swing
    around it. `terrain`: the run's TerrainModel of `scenario.terrain` (built here if
    None). Returns (plant, scene_graph, model instance)."""
    plant, scene_graph = AddMultibodyPlant(
        multibody_plant_config(scenario), scene_graph_config(scenario), builder
    )
    description = load_description(scenario.robot.model)
    model = add_quadruped(plant, Parser(plant), description)
    mu = float(scenario.robot.friction_coefficient)
    friction = CoulombFriction(mu, mu)
    _set_foot_friction(plant, scene_graph, model, description.foot_bodies, friction)
    add_terrain_geometry(plant, scenario.terrain, friction)
    terrain = terrain or TerrainModel(scenario.terrain)
    obstacle_ids = [
        add_obstacle_geometry(
            plant, obstacle, terrain, friction, f"obstacle_{i}", collide=obstacles_collide
        )
        for i, obstacle in enumerate(scenario.obstacles)
    ]
    if obstacles_collide and obstacle_ids:
        add_body_obstacle_collision(
            plant, scene_graph, model, description.foot_bodies, obstacle_ids, friction
        )
    plant.Finalize()
    return plant, scene_graph, model


def multibody_plant_config(scenario: Scenario) -> MultibodyPlantConfig:
    """Drake's plant config of a multibody run: `simulation.multibody_time_step` [s],
    point contact, the discrete contact approximation
    `simulation.contact_approximation` (lagged, similar or tamsi)."""
    return MultibodyPlantConfig(
        time_step=scenario.simulation.multibody_time_step,
        contact_model=CONTACT_MODEL,
        discrete_contact_approximation=scenario.simulation.contact_approximation,
    )


def scene_graph_config(scenario: Scenario) -> SceneGraphConfig:
    """SceneGraph's config of a multibody run: its default proximity properties with the
    Hunt-Crossley dissipation `simulation.contact_dissipation` [s/m] (every geometry
    that sets none: all of them; SceneGraph's point stiffness 1e6 N/m stays)."""
    config = SceneGraphConfig()
    config.default_proximity_properties.hunt_crossley_dissipation = float(
        scenario.simulation.contact_dissipation
    )
    return config


def _set_foot_friction(plant, scene_graph, model, foot_bodies, friction: CoulombFriction) -> None:
    """Gives the feet the scenario's friction (the URDF has none), so that the combined
    friction of a foot on the ground is exactly μ."""
    inspector = scene_graph.model_inspector()
    for name in foot_bodies:
        body = plant.GetBodyByName(name, model)
        for geometry_id in plant.GetCollisionGeometriesForBody(body):
            props = ProximityProperties(inspector.GetProximityProperties(geometry_id))
            if props.HasProperty("material", "coulomb_friction"):
                props.UpdateProperty("material", "coulomb_friction", friction)
            else:
                props.AddProperty("material", "coulomb_friction", friction)
            scene_graph.AssignRole(plant.get_source_id(), geometry_id, props, RoleAssign.kReplace)


def _register(plant, X_WG: RigidTransform, shape, name: str, friction, color):
    """Registers `shape` on the world body as collision and visual geometry; returns
    the collision geometry's id."""
    world = plant.world_body()
    geometry_id = plant.RegisterCollisionGeometry(world, X_WG, shape, name, friction)
    plant.RegisterVisualGeometry(world, X_WG, shape, name, color)
    return geometry_id


def add_body_obstacle_collision(
    plant: MultibodyPlant,
    scene_graph: SceneGraph,
    model: ModelInstanceIndex,
    foot_bodies,
    obstacle_ids,
    friction: CoulombFriction,
) -> None:
    """Gives the robot's torso and legs collision geometry that touches the obstacle
    cylinders and nothing else: a copy of each body's drawn box, cylinder, capsule or
    sphere (a mesh is left out), filtered against every other geometry of the world
    (the ground) and of the robot. The feet keep their own spheres. So a torso that
    the plan does not keep out of a cylinder (Eq. 16 holds the CoM point only) meets
    it, as it would on a real robot, instead of passing through."""
    inspector = scene_graph.model_inspector()
    feet = set(foot_bodies)
    body_ids = []
    for index in plant.GetBodyIndices(model):
        body = plant.get_body(index)
        if body.name() in feet:
            continue
        for k, visual in enumerate(plant.GetVisualGeometriesForBody(body)):
            shape = inspector.GetShape(visual)
            if not isinstance(shape, Box | Cylinder | Capsule | Sphere):
                continue
            body_ids.append(
                plant.RegisterCollisionGeometry(
                    body,
                    inspector.GetPoseInFrame(visual),
                    shape,
                    f"{body.name()}_obstacle_collision_{k}",
                    friction,
                )
            )
    if not body_ids:
        return
    robot = [
        g
        for i in plant.GetBodyIndices(model)
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(i))
    ]
    world = plant.GetCollisionGeometriesForBody(plant.world_body())
    ground = [g for g in world if g not in set(obstacle_ids)]
    # The new geometry against the robot (feet included) and the ground only: the
    # feet's own contacts stay as they were.
    declaration = CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet(body_ids), GeometrySet(robot + ground)
    )
    scene_graph.collision_filter_manager().Apply(declaration)


def add_terrain_geometry(
    plant: MultibodyPlant, terrain: Terrain, friction: CoulombFriction
) -> None:
    """Registers the ground f_terr(x, y) on the world body: flat, a half-space at
    `terrain.height`; slope, a tilted box through (0, 0, height); step, two boxes meeting
    at x = step_x; height map, one box column per grid node, its top at the node's
    height (a staircase approximation of the bilinear surface)."""
    T = GROUND_THICKNESS
    E = GROUND_HALF_EXTENT
    if terrain.kind == "flat":
        X = RigidTransform([0.0, 0.0, terrain.height])
        _register(plant, X, HalfSpace(), "ground", friction, GROUND_COLOR)
    elif terrain.kind == "slope":
        angle = np.radians(terrain.slope_angle_deg)
        psi = np.radians(terrain.slope_direction_deg)
        # Rising along psi: pitch down about the local y axis by the slope angle.
        R = RotationMatrix(RollPitchYaw(0.0, -angle, psi))
        p_top = np.array([0.0, 0.0, terrain.height])
        p_center = p_top - R.col(2) * (T / 2)
        X = RigidTransform(R, p_center)
        _register(plant, X, Box(2 * E, 2 * E, T), "ground", friction, GROUND_COLOR)
    elif terrain.kind == "step":
        x0 = terrain.step_x
        low = terrain.height
        high = terrain.height + terrain.step_height
        for name, x_min, x_max, z in (("ground_low", -E, x0, low), ("ground_high", x0, E, high)):
            X = RigidTransform([(x_min + x_max) / 2, 0.0, z - T / 2])
            _register(plant, X, Box(x_max - x_min, 2 * E, T), name, friction, GROUND_COLOR)
    elif terrain.kind == "height_map":
        heights = np.asarray(terrain.map_heights, dtype=float)
        h = terrain.map_spacing
        x0, y0 = terrain.map_origin
        bottom = float(heights.min()) - T
        for i in range(heights.shape[0]):
            for j in range(heights.shape[1]):
                top = heights[i, j]
                X = RigidTransform([x0 + i * h, y0 + j * h, (top + bottom) / 2])
                shape = Box(h, h, top - bottom)
                _register(plant, X, shape, f"ground_{i}_{j}", friction, GROUND_COLOR)
    else:
        raise ValueError(f"unknown terrain kind '{terrain.kind}'")


def add_obstacle_geometry(
    plant: MultibodyPlant,
    obstacle: Obstacle,
    terrain: TerrainModel,
    friction: CoulombFriction,
    name: str,
    *,
    collide: bool = True,
):
    """Registers a cylinder obstacle (radius r_obs, without the security radius) on the
    world body: vertical, standing on the terrain at (P^x, P^y),
    `VERTICAL_OBSTACLE_HEIGHT` tall; horizontal, its axis along y through (P^x, P^z),
    `HORIZONTAL_OBSTACLE_LENGTH` long, centred on y = 0. Returns its collision
    geometry's id (None when it does not collide)."""
    px, p2 = (float(v) for v in obstacle.center)
    if obstacle.kind == "vertical":
        base = float(terrain.height(px, p2))
        X = RigidTransform([px, p2, base + VERTICAL_OBSTACLE_HEIGHT / 2])
        shape = Cylinder(obstacle.radius, VERTICAL_OBSTACLE_HEIGHT)
    else:
        X = RigidTransform(RotationMatrix.MakeXRotation(np.pi / 2), [px, 0.0, p2])
        shape = Cylinder(obstacle.radius, HORIZONTAL_OBSTACLE_LENGTH)
    if collide:
        return _register(plant, X, shape, name, friction, OBSTACLE_COLOR)
    plant.RegisterVisualGeometry(plant.world_body(), X, shape, name, OBSTACLE_COLOR)
    return None


def standing_com_offset(plant: MultibodyPlant) -> float:
    """Height of the torso origin above the whole robot's CoM in the plant's default
    (standing) posture [m] (~0.08 m on the built-in model): the default
    `com_height_offset`."""
    context = plant.CreateDefaultContext()
    torso = robot_in_plant(plant).base
    p_torso = plant.EvalBodyPoseInWorld(context, torso).translation()
    return float(p_torso[2] - plant.CalcCenterOfMassPositionInWorld(context)[2])


def _leg_angles(px: float, pz: float) -> tuple[float, float]:
    """(hip_fe, knee) [rad] that put the foot sphere's centre at (px, pz) from the hip
    in the leg's sagittal plane (x forward, z up), knee backward."""
    l1, l2 = UPPER_LEG_LENGTH, LOWER_LEG_LENGTH
    d2 = px * px + pz * pz
    cos_knee = np.clip((d2 - l1 * l1 - l2 * l2) / (2 * l1 * l2), -1.0, 1.0)
    knee = -float(np.arccos(cos_knee))
    beta = np.arctan2(l2 * np.sin(knee), l1 + l2 * np.cos(knee))
    return float(np.arctan2(-px, -pz) - beta), knee


def standing_positions(
    plant: MultibodyPlant,
    com_xy=(0.0, 0.0),
    yaw: float = 0.0,
    ground_height: float = 0.0,
    hip_height: float | None = None,
) -> np.ndarray:
    """q of the quadruped standing level on flat ground at `ground_height` [m], yawed
    `yaw` [rad], hips `hip_height` [m] above the ground (default: the URDF's standing
    0.54 m), the four feet at (±L, ±W) around the robot's true CoM, which is at `com_xy`
    [m] (the legs lean back so that the CoM, behind the hips, is centred over the
    feet). The built-in model only (a real robot stands by `standing_positions_for_plan`)."""
    parts = robot_in_plant(plant)
    if parts.description.model != BUILTIN:
        raise ValueError("standing_positions poses the built-in model only")
    context = plant.CreateDefaultContext()
    q = plant.GetPositions(context)
    torso = parts.base
    i0 = torso.floating_positions_start()
    if hip_height is None:
        hip_height = float(q[i0 + 6])
    joint_q = list(parts.q_index)
    com = np.asarray(com_xy, dtype=float)
    R = rotation_z(yaw)
    shift = np.zeros(2)  # torso origin minus CoM, in the heading frame [m]
    for _ in range(4):
        for idx in joint_q:
            hip_fe, knee = _leg_angles(-shift[0], -(hip_height - FOOT_RADIUS))
            q[idx] = (0.0, hip_fe, knee)
        p = com + R[:2, :2] @ shift
        q[i0 : i0 + 4] = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
        q[i0 + 4 : i0 + 7] = (p[0], p[1], ground_height + hip_height)
        plant.SetPositions(context, q)
        error = plant.CalcCenterOfMassPositionInWorld(context)[:2] - com
        shift -= R[:2, :2].T @ error
    return q


def standing_positions_for_plan(
    plant: MultibodyPlant,
    plan: Plan,
    scenario: Scenario,
    terrain: TerrainModel,
    *,
    iterations: int = 3,
) -> np.ndarray:
    """q of the quadruped standing where `plan` starts: the four feet at their places of
    knot 0 (`quadruped.feet_from_plan`: the first step's pair already on its foothold,
    the other pair around `plan.initial_foothold`), the torso yawed to ψ_0 at the
    height of c_0 and shifted so that the true CoM is over c_0 in x-y (whole-body IK)."""
    robot = scenario.robot
    feet = feet_from_plan(plan, robot, scenario.simulation.swing_height, terrain.height).feet[0]
    ik = LegIk(plant)
    context = plant.CreateDefaultContext()
    c0 = np.asarray(plan.com_position[0], dtype=float)
    yaw = float(plan.headings[0])
    torso = c0.copy()
    q = plant.GetPositions(context)
    for _ in range(iterations):
        q, _error = ik.solve(torso, yaw, feet)
        plant.SetPositions(context, q)
        torso[:2] -= plant.CalcCenterOfMassPositionInWorld(context)[:2] - c0[:2]
    return q


def resolve_com_height_offset(plant: MultibodyPlant, com_height_offset: float | None) -> float:
    """h of c = p_WCcm + h ẑ [m]: `com_height_offset`, or `standing_com_offset` if None."""
    return standing_com_offset(plant) if com_height_offset is None else float(com_height_offset)
