"""Full-physics execution: the quadruped as a discrete MultibodyPlant with ground contact,
the state estimator that turns its state into the point-mass CoM state, the whole-body
controller that makes it realize the MPC's ground reaction force, and pushes as
externally applied forces.

The point-mass c of the planners vs. the multibody CoM. The planners put c at the hip
height (0.54 m, `Robot.nominal_com_height`), but this robot's legs carry 18 of its 40 kg,
so its true CoM stands ~8 cm below the hips. Both `StateEstimator` and
`QuadrupedController` therefore work with the point c = p_WCcm + h ẑ, h =
`com_height_offset` (by default `standing_com_offset`: torso height minus CoM height in
the standing posture). A constant offset leaves the point-mass dynamics m c̈ = f + m g
exact; only the moment of f about the true CoM changes a little (h ẑ × f), and the
attitude feedback takes it up. Pass 0.0 for the true CoM.

Wiring (see `add_multibody_loop`):

    plant --state--> StateEstimator --com_state--> (VectorFieldSystem, MpcSystem)
    MpcSystem --mpc_solution--> QuadrupedController --actuation--> plant
    plant --state--> QuadrupedController
    PerturbationSource --disturbance_acceleration--> MultibodyPerturbation
        --applied_spatial_force--> plant
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    Box,
    Cylinder,
    HalfSpace,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    ProximityProperties,
    Role,
    RoleAssign,
    SceneGraph,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    ExternallyAppliedSpatialForce,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import JacobianWrtVariable, ModelInstanceIndex
from pydrake.systems.framework import BasicVector, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from drake_locomotion.planning.plan import Plan
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.quadruped import (
    FOOT_RADIUS,
    LEG_JOINTS,
    LEG_NAMES,
    LOWER_LEG_LENGTH,
    MODEL_NAME,
    UPPER_LEG_LENGTH,
    LegIk,
    add_quadruped,
    feet_from_plan,
    pair_of_step,
    swing_point,
)
from drake_locomotion.reactive.mpc import MpcSolution
from drake_locomotion.scenario import Obstacle, Scenario, Terrain
from drake_locomotion.terrain import TerrainModel

# Colours of the ground and of the obstacles (RGBA).
GROUND_COLOR = np.array([0.55, 0.6, 0.5, 1.0])
OBSTACLE_COLOR = np.array([0.8, 0.35, 0.2, 0.6])
# Half-extent of the ground boxes in x and y [m] and their thickness [m].
GROUND_HALF_EXTENT = 20.0
GROUND_THICKNESS = 1.0
# Height of a vertical cylinder obstacle [m] and length of a horizontal one [m].
VERTICAL_OBSTACLE_HEIGHT = 1.5
HORIZONTAL_OBSTACLE_LENGTH = 10.0


# ----------------------------------------------------------------------------------
# The plant.


def add_multibody_quadruped(
    builder: DiagramBuilder,
    scenario: Scenario,
    *,
    discrete_contact_approximation: str = "lagged",
    obstacles_collide: bool = True,
) -> tuple[MultibodyPlant, SceneGraph, ModelInstanceIndex]:
    """Adds a finalized discrete MultibodyPlant (time step
    `scenario.simulation.multibody_time_step`, point contact, `lagged` or `sap`
    discrete contact) holding the quadruped in its standing posture and the scenario's
    ground and obstacles (collision and visual geometry; obstacles visual only when
    `obstacles_collide` is False), every contact with friction
    `scenario.robot.friction_coefficient`. Only the feet collide (the URDF gives the
    torso and legs no collision geometry). The long-term planner keeps the CoM and the
    supporting feet out of a vertical cylinder, but the straight swing path between
    two footholds can cross it: `QuadrupedController` bends the swing around it.
    Returns (plant, scene_graph, model instance)."""
    config = MultibodyPlantConfig(
        time_step=scenario.simulation.multibody_time_step,
        contact_model="point",
        discrete_contact_approximation=discrete_contact_approximation,
    )
    plant, scene_graph = AddMultibodyPlant(config, builder)
    model = add_quadruped(plant, Parser(plant))
    mu = float(scenario.robot.friction_coefficient)
    friction = CoulombFriction(mu, mu)
    _set_foot_friction(plant, scene_graph, model, friction)
    add_terrain_geometry(plant, scenario.terrain, friction)
    for i, obstacle in enumerate(scenario.obstacles):
        add_obstacle_geometry(
            plant,
            obstacle,
            TerrainModel(scenario.terrain),
            friction,
            f"obstacle_{i}",
            collide=obstacles_collide,
        )
    plant.Finalize()
    return plant, scene_graph, model


def _set_foot_friction(plant, scene_graph, model, friction: CoulombFriction) -> None:
    """Gives the feet the scenario's friction (the URDF has none), so that the combined
    friction of a foot on the ground is exactly μ."""
    inspector = scene_graph.model_inspector()
    for leg in LEG_NAMES:
        body = plant.GetBodyByName(f"{leg}_foot", model)
        for geometry_id in plant.GetCollisionGeometriesForBody(body):
            props = ProximityProperties(inspector.GetProximityProperties(geometry_id))
            if props.HasProperty("material", "coulomb_friction"):
                props.UpdateProperty("material", "coulomb_friction", friction)
            else:
                props.AddProperty("material", "coulomb_friction", friction)
            scene_graph.AssignRole(plant.get_source_id(), geometry_id, props, RoleAssign.kReplace)


def _register(plant, X_WG: RigidTransform, shape, name: str, friction, color) -> None:
    world = plant.world_body()
    plant.RegisterCollisionGeometry(world, X_WG, shape, name, friction)
    plant.RegisterVisualGeometry(world, X_WG, shape, name, color)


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
) -> None:
    """Registers a cylinder obstacle (radius r_obs, without the security radius) on the
    world body: vertical, standing on the terrain at (P^x, P^y),
    `VERTICAL_OBSTACLE_HEIGHT` tall; horizontal, its axis along y through (P^x, P^z),
    `HORIZONTAL_OBSTACLE_LENGTH` long, centred on y = 0."""
    px, p2 = (float(v) for v in obstacle.center)
    if obstacle.kind == "vertical":
        base = float(terrain.height(px, p2))
        X = RigidTransform([px, p2, base + VERTICAL_OBSTACLE_HEIGHT / 2])
        shape = Cylinder(obstacle.radius, VERTICAL_OBSTACLE_HEIGHT)
    else:
        X = RigidTransform(RotationMatrix.MakeXRotation(np.pi / 2), [px, 0.0, p2])
        shape = Cylinder(obstacle.radius, HORIZONTAL_OBSTACLE_LENGTH)
    if collide:
        _register(plant, X, shape, name, friction, OBSTACLE_COLOR)
    else:
        plant.RegisterVisualGeometry(plant.world_body(), X, shape, name, OBSTACLE_COLOR)


def standing_com_offset(plant: MultibodyPlant) -> float:
    """Height of the torso origin above the whole robot's CoM in the plant's default
    (standing) posture [m] (~0.08 m): the default `com_height_offset`."""
    context = plant.CreateDefaultContext()
    model = plant.GetModelInstanceByName(MODEL_NAME)
    torso = plant.GetBodyByName("torso", model)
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
    feet)."""
    model = plant.GetModelInstanceByName(MODEL_NAME)
    context = plant.CreateDefaultContext()
    q = plant.GetPositions(context)
    torso = plant.GetBodyByName("torso", model)
    i0 = torso.floating_positions_start()
    if hip_height is None:
        hip_height = float(q[i0 + 6])
    joint_q = [
        [plant.GetJointByName(f"{leg}_{j}", model).position_start() for j in LEG_JOINTS]
        for leg in LEG_NAMES
    ]
    com = np.asarray(com_xy, dtype=float)
    R = _rz(yaw)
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
    plant: MultibodyPlant, plan: Plan, scenario: Scenario, *, iterations: int = 3
) -> np.ndarray:
    """q of the quadruped standing where `plan` starts: the four feet at their places of
    knot 0 (`quadruped.feet_from_plan`: the first step's pair already on its foothold,
    the other pair around `plan.initial_foothold`), the torso yawed to ψ_0 at the
    height of c_0 and shifted so that the true CoM is over c_0 in x-y (whole-body IK)."""
    robot = scenario.robot
    terrain = TerrainModel(scenario.terrain)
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


def _resolve_offset(plant: MultibodyPlant, com_height_offset: float | None) -> float:
    return standing_com_offset(plant) if com_height_offset is None else float(com_height_offset)


# ----------------------------------------------------------------------------------
# The state estimator.


class StateEstimator(LeafSystem):
    """The point-mass state of the multibody robot (exact: it reads the plant's state).

    Input ports:
        plant_state (nq + nv): the plant's state output.
    Output ports:
        com_state (6): c = p_WCcm + h ẑ and ċ = v_WCcm [m, m/s], h = com_height_offset
            (see the module docstring; 0 gives the true CoM).
        torso_pose (abstract RigidTransform): X_WB of the torso.
    """

    def __init__(self, plant: MultibodyPlant, *, com_height_offset: float | None = None):
        super().__init__()
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._offset = _resolve_offset(plant, com_height_offset)
        self._torso = plant.GetBodyByName("torso", plant.GetModelInstanceByName(MODEL_NAME))
        n = plant.num_positions() + plant.num_velocities()
        self.plant_state_input = self.DeclareVectorInputPort(name="plant_state", size=n)
        self.com_state_output = self.DeclareVectorOutputPort(
            name="com_state",
            size=6,
            calc=self._calc_com_state,
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )
        self.torso_pose_output = self.DeclareAbstractOutputPort(
            name="torso_pose",
            alloc=lambda: AbstractValue.Make(RigidTransform()),
            calc=self._calc_torso_pose,
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )

    @property
    def com_height_offset(self) -> float:
        """h of c = p_WCcm + h ẑ [m]."""
        return self._offset

    def _update_context(self, context) -> None:
        self._plant.SetPositionsAndVelocities(self._context, self.plant_state_input.Eval(context))

    def _calc_com_state(self, context, output: BasicVector) -> None:
        self._update_context(context)
        p = self._plant.CalcCenterOfMassPositionInWorld(self._context)
        v = self._plant.CalcCenterOfMassTranslationalVelocityInWorld(self._context)
        out = output.get_mutable_value()
        out[:3] = p
        out[2] += self._offset
        out[3:] = v

    def _calc_torso_pose(self, context, output) -> None:
        self._update_context(context)
        output.set_value(self._plant.EvalBodyPoseInWorld(self._context, self._torso))


# ----------------------------------------------------------------------------------
# Pushes.


class MultibodyPerturbation(LeafSystem):
    """A push as a force on the torso: F = m a_push, m the robot's total mass, applied at
    the point of the torso frame where the CoM is in the standing posture (so that a
    push does not pitch the robot by itself).

    Input ports:
        disturbance_acceleration (3): a_push [m/s²] (from `PerturbationSource`).
    Output ports:
        applied_spatial_force (abstract list of ExternallyAppliedSpatialForce): for the
            plant's `applied_spatial_force` input.
    """

    def __init__(self, plant: MultibodyPlant):
        super().__init__()
        model = plant.GetModelInstanceByName(MODEL_NAME)
        torso = plant.GetBodyByName("torso", model)
        context = plant.CreateDefaultContext()
        self._mass = float(plant.CalcTotalMass(context, [model]))
        X_WB = plant.EvalBodyPoseInWorld(context, torso)
        p_WCcm = plant.CalcCenterOfMassPositionInWorld(context)
        self._force = ExternallyAppliedSpatialForce()
        self._force.body_index = torso.index()
        self._force.p_BoBq_B = X_WB.inverse().multiply(p_WCcm)
        self.disturbance_input = self.DeclareVectorInputPort(
            name="disturbance_acceleration", size=3
        )
        self.applied_force_output = self.DeclareAbstractOutputPort(
            name="applied_spatial_force",
            alloc=lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            calc=self._calc_force,
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )

    @property
    def mass(self) -> float:
        """m of F = m a_push [kg]."""
        return self._mass

    def _calc_force(self, context, output) -> None:
        a = self.disturbance_input.Eval(context)
        self._force.F_Bq_W = SpatialForce(np.zeros(3), self._mass * a)
        output.set_value([self._force])


# ----------------------------------------------------------------------------------
# The controller.


@dataclass(frozen=True)
class ControllerGains:
    """Gains of `QuadrupedController`, sized for the 40 kg robot at 1 kHz."""

    # CoM position feedback toward the MPC's predicted c(t), per axis x, y, z, added to
    # the commanded specific force [1/s²].
    com_kp: tuple = (40.0, 40.0, 150.0)
    # CoM velocity feedback toward the predicted ċ(t), per axis [1/s].
    com_kd: tuple = (12.0, 12.0, 25.0)
    # Torso attitude stiffness about the heading frame's x (roll), y (pitch), z (yaw)
    # [N·m/rad].
    attitude_kp: tuple = (200.0, 300.0, 200.0)
    # Torso attitude damping, same axes [N·m·s/rad]; roll and pitch are damped through
    # the whole robot's angular momentum instead (momentum_kd).
    attitude_kd: tuple = (0.0, 0.0, 20.0)
    # Damping of the whole robot's angular momentum about its CoM, added to the attitude
    # moment: M -= K_L L_Ccm (the swing legs' momentum is carried into the next stance,
    # where its part along the new support line can no longer be balanced) [1/s].
    momentum_kd: float = 60.0
    # Cartesian stiffness of a swing foot toward its arc [N/m].
    swing_kp: float = 2000.0
    # Cartesian damping of a swing foot [N·s/m].
    swing_kd: float = 60.0
    # Joint damping of a swing leg [N·m·s/rad].
    swing_joint_damping: float = 0.5
    # Foothold feedback: a swing foot lands shifted by K_c (c - c_d) + K_v (ċ - ċ_d) in
    # x-y (the capture point error for K_v = sqrt(h/g)), against the drift between MPC
    # solves (or, with a plan played back, against all drift) [-] and [s].
    foothold_kp: float = 1.5
    foothold_kv: float = 0.25
    # Largest foothold shift of that feedback [m].
    foothold_max_shift: float = 0.15
    # Clearance a swing foot's sphere keeps from a vertical cylinder obstacle's surface
    # (r_obs, without the security radius): its landing point is pushed out of the
    # cylinder grown by this plus the foot radius, and its horizontal path bent around
    # it (`_obstacle_detour`) [m].
    swing_obstacle_margin: float = 0.03
    # Largest sideways detour of a swing foot around an obstacle [m].
    swing_max_detour: float = 0.3
    # Smallest normal force of a stance foot [N].
    min_normal_force: float = 5.0
    # Fraction of μ the tangential force of a stance foot may use [-].
    friction_margin: float = 0.9
    # Regularization λ of the least-norm force difference that carries the attitude
    # moment [m²]; it also bounds the moment asked along a two-foot support line.
    force_regularization: float = 1e-3


# Layout of the controller's memory vector (its second discrete state group): which feet
# were in stance at the last update (1/0), each foot's lift-off time [s] and contact
# point [m], and the point the CoM is held at while standing (flag, x, y, z) [m].
_STANCE = slice(0, 4)
_LIFTOFF_TIME = slice(4, 8)
_LIFTOFF_POSITION = slice(8, 20)
_HOLD_FLAG = 20
_HOLD = slice(21, 24)
_MEMORY_SIZE = 24


@dataclass
class _HorizonInfo:
    """Per-sample data of a horizon that the controller reads at every update (computed
    once per new horizon)."""

    t0: float
    dt: float
    # Sample count [-].
    n: int
    # Feet in stance per sample, (n, 4).
    stance: np.ndarray
    # Heading per sample [rad].
    heading: np.ndarray
    # Per sample and foot: the first sample >= k where the foot stands (-1: none), (n, 4).
    next_stance: np.ndarray
    # Contact point of each foot at each stance sample, (n, 4, 3) [m].
    foot: np.ndarray
    # Where a foot with no stance left in the horizon goes: under its hip around the
    # final c, (4, 3) [m], at time t_end [s].
    final_foot: np.ndarray
    t_end: float
    # The horizon's knots: CoM position, velocity (n+1, 3), acceleration (n, 3).
    com_position: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray

    def sample(self, k: int, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """c, ċ, c̈ at time t in interval k (`Plan.sample` without its checks)."""
        tau = t - self.t0 - k * self.dt
        a = self.com_acceleration[k]
        v = self.com_velocity[k]
        return self.com_position[k] + v * tau + (0.5 * tau * tau) * a, v + a * tau, a


def _rz(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class QuadrupedController(LeafSystem):
    """Whole-body controller: stance legs realize the MPC's ground reaction force, swing
    legs fly their feet to the next footholds.

    Formulation: Jacobian transpose, no QP. An update costs eight Drake kinematics
    calls and a 3 x 3 solve, ~0.2 ms in Python, so it runs at the plant's 1 kHz; a
    whole-body QP would cost milliseconds per step. The MPC already chose a force
    consistent with the point-mass dynamics, the CoP and friction, so the controller
    only has to map it to torques.

    At every period (the plant's time step) a periodic discrete update reads the plant
    state and the latest `mpc_solution` and stores the actuation, which the `actuation`
    output holds until the next update (one step of delay):

    1. Schedule. The feet's phase at t comes from the solution's horizon: sample
       k = ⌊(t - t_0)/T⌋, step j = horizon.step_of_sample[k] (aerial: -1), the pair of
       step `first_step + j` (`quadruped.pair_of_step`, parity (first_step + j) % 2).
       No solution, or t outside the horizon: all four feet stand.
    2. Net force. f = m (c̈_d - g + K_p (c_d - c) + K_d (ċ_d - ċ)), (c_d, ċ_d, c̈_d) the
       horizon sampled at t (the MPC's prediction between its solves), c the point-mass
       CoM (`com_height_offset`); or the `desired_grf` input when connected. Standing
       (no solution), c_d holds the CoM where standing began, at the nominal height.
    3. Support line. On two feet, f loses its component normal to the plane through
       the feet and the true CoM: Eq. (13) for the robot as it is, so that f has no
       moment about the support line around the CoM, the one moment two point feet
       cannot balance (without this the torso spins about the diagonal).
    4. Split. The stance feet share f so that the resultant acts at the CoP, where f's
       line of action through the true CoM meets the ground (on the plan, the planned
       CoP): two feet by the lever arms of its projection onto the segment between
       them, four by the least-norm weights with Σ w_i p_i = CoP. The attitude moment
       M = K_R e_R - K_ω ω - K_L L is added as a zero-sum force difference (least norm,
       `_moment_difference`): e_R the rotation vector from the torso to roll = pitch =
       0, yaw = heading, in the heading frame; L the whole robot's angular momentum
       about its CoM (damping L rather than the torso's ω keeps the heavy swing legs'
       momentum from being carried into the next stance). Each foot's force is then
       clipped to the friction cone (normal ≥ f_min, tangential ≤ margin μ normal).
    5. Stance torque. The ground pushes the foot with f_i, so the leg must push the
       ground with -f_i: in statics u + J_Ciᵀ f_i + τ_g = 0 on the leg's joints, so
       u = -J_Ciᵀ f_i - τ_g, J_Ci the translational Jacobian (w.r.t. v) of the contact
       point C_i (the sphere's bottom) and τ_g = `CalcGravityGeneralizedForces`.
    6. Swing torque. The foot (sphere centre) follows `quadruped.swing_point` from its
       lift-off point to its next contact point in the horizon (at the next stance
       sample's time), lifted `swing_height`, the landing point shifted by
       K_c (c - c_d) + K_v (ċ - ċ_d) (capture-point feedback on the drift between MPC
       solves): u = J_Fᵀ (K_s (p_d - p) + D_s (ṗ_d - ṗ)) - τ_g - d q̇. Around a vertical
       cylinder obstacle the landing point is pushed out of it and the path bent
       sideways by D sin(π s) (`_obstacle_detour`), so that the foot sphere keeps
       `swing_obstacle_margin` from its surface.
    7. Clip each joint's torque to its effort limit.

    Input ports:
        plant_state (nq + nv): the plant's state output.
        mpc_solution (abstract MpcSolution or None): from MpcSystem (or `PlanSource`).
            Optional: unconnected, the robot stands.
        desired_grf (3): optional; when connected, replaces the net force of step 2 [N].
    Output ports:
        actuation (12): joint torques for the plant's actuation input [N·m].
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        scenario: Scenario,
        *,
        gains: ControllerGains | None = None,
        com_height_offset: float | None = None,
        period: float | None = None,
    ):
        """`plant`: the finalized plant of `add_multibody_quadruped`; `period` [s]: the
        update period, by default the plant's time step."""
        super().__init__()
        self._plant = plant
        self._scenario = scenario
        self._gains = gains or ControllerGains()
        self._offset = _resolve_offset(plant, com_height_offset)
        self._context = plant.CreateDefaultContext()
        self._terrain = TerrainModel(scenario.terrain)
        self._terrain_height = self._terrain.height
        self._flat = scenario.terrain.kind == "flat"
        robot = scenario.robot
        self._robot = robot
        self._mu = float(robot.friction_coefficient)
        self._swing_height = float(scenario.simulation.swing_height)
        # Vertical cylinders a swing foot goes around: (P_x, P_y, R), R = r_obs + foot
        # radius + margin [m].
        margin = self._gains.swing_obstacle_margin
        self._pillars = [
            (float(ob.center[0]), float(ob.center[1]), ob.radius + FOOT_RADIUS + margin)
            for ob in scenario.obstacles
            if ob.kind == "vertical"
        ]
        # The detour's phase grid (open interval) and the smoothstep on it.
        self._detour_s = np.linspace(0.0, 1.0, 33)[1:-1]
        ds = self._detour_s
        self._detour_sigma = ds**3 * (10.0 - 15.0 * ds + 6.0 * ds * ds)
        self._detour_sin = np.sin(np.pi * ds)
        model = plant.GetModelInstanceByName(MODEL_NAME)
        self._mass = float(plant.CalcTotalMass(self._context, [model]))
        self._nq = plant.num_positions()
        self._nv = plant.num_velocities()
        torso = plant.GetBodyByName("torso", model)
        self._q_torso = torso.floating_positions_start()
        self._v_torso = torso.floating_velocities_start_in_v()
        self._world = plant.world_frame()
        self._foot_frames = [plant.GetFrameByName(f"{leg}_foot", model) for leg in LEG_NAMES]
        self._foot_bodies = [plant.GetBodyByName(f"{leg}_foot", model) for leg in LEG_NAMES]
        # Velocity index of each leg's joints, (4, 3).
        self._leg_v = np.array(
            [
                [plant.GetJointByName(f"{leg}_{j}", model).velocity_start() for j in LEG_JOINTS]
                for leg in LEG_NAMES
            ]
        )
        # Actuator k drives velocity index _u_v[k]; effort limits per actuator [N·m].
        B = plant.MakeActuationMatrix()
        self._u_v = np.argmax(B, axis=0)
        self._effort = np.array(
            [
                plant.get_joint_actuator(a).effort_limit()
                for a in plant.GetJointActuatorIndices(model)
            ]
        )
        self._hip_xy = np.array(
            [
                [robot.hip_half_length, robot.hip_half_width],
                [robot.hip_half_length, -robot.hip_half_width],
                [-robot.hip_half_length, robot.hip_half_width],
                [-robot.hip_half_length, -robot.hip_half_width],
            ]
        )
        g = self._gains
        self._com_kp = np.asarray(g.com_kp, dtype=float)
        self._com_kd = np.asarray(g.com_kd, dtype=float)
        self._att_kp = np.asarray(g.attitude_kp, dtype=float)
        self._att_kd = np.asarray(g.attitude_kd, dtype=float)
        # Per-horizon data, cached outside the Context (derived from an input only).
        self._info_key: tuple = (None, 0)
        self._info: _HorizonInfo | None = None

        nx = self._nq + self._nv
        self.plant_state_input = self.DeclareVectorInputPort(name="plant_state", size=nx)
        self.mpc_solution_input = self.DeclareAbstractInputPort(
            name="mpc_solution", model_value=AbstractValue.Make(None)
        )
        self.desired_grf_input = self.DeclareVectorInputPort(name="desired_grf", size=3)
        self._actuation_state = self.DeclareDiscreteState(len(self._u_v))
        memory = np.zeros(_MEMORY_SIZE)
        memory[_STANCE] = 1.0
        self._memory_state = self.DeclareDiscreteState(memory)
        self.actuation_output = self.DeclareStateOutputPort(
            name="actuation", state_index=self._actuation_state
        )
        self._period = float(period or plant.time_step())
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._period, offset_sec=0.0, update=self._update
        )
        self._torso = torso
        self._zero3 = np.zeros(3)
        self._eye3 = np.eye(3)
        self._all_stance = np.ones(4, dtype=bool)
        self._up = np.array([[0.0, 0.0, 1.0]] * 4)
        # Scratch arrays: the feet's translational and angular Jacobians, their centres.
        self._J = np.zeros((12, self._nv))
        self._J_w = np.zeros((12, self._nv))
        self._p_feet = np.zeros((4, 3))
        # Whether the optional inputs are connected (asked once: wiring is fixed).
        self._mpc_connected: bool | None = None
        self._grf_connected: bool | None = None
        # Last update's figures, for tests and logs (not part of the Context).
        self.last_grf = np.zeros((4, 3))
        self.last_net_force = np.zeros(3)

    @property
    def com_height_offset(self) -> float:
        """h of c = p_WCcm + h ẑ [m]."""
        return self._offset

    @property
    def effort_limits(self) -> np.ndarray:
        """Effort limit of each actuator, in actuation order [N·m]."""
        return self._effort.copy()

    @property
    def mass(self) -> float:
        return self._mass

    # -- the horizon ------------------------------------------------------------------
    def _horizon_info(self, solution: MpcSolution) -> _HorizonInfo:
        # The cache holds the horizon itself, so that identity cannot be reused.
        key = (solution.horizon, int(solution.first_step))
        if self._info is not None and key[0] is self._info_key[0] and key[1] == self._info_key[1]:
            return self._info
        plan: Plan = solution.horizon
        first = int(solution.first_step)
        n = plan.num_samples
        sos = np.asarray(plan.step_of_sample, dtype=int)
        stance = np.zeros((n, 4), dtype=bool)
        foot = np.full((n, 4, 3), np.nan)
        heading = np.zeros(n)
        last_step = 0
        for k in range(n):
            j = sos[k]
            if j < 0:
                heading[k] = plan.headings[last_step]
                continue
            last_step = j
            psi = float(plan.headings[j])
            heading[k] = psi
            (front, hind), d = pair_of_step(plan.supports[j], (first + j) % 2, self._robot)
            c, s = np.cos(psi), np.sin(psi)
            offset = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
            p = np.asarray(plan.footholds[j], dtype=float)
            for leg, sign in ((front, 1.0), (hind, -1.0)):
                xy = p[:2] + sign * offset
                foot[k, leg] = (xy[0], xy[1], float(self._terrain_height(xy[0], xy[1])))
                stance[k, leg] = True
        next_stance = np.full((n, 4), -1, dtype=int)
        nxt = np.full(4, -1, dtype=int)
        for k in range(n - 1, -1, -1):
            nxt = np.where(stance[k], k, nxt)
            next_stance[k] = nxt
        c_end = np.asarray(plan.com_position[-1], dtype=float)
        psi_end = heading[-1] if n else 0.0
        final_foot = np.zeros((4, 3))
        for leg in range(4):
            xy = c_end[:2] + _rz(psi_end)[:2, :2] @ self._hip_xy[leg]
            final_foot[leg] = (xy[0], xy[1], float(self._terrain_height(xy[0], xy[1])))
        self._info = _HorizonInfo(
            t0=float(plan.times[0]),
            dt=float(plan.dt),
            n=n,
            stance=stance,
            heading=heading,
            next_stance=next_stance,
            foot=foot,
            final_foot=final_foot,
            t_end=float(plan.times[-1]),
            com_position=np.asarray(plan.com_position, dtype=float),
            com_velocity=np.asarray(plan.com_velocity, dtype=float),
            com_acceleration=np.asarray(plan.com_acceleration, dtype=float),
        )
        self._info_key = key
        return self._info

    # -- the update -------------------------------------------------------------------
    def _update(self, context, discrete_state) -> None:
        t = context.get_time()
        plant, ctx = self._plant, self._context
        x = self.plant_state_input.Eval(context)
        plant.SetPositionsAndVelocities(ctx, x)
        v = x[self._nq :]
        memory = discrete_state.get_mutable_vector(self._memory_state).get_mutable_value()
        gains = self._gains

        solution = self.mpc_solution_input.Eval(context) if self._has_mpc(context) else None
        info = None
        k = -1
        if solution is not None and getattr(solution, "horizon", None) is not None:
            info = self._horizon_info(solution)
            k = int((t - info.t0) / info.dt + 1e-9) if t >= info.t0 else -1
            if not 0 <= k < info.n:
                info = None
        stance = self._all_stance if info is None else info.stance[k]
        legs = [i for i in range(4) if stance[i]]
        swing = [i for i in range(4) if not stance[i]]

        # Kinematics: CoM, gravity, torso, and the feet's translational Jacobians (12 x nv,
        # sphere centres) with their angular parts (12 x nv).
        c = plant.CalcCenterOfMassPositionInWorld(ctx)
        c_dot = plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx)
        c_pm = c.copy()
        c_pm[2] += self._offset
        tau = -plant.CalcGravityGeneralizedForces(ctx)
        R_WB = plant.EvalBodyPoseInWorld(ctx, self._torso).rotation().matrix()
        J = self._J
        p_feet = self._p_feet
        for i in range(4):
            Ji = plant.CalcJacobianSpatialVelocity(
                ctx,
                JacobianWrtVariable.kV,
                self._foot_frames[i],
                self._zero3,
                self._world,
                self._world,
            )
            J[3 * i : 3 * i + 3] = Ji[3:]
            self._J_w[3 * i : 3 * i + 3] = Ji[:3]
            p_feet[i] = plant.EvalBodyPoseInWorld(ctx, self._foot_bodies[i]).translation()
        F = np.zeros(12)  # force the actuators put on each foot [N]

        # Net force and the attitude target.
        if info is None:
            if memory[_HOLD_FLAG] == 0.0:
                z = float(self._terrain_height(c_pm[0], c_pm[1])) + self._robot.nominal_com_height
                memory[_HOLD] = (c_pm[0], c_pm[1], z)
                memory[_HOLD_FLAG] = 1.0
            c_d, v_d, a_d = memory[_HOLD].copy(), self._zero3, self._zero3
            heading = float(np.arctan2(R_WB[1, 0], R_WB[0, 0]))
        else:
            memory[_HOLD_FLAG] = 0.0
            c_d, v_d, a_d = info.sample(k, t)
            heading = float(info.heading[k])
        if self._has_desired_grf(context):
            f = np.array(self.desired_grf_input.Eval(context), dtype=float)
        elif legs:
            f = self._mass * (
                a_d - GRAVITY + self._com_kp * (c_d - c_pm) + self._com_kd * (v_d - c_dot)
            )
        else:
            f = np.zeros(3)

        forces = np.zeros((4, 3))
        if legs:
            # Attitude PD in the heading frame, and the angular momentum damping.
            R_d = _rz(heading)
            E = R_d @ R_WB.T
            e_W = 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
            w_WB = v[self._v_torso : self._v_torso + 3]
            M = R_d @ (self._att_kp * (R_d.T @ e_W) - self._att_kd * (R_d.T @ w_WB))
            if gains.momentum_kd > 0.0:
                M -= (
                    gains.momentum_kd
                    * plant.CalcSpatialMomentumInWorldAboutPoint(ctx, c).rotational()
                )
            normals = self._up[: len(legs)] if self._flat else self._normals(p_feet[legs])
            p_contact = p_feet[legs] - FOOT_RADIUS * normals
            if len(legs) == 2:
                f = self._onto_line_plane(f, p_contact, c)
            cop = self._zero_moment_point(f, p_contact, c)
            if len(legs) == 2:
                weights = self._line_weights(p_contact, cop)
            else:
                weights = self._area_weights(p_contact, cop)
            f_legs = weights[:, None] * f[None, :]
            f_legs += self._moment_difference(p_contact - c, M)
            f_legs = self._friction_clip(f_legs, normals)
            forces[legs] = f_legs
            for idx, leg in enumerate(legs):
                # The leg pushes the ground with -f at the contact point C = F - r n:
                # v_C = v_F + r [n]× ω, so J_Cᵀ(-f) = -J_Fᵀ f - r J_ωᵀ ([n]×ᵀ f).
                rows = slice(3 * leg, 3 * leg + 3)
                F[rows] = -f_legs[idx]
                n = normals[idx]
                fi = f_legs[idx]
                n_cross_T_f = np.array(
                    [
                        fi[1] * n[2] - fi[2] * n[1],
                        fi[2] * n[0] - fi[0] * n[2],
                        fi[0] * n[1] - fi[1] * n[0],
                    ]
                )  # [n]×ᵀ f = f × n
                tau -= FOOT_RADIUS * (self._J_w[rows].T @ n_cross_T_f)

        if swing:
            shift = self._zero3
            if info is not None:
                shift = np.zeros(3)
                shift[:2] = (
                    gains.foothold_kp * (c_pm - c_d)[:2] + gains.foothold_kv * (c_dot - v_d)[:2]
                )
                norm = float(np.sqrt(shift @ shift))
                if norm > gains.foothold_max_shift:
                    shift *= gains.foothold_max_shift / norm
            v_feet = J @ v
            for leg in swing:
                b = 8 + 3 * leg
                if memory[leg] != 0.0:  # lift-off
                    memory[4 + leg] = t
                    memory[b : b + 3] = p_feet[leg]
                    memory[b + 2] -= FOOT_RADIUS
                p_d, v_d_foot = self._swing_target(
                    info, k, leg, t, memory[4 + leg], memory[b : b + 3], shift
                )
                rows = slice(3 * leg, 3 * leg + 3)
                F[rows] = gains.swing_kp * (p_d - p_feet[leg]) + gains.swing_kd * (
                    v_d_foot - v_feet[rows]
                )
                idx = self._leg_v[leg]
                tau[idx] -= gains.swing_joint_damping * v[idx]
        tau += J.T @ F
        memory[_STANCE] = stance

        u = np.clip(tau[self._u_v], -self._effort, self._effort)
        discrete_state.get_mutable_vector(self._actuation_state).SetFromVector(u)
        self.last_grf = forces
        self.last_net_force = f

    def _has_mpc(self, context) -> bool:
        if self._mpc_connected is None:
            self._mpc_connected = self.mpc_solution_input.HasValue(context)
        return self._mpc_connected

    def _has_desired_grf(self, context) -> bool:
        if self._grf_connected is None:
            self._grf_connected = self.desired_grf_input.HasValue(context)
        return self._grf_connected

    # -- pieces -----------------------------------------------------------------------
    def _normals(self, points: np.ndarray) -> np.ndarray:
        if self._flat:
            out = np.zeros_like(points)
            out[:, 2] = 1.0
            return out
        return self._terrain.normal(points[:, 0], points[:, 1])

    @staticmethod
    def _onto_line_plane(f: np.ndarray, p: np.ndarray, c: np.ndarray) -> np.ndarray:
        """f without its component normal to the plane through the support line p_0 p_1
        and the CoM c (Eq. 13 for the true CoM): forces at points of the line then have
        no moment about the line around c, the one moment they cannot balance."""
        a, b = p[0] - p[1], c - p[1]
        n = np.array(
            [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
        )
        nn = float(n @ n)
        if nn < 1e-12:
            return f
        return f - (f @ n) / nn * n

    @staticmethod
    def _zero_moment_point(f: np.ndarray, p: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Where f's line of action through the CoM c meets the feet's mean height: the
        CoP at which the resultant has no moment about c [m]."""
        z = float(p[:, 2].mean())
        if f[2] < 1e-6:
            return np.array([c[0], c[1], z])
        return c - f * ((c[2] - z) / f[2])

    @staticmethod
    def _line_weights(p: np.ndarray, cop: np.ndarray) -> np.ndarray:
        """Weights (w_a, w_b) of two feet whose resultant acts at the projection of the
        CoP onto the segment between them (clipped inside it)."""
        dx, dy = p[0, 0] - p[1, 0], p[0, 1] - p[1, 1]
        s = ((cop[0] - p[1, 0]) * dx + (cop[1] - p[1, 1]) * dy) / max(dx * dx + dy * dy, 1e-9)
        s = min(max(s, 0.05), 0.95)
        return np.array([s, 1.0 - s])

    @staticmethod
    def _area_weights(p: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Least-norm weights w (Σ w = 1) with Σ w_i p_i = c in x-y, kept ≥ 0.02."""
        n = len(p)
        if n == 1:
            return np.ones(1)
        if n == 2:
            return QuadrupedController._line_weights(p, c)
        A = np.vstack([p[:, 0], p[:, 1], np.ones(n)])
        b = np.array([c[0], c[1], 1.0])
        w0 = np.full(n, 1.0 / n)
        w = w0 + A.T @ np.linalg.solve(A @ A.T, b - A @ w0)
        w = np.maximum(w, 0.02)
        return w / w.sum()

    def _moment_difference(self, r: np.ndarray, M: np.ndarray) -> np.ndarray:
        """Δf (n, 3): the least-norm force difference (Σ Δf_i = 0) whose moment is
        closest to M, min ||Σ r_i × Δf_i - M||² + λ ||Δf||² s.t. Σ Δf_i = 0.

        With r̃_i = r_i - r̄ (a zero-sum force has the same moment about any point):
        Δf_i = m × r̃_i, (Σ (|r̃_i|² I - r̃_i r̃_iᵀ) + λ I) m = M, a 3 x 3 solve. Along a
        two-foot support line Q is singular but for λ: that moment is left out."""
        n = len(r)
        rt = (r - r.sum(axis=0) / n).tolist()
        sxx = syy = szz = sxy = sxz = syz = 0.0
        for x, y, z in rt:
            sxx += x * x
            syy += y * y
            szz += z * z
            sxy += x * y
            sxz += x * z
            syz += y * z
        lam = self._gains.force_regularization
        a, b, c = syy + szz + lam, -sxy, -sxz  # Q, symmetric: [[a, b, c], [b, d, e], [c, e, f]]
        d, e, f = sxx + szz + lam, -syz, sxx + syy + lam
        # Q⁻¹ M by the adjugate.
        A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
        D, E, F = a * f - c * c, b * c - a * e, a * d - b * b
        det = a * A + b * B + c * C
        Mx, My, Mz = float(M[0]), float(M[1]), float(M[2])
        mx = (A * Mx + B * My + C * Mz) / det
        my = (B * Mx + D * My + E * Mz) / det
        mz = (C * Mx + E * My + F * Mz) / det
        return np.array([(my * z - mz * y, mz * x - mx * z, mx * y - my * x) for x, y, z in rt])

    def _friction_clip(self, f: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """Each foot's force with normal part ≥ f_min and tangential part ≤ margin μ f_n."""
        g = self._gains
        if self._flat:
            fn_raw = f[:, 2]
        else:
            fn_raw = np.einsum("ij,ij->i", f, normals)
        fn = np.maximum(fn_raw, g.min_normal_force)
        ft = f - fn_raw[:, None] * normals
        norm = np.sqrt(np.einsum("ij,ij->i", ft, ft))
        limit = g.friction_margin * self._mu * fn
        scale = np.where(norm > limit, limit / np.maximum(norm, 1e-12), 1.0)
        return fn[:, None] * normals + scale[:, None] * ft

    def _swing_target(self, info, k, leg, t, t0, p0, shift) -> tuple[np.ndarray, np.ndarray]:
        """Desired position and velocity of a swing foot's sphere centre [m, m/s], for a
        swing that left contact point p0 at time t0."""
        if info is None:
            return p0 + (0.0, 0.0, FOOT_RADIUS), np.zeros(3)
        kn = info.next_stance[k, leg]
        if kn >= 0:
            p1 = info.foot[kn, leg] + shift
            t1 = info.t0 + kn * info.dt
        else:
            p1 = info.final_foot[leg] + shift
            t1 = info.t_end
        for px, py, radius in self._pillars:
            # A landing point inside a pillar (the foothold feedback's shift, or a
            # foothold that keeps only the pair's midpoint out) is pushed out radially.
            dx, dy = p1[0] - px, p1[1] - py
            r = float(np.hypot(dx, dy))
            if r < radius:
                ux, uy = (dx / r, dy / r) if r > 1e-9 else (1.0, 0.0)
                p1[0], p1[1] = px + radius * ux, py + radius * uy
        if not self._flat:
            p1[2] = float(self._terrain_height(p1[0], p1[1]))
        duration = max(t1 - t0, 1e-3)
        s = min(max((t - t0) / duration, 0.0), 1.0)
        p = swing_point(p0, p1, s, self._swing_height, self._terrain_height).copy()
        p[2] += FOOT_RADIUS
        # Feed-forward velocity of the arc (its terrain clamp ignored).
        v = np.zeros(3)
        if s < 1.0:
            ds_dt = 1.0 / duration
            v[:2] = (30.0 * s * s * (1.0 - s) ** 2 * ds_dt) * (p1[:2] - p0[:2])
            z_top = max(p0[2], p1[2]) + self._swing_height
            z_from = p0[2] if s <= 0.5 else p1[2]
            v[2] = (z_top - z_from) * np.pi * np.cos(np.pi * s) * ds_dt
        if self._pillars and 0.0 < s < 1.0:
            bump, n = self._obstacle_detour(p0, p1)
            if bump > 0.0:
                p[:2] += bump * np.sin(np.pi * s) * n
                v[:2] += bump * np.pi * np.cos(np.pi * s) / duration * n
        return p, v

    def _obstacle_detour(self, p0: np.ndarray, p1: np.ndarray) -> tuple[float, np.ndarray]:
        """The sideways detour D [m] and its direction n (unit, horizontal) that keep a
        swing foot's horizontal path p0 + σ(s) (p1 - p0) + D sin(π s) n outside every
        vertical pillar grown by the foot radius and `swing_obstacle_margin` (the
        straight path between two footholds outside a pillar can cross it). n is
        perpendicular to the chord, away from the pillar; D is the smallest value that
        clears the pillar on a grid of s, at most `swing_max_detour`. (0, n) when the
        chord clears every pillar."""
        a = p0[:2]
        d = p1[:2] - a
        length = float(np.hypot(d[0], d[1]))
        best, direction = 0.0, np.zeros(2)
        if length < 1e-6:
            return best, direction
        u = d / length
        n0 = np.array([-u[1], u[0]])
        for px, py, radius in self._pillars:
            w = np.array([px - a[0], py - a[1]])
            along_p = float(w @ u)
            perp = float(w @ n0)
            if abs(perp) >= radius or along_p < -radius or along_p > length + radius:
                continue
            along = self._detour_sigma * length - along_p
            inside = along * along < radius * radius
            if not inside.any():
                continue
            need = (np.sqrt(radius * radius - along[inside] ** 2) - abs(perp)) / self._detour_sin[
                inside
            ]
            bump = min(float(need.max()), self._gains.swing_max_detour)
            if bump > best:
                best = bump
                direction = -n0 if perp > 0.0 else n0
        return best, direction


# ----------------------------------------------------------------------------------
# A stand-in for the MPC: a plan played back.


class PlanSource(LeafSystem):
    """Plays a plan back as `MpcSolution`s, for driving `QuadrupedController` without
    the MPC (tests, debugging): the horizon is the whole plan shifted to start at
    `start_time` [s] (the robot stands before it and after the plan ends).

    Output ports:
        mpc_solution (abstract MpcSolution): refreshed every `plan.dt`.
    """

    def __init__(self, plan: Plan, start_time: float = 0.0):
        super().__init__()
        shifted = Plan(**{**plan.__dict__, "times": np.asarray(plan.times) + start_time})
        self._plan = shifted
        self._start = float(start_time)
        initial = self._solution(0.0)
        self._state = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.mpc_solution_output = self.DeclareStateOutputPort(
            name="mpc_solution", state_index=self._state
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period_sec=plan.dt, offset_sec=0.0, update=self._update
        )

    @property
    def plan(self) -> Plan:
        """The plan with its times shifted by `start_time`."""
        return self._plan

    def _solution(self, t: float) -> MpcSolution:
        plan = self._plan
        k = int(np.clip(np.floor((t - plan.times[0]) / plan.dt + 1e-9), 0, plan.num_samples - 1))
        step = int(np.max(plan.step_of_sample[: k + 1], initial=0))
        in_stance = bool(plan.step_of_sample[k] >= 0)
        return MpcSolution(
            success=True,
            status="plan playback",
            solve_time_s=0.0,
            acceleration=plan.sample(t)[2],
            horizon=plan,
            current_foothold=plan.footholds[step].copy() if in_stance else None,
            in_stance=in_stance,
            step=step,
            first_step=0,
            time=t,
        )

    def _update(self, context, state) -> None:
        state.get_mutable_abstract_state(self._state).set_value(self._solution(context.get_time()))


# ----------------------------------------------------------------------------------
# Wiring.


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
    *,
    gains: ControllerGains | None = None,
    obstacles_collide: bool = True,
) -> MultibodyLoop:
    """Adds the plant, the estimator, the controller and the push converter, and wires
    plant → estimator, plant → controller → plant, perturbation → plant. Left for the
    caller: the controller's `mpc_solution` input, the perturbation's
    `disturbance_acceleration` input, and the estimator's `com_state` output."""
    plant, scene_graph, model = add_multibody_quadruped(
        builder, scenario, obstacles_collide=obstacles_collide
    )
    offset = standing_com_offset(plant)
    estimator = builder.AddNamedSystem(
        "state_estimator", StateEstimator(plant, com_height_offset=offset)
    )
    controller = builder.AddNamedSystem(
        "quadruped_controller",
        QuadrupedController(plant, scenario, gains=gains, com_height_offset=offset),
    )
    perturbation = builder.AddNamedSystem("multibody_perturbation", MultibodyPerturbation(plant))
    builder.Connect(plant.get_state_output_port(), estimator.plant_state_input)
    builder.Connect(plant.get_state_output_port(), controller.plant_state_input)
    builder.Connect(controller.actuation_output, plant.get_actuation_input_port())
    builder.Connect(perturbation.applied_force_output, plant.get_applied_spatial_force_input_port())
    return MultibodyLoop(plant, scene_graph, model, estimator, controller, perturbation)


@dataclass
class MultibodyDiagram:
    """The built full-physics closed loop and handles to its systems."""

    diagram: Diagram
    loop: MultibodyLoop
    # The reactive planner (drake_locomotion.diagram.add_reactive_planner).
    vector_field: LeafSystem
    mpc: LeafSystem
    # The pushes of the scenario (systems.perturbation.PerturbationSource).
    pushes: LeafSystem
    # Loggers (at the control period `dt`) of the estimator's com_state (6), the push
    # acceleration (3) and the deviation ε (1).
    com_logger: VectorLogSink | None = None
    disturbance_logger: VectorLogSink | None = None
    deviation_logger: VectorLogSink | None = None
    # Control period T [s].
    dt: float = 0.0
    # With a meshcat: the robot's MeshcatVisualizer (illustration role, under
    # ROBOT_MODEL_PREFIX) and the ContactVisualizer of the plant's contact forces.
    visualizer: MeshcatVisualizer | None = None
    contact_visualizer: ContactVisualizer | None = None


# Meshcat prefixes of the robot model and of the contact force arrows of a multibody run.
ROBOT_MODEL_PREFIX = "robot_model"
CONTACT_FORCES_PREFIX = "contact_forces"
# Publish period of both visualizers [s] (also the frame rate of their recording):
# publishing at the plant's 1 kHz would make a 10 s replay of 10 000 frames.
VISUALIZER_PUBLISH_PERIOD = 1.0 / 30.0
# Length of a contact force arrow per newton [m/N] (standing on two feet, ~0.2 m).
CONTACT_ARROW_METERS_PER_NEWTON = 1e-3


def add_multibody_visualizers(
    builder: DiagramBuilder,
    loop: MultibodyLoop,
    meshcat: Meshcat,
    *,
    publish_period: float = VISUALIZER_PUBLISH_PERIOD,
) -> tuple[MeshcatVisualizer, ContactVisualizer]:
    """Adds a MeshcatVisualizer of the plant's SceneGraph (illustration role, prefix
    ROBOT_MODEL_PREFIX) and a ContactVisualizer drawing each contact force as a green
    arrow (prefix CONTACT_FORCES_PREFIX, CONTACT_ARROW_METERS_PER_NEWTON), both
    publishing every `publish_period` [s]. Meshcat shows no HalfSpace: on flat ground
    the ground drawn is the caller's (e.g. `meshcat_draw.draw_environment`)."""
    params = MeshcatVisualizerParams()
    params.role = Role.kIllustration
    params.prefix = ROBOT_MODEL_PREFIX
    params.publish_period = publish_period
    visualizer = MeshcatVisualizer.AddToBuilder(builder, loop.scene_graph, meshcat, params)
    contact_params = ContactVisualizerParams()
    contact_params.prefix = CONTACT_FORCES_PREFIX
    contact_params.publish_period = publish_period
    contact_params.newtons_per_meter = 1.0 / CONTACT_ARROW_METERS_PER_NEWTON
    contact_params.radius = 0.012
    contact_params.force_threshold = 1.0
    contact = ContactVisualizer.AddToBuilder(builder, loop.plant, meshcat, contact_params)
    return visualizer, contact


def build_multibody_diagram(
    scenario: Scenario,
    plan: Plan,
    meshcat: Meshcat | None = None,
    *,
    mpc=None,
    gains: ControllerGains | None = None,
    obstacles_collide: bool = True,
    planner=None,
) -> MultibodyDiagram:
    """The reactive loop of the paper on the multibody robot:

        plant → StateEstimator → (VectorFieldSystem, MpcSystem) → QuadrupedController
        → plant, PerturbationSource → MultibodyPerturbation → plant

    The plant's default state stands the robot where the plan starts
    (`standing_positions_for_plan`). VectorLogSinks ("com_log", "disturbance_log",
    "deviation_log") record the estimator's com_state, the push and ε at the control
    period. With a `meshcat` (made by the caller) the robot and its contact forces are
    drawn (`add_multibody_visualizers`). `mpc`, `planner` (default
    `plan_long_term`): as in `diagram.add_reactive_planner`; `obstacles_collide`: see
    `add_multibody_quadruped`."""
    from drake_locomotion.diagram import add_reactive_planner, nominal_step_duration
    from drake_locomotion.systems.perturbation import PerturbationSource

    builder = DiagramBuilder()
    loop = add_multibody_loop(builder, scenario, gains=gains, obstacles_collide=obstacles_collide)
    loop.plant.SetDefaultPositions(standing_positions_for_plan(loop.plant, plan, scenario))
    extra = {} if planner is None else {"planner": planner}
    vector_field, mpc_system = add_reactive_planner(builder, scenario, plan, mpc=mpc, **extra)
    pushes = builder.AddNamedSystem(
        "perturbation",
        PerturbationSource(
            scenario.simulation.pushes, plan.step_start_times(), nominal_step_duration(scenario)
        ),
    )
    com_state = loop.estimator.com_state_output
    builder.Connect(com_state, vector_field.GetInputPort("com_state"))
    builder.Connect(com_state, mpc_system.GetInputPort("com_state"))
    builder.Connect(mpc_system.GetOutputPort("mpc_solution"), loop.controller.mpc_solution_input)
    builder.Connect(
        pushes.GetOutputPort("disturbance_acceleration"), loop.perturbation.disturbance_input
    )
    builder.ExportOutput(com_state, "com_state")
    builder.ExportOutput(mpc_system.GetOutputPort("mpc_solution"), "mpc_solution")
    dt = float(mpc_system.mpc.dt)
    loggers = []
    for port, name in (
        (com_state, "com_log"),
        (pushes.GetOutputPort("disturbance_acceleration"), "disturbance_log"),
        (vector_field.GetOutputPort("deviation"), "deviation_log"),
    ):
        logger = LogVectorOutput(port, builder, publish_period=dt)
        logger.set_name(name)
        loggers.append(logger)
    visualizer = contact = None
    if meshcat is not None:
        visualizer, contact = add_multibody_visualizers(builder, loop, meshcat)
    diagram = builder.Build()
    diagram.set_name("multibody_locomotion")
    return MultibodyDiagram(
        diagram, loop, vector_field, mpc_system, pushes, *loggers, dt, visualizer, contact
    )


def foot_contact_forces(plant: MultibodyPlant, context, model: ModelInstanceIndex) -> np.ndarray:
    """Contact force the plant applies on each foot, (4, 3) in LEG_NAMES order, world
    frame [N]."""
    feet = {plant.GetBodyByName(f"{leg}_foot", model).index(): i for i, leg in enumerate(LEG_NAMES)}
    results = plant.get_contact_results_output_port().Eval(context)
    out = np.zeros((4, 3))
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        f = info.contact_force()  # on body B, in W
        if info.bodyB_index() in feet:
            out[feet[info.bodyB_index()]] += f
        if info.bodyA_index() in feet:
            out[feet[info.bodyA_index()]] -= f
    return out


def contact_force_on_robot(plant: MultibodyPlant, context, model: ModelInstanceIndex) -> np.ndarray:
    """Sum of the contact forces the plant applies on the robot's bodies, from its
    contact results output, in the world frame [N]."""
    results = plant.get_contact_results_output_port().Eval(context)
    robot_bodies = set(plant.GetBodyIndices(model))
    total = np.zeros(3)
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        f = info.contact_force()  # on body B, in W
        if info.bodyB_index() in robot_bodies:
            total += f
        if info.bodyA_index() in robot_bodies:
            total -= f
    return total


__all__ = [
    "CONTACT_FORCES_PREFIX",
    "ROBOT_MODEL_PREFIX",
    "ControllerGains",
    "MultibodyDiagram",
    "MultibodyLoop",
    "MultibodyPerturbation",
    "PlanSource",
    "QuadrupedController",
    "StateEstimator",
    "add_multibody_loop",
    "add_multibody_quadruped",
    "add_multibody_visualizers",
    "add_obstacle_geometry",
    "add_terrain_geometry",
    "build_multibody_diagram",
    "foot_contact_forces",
    "contact_force_on_robot",
    "standing_com_offset",
    "standing_positions",
    "standing_positions_for_plan",
]
