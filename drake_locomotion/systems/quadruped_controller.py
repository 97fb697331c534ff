"""The whole-body controller of the multibody quadruped: stance legs realize the MPC's
ground reaction force, swing legs fly their feet to the next footholds (the force split
is `control.force_distribution`, the swing's way around pillars `control.swing`)."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.common.containers import namedview
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from drake_locomotion.control.contact_events import effective_stance, foot_in_contact
from drake_locomotion.control.force_distribution import (
    onto_support_line_plane_eq13,
    split_net_force,
)
from drake_locomotion.control.horizon import HorizonSchedule, horizon_schedule
from drake_locomotion.control.swing import Pillar, obstacle_detour
from drake_locomotion.control.takeoff import (
    common_landing_gap,
    energy_takeoff_velocity,
    landing_posture,
    lowest_reach_gap,
    pushoff_acceleration,
    reach_rise,
    rise_before,
    single_foot_force,
)
from drake_locomotion.control.whole_body_qp import StanceQp, StanceQpWeights
from drake_locomotion.multibody_world import resolve_com_height_offset
from drake_locomotion.point_mass import GRAVITY, rotation_z
from drake_locomotion.quadruped import add_quadruped, robot_in_plant, swing_point
from drake_locomotion.reactive.mpc import MpcSolution
from drake_locomotion.robots.catalog import BUILTIN
from drake_locomotion.scenario import Obstacle, Robot
from drake_locomotion.terrain import TerrainModel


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
    # it (`swing.obstacle_detour`) [m].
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
    # How the stance feet share the net force and the attitude moment: "qp", the
    # whole-body stance QP (`control.whole_body_qp`: friction pyramids, normal force
    # bounds, torque limits), or "split", the closed-form split of
    # `control.force_distribution` (no torque limits).
    stance_solver: str = "qp"
    # Weight of the attitude moment rows in the stance QP against the force rows
    # [1/m²]: moments in N·m weigh like forces of (moment / 1 m) x sqrt of this.
    qp_moment_weight: float = 10.0
    # Whether the stance QP gets the net force projected by Eq. (13) on two feet (the
    # torso's turn about the support line then left alone), or the force as wanted,
    # the QP trading it against the attitude moment about the line.
    qp_support_line_projection: bool = True
    # Largest normal force of a stance foot in the stance QP [N].
    max_normal_force: float = 1500.0
    # Early take-off: in this last part of a stance a flight follows, a stance foot
    # that leaves the ground takes the whole stance off with it [s].
    takeoff_window: float = 0.12
    # The stance before a flight tracks the plan this far ahead, and takes off this
    # much before the plan's take-off [s] (0: the push-off law of
    # takeoff_max_acceleration times it instead).
    takeoff_lead: float = 0.0
    # ... or once a stance leg's hip-foot distance reaches this fraction of the leg's
    # length (thigh + shank) [-].
    takeoff_reach: float = 0.93
    # Largest torso pitch toward the terrain's rise under the hips [rad].
    max_terrain_pitch: float = 0.17
    # A swing foot past its planned touchdown reaches this far below its foothold [m].
    touchdown_reach: float = 0.03
    # A stance a flight follows tracks the plan's CoM this much lower, so that its legs
    # still have reach left at the plan's take-off (`control.takeoff`) [m].
    takeoff_crouch: float = 0.02
    # Push-off law in the take-off window (`control.takeoff`): the stance pushes at
    # least with the acceleration that reaches, at the height its legs still reach
    # (`takeoff_reach`), the vertical velocity whose ballistic apex is the plan's, and
    # takes off once it has it; at most this acceleration [m/s²] (0: off).
    takeoff_max_acceleration: float = 30.0
    # A foot in a flight (planned, or after an early take-off) is held within this
    # fraction of the leg's length from its hip, and the feet of a landing at a common
    # gap above their own ground: the touchdown posture (0: off) [-].
    landing_reach: float = 0.95
    # A foot that stands alone pushes only along the line to the CoM (no moment about
    # it: a foot landing before the others would spin the torso) (1/0).
    single_foot_no_moment: bool = True


# How far inside the plan's leg length bounds (Eq. 9) the take-off's crouch and
# push-off keep the point-mass leg [m].
LEG_BOUND_MARGIN = 0.005

# The point the CoM is held at while standing (no horizon): whether it is set (1/0) and
# where (x, y, z) [m]; a discrete state group of the controller, with the feet's stance
# at the last update, lift-off times and lift-off contact points.
HoldPoint = namedview("HoldPoint", ["active", "x", "y", "z"])


def _horizon_first_pair(solution: MpcSolution) -> int:
    """The pair parity of the first step of `solution`'s horizon, as the MPC planned it:
    from its stepping clock (the MPC's pairs alternate from the step the long-term plan
    starts at, `plan.metadata["from_step"]`, which after a re-plan need not be even),
    else from the run's step count (a plan played back)."""
    first = int(solution.first_step)
    clock = getattr(solution, "clock", None)
    if clock is None:
        return first % 2
    return (int(clock.parity) + first - int(clock.step)) % 2


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


class QuadrupedController(LeafSystem):
    """Whole-body controller: stance legs realize the MPC's ground reaction force, swing
    legs fly their feet to the next footholds.

    Formulation: the stance feet's forces come from a small QP per tick
    (`control.whole_body_qp`, PIQP dense, at most 12 variables: the wanted force and
    attitude moment, friction pyramids about the terrain normal, normal force bounds,
    torque limits through Jᵀ), the closed-form split of `control.force_distribution`
    as its fallback (`stance_solver: split` uses the split alone); the torques are
    Jacobian transpose. It runs every `period` (the run's `simulation.controller_period`,
    by default the plant's 1 kHz).

    At every period (`period`, by default the plant's time step) a periodic discrete
    update reads the plant state and the latest `mpc_solution` and stores the actuation,
    which the `actuation` output holds until the next update (one step of delay):

    1. Schedule. The feet's phase at t comes from the solution's horizon: sample
       k = ⌊(t - t_0)/T⌋, step j = horizon.step_of_sample[k] (aerial: -1), the pair of
       step `first_step + j` (`quadruped.step_layout`, parity (first_step + j) % 2).
       No solution, or t outside the horizon: all four feet stand. The plan's stance
       is then corrected by the feet's contact (`control.contact_events`): early and
       late touchdown around a flight, and a take-off that leaves together, at the
       first of `takeoff_lead` before the plan's, the push-off's take-off velocity
       reached, or a stance leg at `takeoff_reach` of its length; the stance
       before a flight tracks the horizon `takeoff_lead` ahead.
    2. Net force. f = m (c̈_d - g + K_p (c_d - c) + K_d (ċ_d - ċ)), (c_d, ċ_d, c̈_d) the
       horizon sampled at t (the MPC's prediction between its solves), c the point-mass
       CoM (`com_height_offset`); or the `desired_grf` input when connected. Standing
       (no solution), c_d holds the CoM where standing began, at the nominal height.
       A stance a flight follows tracks c_d `takeoff_crouch` lower, and in its
       take-off window pushes vertically at least with the push-off law of
       `control.takeoff`: the acceleration that reaches, within the rise the stance
       legs have left and the time to the plan's take-off, the vertical velocity whose
       ballistic apex is the plan's (at most `takeoff_max_acceleration`). A foot
       that stands alone pushes along the line to the CoM (`single_foot_no_moment`).
    3. Support line. On two feet, f loses its component normal to the plane through
       the feet and the true CoM: Eq. (13) for the robot as it is, so that f has no
       moment about the support line around the CoM, the one moment two point feet
       cannot balance (without this the torso spins about the diagonal).
    4. Split. The stance feet share f so that the resultant acts at the CoP, where f's
       line of action through the true CoM meets the ground (on the plan, the planned
       CoP): two feet by the lever arms of its projection onto the segment between
       them, four by the least-norm weights with Σ w_i p_i = CoP. The attitude moment
       M = K_R e_R - K_ω ω - K_L L is added as a zero-sum force difference (least norm,
       `force_distribution.moment_difference`): e_R the rotation vector from the torso
       to roll = pitch = 0, yaw = heading, in the heading frame; L the whole robot's
       angular momentum about its CoM (damping L rather than the torso's ω keeps the
       heavy swing legs' momentum from being carried into the next stance). Each foot's
       force is then clipped to the friction cone (normal ≥ f_min, tangential ≤ margin μ normal).
       With `stance_solver: qp` this split is the fallback of the stance QP, which
       gets f and M (about the true CoM) and the legs' torque limits. On sloped
       ground the attitude target pitches the torso with the terrain under the hips
       (`max_terrain_pitch`).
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
       sideways by D sin(π s) (`swing.obstacle_detour`), so that the foot sphere keeps
       `swing_obstacle_margin` from its surface. In a flight the feet take the
       touchdown posture (`landing_reach`, `control.takeoff.landing_posture`): within
       reach of their hips, at a common gap above their own ground.
    7. Clip each joint's torque to its effort limit.

    Input ports:
        plant_state (nq + nv): the plant's state output.
        mpc_solution (abstract MpcSolution or None): from MpcSystem (or `PlanSource`).
            Optional: unconnected, the robot stands.
        desired_grf (3): optional; when connected, replaces the net force of step 2 [N].
    Output ports:
        actuation (12): joint torques for the plant's actuation input [N·m].
        measured_foothold (6): (valid, step, x, y, z, airborne): while every foot the
            plan has in stance stands on the ground, or after an early touchdown the
            feet of the next step, their contact points' midpoint on the terrain and
            the run's index of that step; valid = 0 otherwise. airborne = 1 after an
            early take-off, before the plan's flight [-, -, m, m, m, -].
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        robot: Robot,
        terrain: TerrainModel,
        *,
        obstacles: Sequence[Obstacle] = (),
        swing_height: float = 0.08,
        gains: ControllerGains | None = None,
        com_height_offset: float | None = None,
        period: float | None = None,
    ):
        """`plant`: the finalized plant of `multibody_world.add_multibody_quadruped`;
        `robot`, `terrain` (the run's TerrainModel), `obstacles`: the scenario's;
        `swing_height`: `simulation.swing_height` [m]; `period` [s]: the update period,
        by default the plant's time step; `gains`: by default `gains_for_plant(plant)`
        (the built-in model's ControllerGains scaled to the plant's robot)."""
        super().__init__()
        self._plant = plant
        self._gains = gains or gains_for_plant(plant)
        self._offset = resolve_com_height_offset(plant, com_height_offset)
        self._context = plant.CreateDefaultContext()
        self._terrain = terrain
        self._terrain_height = terrain.height
        self._flat = terrain.kind == "flat"
        self._robot = robot
        self._mu = float(robot.friction_coefficient)
        self._swing_height = float(swing_height)
        # The robot: its base, feet and leg joints, and its foot sphere radius [m].
        parts = robot_in_plant(plant)
        self._foot_radius = foot_radius = parts.description.foot_radius
        # Vertical cylinders a swing foot goes around, grown by the foot radius and the
        # margin.
        margin = self._gains.swing_obstacle_margin
        self._pillars = [
            Pillar(float(ob.center[0]), float(ob.center[1]), ob.radius + foot_radius + margin)
            for ob in obstacles
            if ob.kind == "vertical"
        ]
        model = parts.model
        self._mass = float(plant.CalcTotalMass(self._context, [model]))
        self._nq = plant.num_positions()
        self._nv = plant.num_velocities()
        torso = parts.base
        self._q_torso = torso.floating_positions_start()
        self._v_torso = torso.floating_velocities_start_in_v()
        self._world = plant.world_frame()
        self._foot_frames = [body.body_frame() for body in parts.feet]
        self._foot_bodies = list(parts.feet)
        # Velocity index of each leg's joints, (4, 3).
        self._leg_v = parts.v_index
        # Actuator k drives velocity index _u_v[k]; effort limits per actuator [N·m].
        B = plant.MakeActuationMatrix()
        self._u_v = np.argmax(B, axis=0)
        self._effort = np.array(
            [
                plant.get_joint_actuator(a).effort_limit()
                for a in plant.GetJointActuatorIndices(model)
            ]
        )
        # Effort limit per velocity index (inf where no actuator drives it) [N·m].
        self._effort_v = np.full(self._nv, np.inf)
        self._effort_v[self._u_v] = self._effort
        g = self._gains
        self._com_kp = np.asarray(g.com_kp, dtype=float)
        self._com_kd = np.asarray(g.com_kd, dtype=float)
        self._att_kp = np.asarray(g.attitude_kp, dtype=float)
        self._att_kd = np.asarray(g.attitude_kd, dtype=float)
        if g.stance_solver not in ("qp", "split"):
            raise ValueError(f"stance_solver: expected qp or split, got {g.stance_solver!r}")
        self._stance_qp = StanceQp(
            StanceQpWeights(
                moment_weight=(g.qp_moment_weight,) * 3,
                friction_margin=g.friction_margin,
                min_normal_force=g.min_normal_force,
                max_normal_force=g.max_normal_force,
            )
        )
        # Stance QP solves that failed (the split's forces were used instead) [-].
        self.qp_failures = 0
        # Per-horizon data, cached outside the Context (derived from an input only).
        self._info_key: tuple = (None, 0)
        self._info: HorizonSchedule | None = None

        nx = self._nq + self._nv
        self.plant_state_input = self.DeclareVectorInputPort(name="plant_state", size=nx)
        self.mpc_solution_input = self.DeclareAbstractInputPort(
            name="mpc_solution", model_value=AbstractValue.Make(None)
        )
        self.desired_grf_input = self.DeclareVectorInputPort(name="desired_grf", size=3)
        self._actuation_state = self.DeclareDiscreteState(len(self._u_v))
        # Memory: which feet were in stance at the last update (1/0), each foot's
        # lift-off time [s] and lift-off contact point (4 x 3) [m], the HoldPoint.
        self._stance_state = self.DeclareDiscreteState(np.ones(4))
        self._liftoff_time_state = self.DeclareDiscreteState(np.zeros(4))
        self._liftoff_position_state = self.DeclareDiscreteState(np.zeros(12))
        self._hold_state = self.DeclareDiscreteState(np.zeros(len(HoldPoint._fields)))
        # Per foot (`contact_events`): 1 standing since an early touchdown, 2 flying
        # since an early take-off, 0 neither.
        self._early_state = self.DeclareDiscreteState(np.zeros(4))
        # Per foot, coming down from a planned flight and not yet standing (1/0).
        self._landing_index = self.DeclareDiscreteState(np.zeros(4))
        # The measured foothold of the step in stance: (valid 1/0, step index, x, y, z).
        self._foothold_index = self.DeclareDiscreteState(np.zeros(6))
        self.actuation_output = self.DeclareStateOutputPort(
            name="actuation", state_index=self._actuation_state
        )
        self.measured_foothold_output = self.DeclareStateOutputPort(
            name="measured_foothold", state_index=self._foothold_index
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
        # The CoM position and velocity tracked at the last update [m, m/s].
        self.last_reference = np.zeros(6)
        self.last_contact = np.ones(4, dtype=bool)
        # Per foot, the horizon sample a swinging foot flies to (-1: past the horizon).
        self._swing_next = np.zeros(4, dtype=int)
        # Per foot, landing late from a flight: its swing reaches below its foothold.
        self._reaching = np.zeros(4, dtype=bool)
        # The plan's take-off time of the flight after this stance, when the tick is
        # in its take-off window [s] (None: not).
        self._takeoff_time: float | None = None
        self._takeoff_velocity = np.zeros(3)
        self._takeoff_height = 0.0
        # The push-off law's take-off velocity at this tick [m/s] (None: law off).
        self._pushoff_velocity: float | None = None
        # Whether the stance at this tick is one a flight follows (in the horizon).
        self._flight_next = False
        # Each leg's hip body: the child of its hip ab/adduction joint.
        self._leg_joint_names = parts.description.leg_joints
        self._hip_bodies = [
            plant.GetJointByName(names[0], model).child_body() for names in self._leg_joint_names
        ]
        self._plant_context_for_hips = self._context
        # Hip-to-foot-centre length of a straight leg [m], from the standing posture.
        self._leg_length = self._straight_leg_length(model)

    def _straight_leg_length(self, model) -> float:
        """The distance from the first leg's hip body to its foot with the leg's
        joints at zero (a straight leg) [m]."""
        ctx = self._plant.CreateDefaultContext()
        for name in self._leg_joint_names[0]:
            self._plant.GetJointByName(name, model).set_angle(ctx, 0.0)
        hip = self._plant.EvalBodyPoseInWorld(ctx, self._hip_bodies[0]).translation()
        foot = self._plant.EvalBodyPoseInWorld(ctx, self._foot_bodies[0]).translation()
        return float(np.linalg.norm(foot - hip))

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
    def _horizon_info(self, solution: MpcSolution) -> HorizonSchedule:
        # The cache holds the horizon itself, so that identity cannot be reused.
        key = (solution.horizon, int(solution.first_step))
        if self._info is not None and key[0] is self._info_key[0] and key[1] == self._info_key[1]:
            return self._info
        self._info = horizon_schedule(
            solution.horizon,
            _horizon_first_pair(solution),
            self._robot,
            self._terrain_height,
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
        was_stance = discrete_state.get_mutable_vector(self._stance_state).get_mutable_value()
        liftoff_time = discrete_state.get_mutable_vector(
            self._liftoff_time_state
        ).get_mutable_value()
        liftoff_position = (
            discrete_state.get_mutable_vector(self._liftoff_position_state)
            .get_mutable_value()
            .reshape(4, 3)
        )
        hold = HoldPoint(discrete_state.get_mutable_vector(self._hold_state).get_mutable_value())
        gains = self._gains

        solution = self.mpc_solution_input.Eval(context) if self._has_mpc(context) else None
        info = None
        k = -1
        if solution is not None and getattr(solution, "horizon", None) is not None:
            info = self._horizon_info(solution)
            k = int((t - info.t0) / info.dt + 1e-9) if t >= info.t0 else -1
            if not 0 <= k < info.n:
                info = None
        planned = self._all_stance if info is None else info.stance[k]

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
        v_feet = J @ v
        early = discrete_state.get_mutable_vector(self._early_state).get_mutable_value()
        self._reaching[:] = False
        self._takeoff_time = None
        self._flight_next = False
        if info is None:
            stance = planned
            early[:] = 0.0
        else:
            landing_state = discrete_state.get_mutable_vector(
                self._landing_index
            ).get_mutable_value()
            stance = self._contact_stance(
                info,
                k,
                t,
                planned,
                was_stance,
                early,
                p_feet,
                v_feet,
                liftoff_time,
                c_dot,
                landing_state,
            )
        legs = [i for i in range(4) if stance[i]]
        swing = [i for i in range(4) if not stance[i]]

        # Net force and the attitude target.
        if info is None:
            if hold.active == 0.0:
                hold.x, hold.y = c_pm[0], c_pm[1]
                hold.z = (
                    float(self._terrain_height(c_pm[0], c_pm[1])) + self._robot.nominal_com_height
                )
                hold.active = 1.0
            c_d, v_d, a_d = np.array([hold.x, hold.y, hold.z]), self._zero3, self._zero3
            heading = float(np.arctan2(R_WB[1, 0], R_WB[0, 0]))
        else:
            hold.active = 0.0
            c_d, v_d, a_d = info.sample(k, t)
            if self._takeoff_time is not None:
                # The stance before a flight tracks the plan `takeoff_lead` ahead: it
                # reaches the take-off velocity before the legs reach the end of their
                # reach (where a foot would leave the ground early).
                t_ref = t + gains.takeoff_lead
                k_ref = min(int((t_ref - info.t0) / info.dt + 1e-9), info.n - 1)
                c_d, v_d, a_d = info.sample(k_ref, t_ref)
            heading = float(info.heading[k])
            if self._flight_next and gains.takeoff_crouch > 0.0 and legs:
                c_d = c_d - (0.0, 0.0, self._crouch(c_d, legs))
            if legs and not planned.any():
                # Early touchdown in a planned flight: the landing's first stance
                # acceleration, from the measured state.
                nxt = info.next_stance[k][info.next_stance[k] >= 0]
                if nxt.size:
                    a_d = info.com_acceleration[int(nxt.min())]
        if self._has_desired_grf(context):
            f = np.array(self.desired_grf_input.Eval(context), dtype=float)
        elif legs:
            f = self._mass * (
                a_d - GRAVITY + self._com_kp * (c_d - c_pm) + self._com_kd * (v_d - c_dot)
            )
        else:
            f = np.zeros(3)
        self._pushoff_velocity = None
        if legs and self._takeoff_time is not None and gains.takeoff_max_acceleration > 0.0:
            f[2] = max(f[2], self._pushoff_force(legs, c_pm, c_dot, t))

        forces = np.zeros((4, 3))
        if legs:
            M = self._attitude_moment(
                R_WB,
                heading,
                v[self._v_torso : self._v_torso + 3],
                c,
                self._terrain_pitch(c, heading),
            )
            if self._flat:
                normals = self._up[: len(legs)]
            else:
                normals = self._terrain.normal(p_feet[legs, 0], p_feet[legs, 1])
            p_contact = p_feet[legs] - self._foot_radius * normals

            def split(f=f, M=M, p_contact=p_contact, normals=normals):
                return split_net_force(
                    f,
                    M,
                    p_contact,
                    normals,
                    c,
                    self._mu,
                    min_normal_force=gains.min_normal_force,
                    friction_margin=gains.friction_margin,
                    regularization=gains.force_regularization,
                )

            if gains.stance_solver == "qp":
                # The split is the QP's fallback only: computed when the QP fails.
                f_qp = f
                if gains.qp_support_line_projection and len(legs) == 2:
                    f_qp = onto_support_line_plane_eq13(f, p_contact, c)
                f_legs = self._solve_stance_qp(f_qp, M, legs, p_contact, normals, c, tau, split)
                f = f_legs.sum(axis=0)
            else:
                f, f_legs = split()
            if len(legs) == 1 and gains.single_foot_no_moment:
                f_legs = single_foot_force(f_legs[0], p_contact[0], c)[None, :]
                f = f_legs[0]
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
                tau -= self._foot_radius * (self._J_w[rows].T @ n_cross_T_f)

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
            targets = {}
            for leg in swing:
                if was_stance[leg] != 0.0:  # lift-off
                    liftoff_time[leg] = t
                    liftoff_position[leg] = p_feet[leg]
                    liftoff_position[leg, 2] -= self._foot_radius
                targets[leg] = self._swing_target(
                    info, k, leg, t, liftoff_time[leg], liftoff_position[leg], shift
                )
            if gains.landing_reach > 0.0 and info is not None:
                flying = [leg for leg in swing if not planned.any() or early[leg] == 2.0]
                self._touchdown_posture(targets, flying, c_dot)
            for leg in swing:
                p_d, v_d_foot = targets[leg]
                rows = slice(3 * leg, 3 * leg + 3)
                F[rows] = gains.swing_kp * (p_d - p_feet[leg]) + gains.swing_kd * (
                    v_d_foot - v_feet[rows]
                )
                idx = self._leg_v[leg]
                tau[idx] -= gains.swing_joint_damping * v[idx]
        tau += J.T @ F
        was_stance[:] = stance
        measured = discrete_state.get_mutable_vector(self._foothold_index).get_mutable_value()
        measured[:] = 0.0
        if info is not None:
            self._measure_foothold(measured, info, solution, k, planned, legs, early, p_feet)

        u = np.clip(tau[self._u_v], -self._effort, self._effort)
        discrete_state.get_mutable_vector(self._actuation_state).SetFromVector(u)
        self.last_grf = forces
        self.last_net_force = f
        self.last_reference = np.concatenate([c_d, v_d])

    def _touchdown_posture(self, targets: dict, flying: list, c_dot: np.ndarray) -> None:
        """The touchdown posture of the feet in a flight (`control.takeoff`): each
        foot's swing target held within `landing_reach` of the leg's length from its
        hip, and at least the common landing gap above its own ground (the feet of a
        landing touch down together, on a step's two levels too). Updates `targets`
        (leg -> (p_d, v_d)) in place; a held foot moves with the CoM."""
        if not flying:
            return
        reach = self._gains.landing_reach * self._leg_length
        r = self._foot_radius
        hips, grounds, gaps = {}, {}, []
        for leg in flying:
            hip = self._plant.EvalBodyPoseInWorld(self._context, self._hip_bodies[leg])
            hips[leg] = hip.translation()
            p_d = targets[leg][0]
            grounds[leg] = float(self._terrain_height(p_d[0], p_d[1]))
            gaps.append(lowest_reach_gap(hips[leg], p_d[:2], grounds[leg] + r, reach))
        gap = common_landing_gap(gaps)
        for leg in flying:
            p_d, v_d = targets[leg]
            p_d = p_d.copy()
            held = False
            if p_d[2] < grounds[leg] + r + gap:
                p_d[2] = grounds[leg] + r + gap
                held = True
            p_d, clamped = landing_posture(hips[leg], p_d, reach)
            targets[leg] = (p_d, c_dot if held or clamped else v_d)

    def _solve_stance_qp(self, f, M, legs, p_contact, normals, c, tau, split):
        """The stance feet's forces from the whole-body stance QP (`StanceQp`): the net
        force `f` (Eq. 13-projected on two feet) and the attitude moment `M` about the
        true CoM `c`, each leg's torque u = τ_leg - J_Cᵀ f_i within its effort limits
        (J_C the contact point's translational Jacobian on the leg's joints, τ the
        gravity compensation). The closed-form split (`split()`, returning the net force
        and the feet's forces) is the fallback."""
        jac, bias, effort = [], [], []
        for idx, leg in enumerate(legs):
            rows = slice(3 * leg, 3 * leg + 3)
            cols = self._leg_v[leg]
            n = normals[idx]
            # v_C = v_F + ω × (-r n) = v_F + r [n]× ω.
            J_C = self._J[rows, cols] + self._foot_radius * (_skew(n) @ self._J_w[rows][:, cols])
            jac.append(J_C)
            bias.append(tau[cols])
            effort.append(self._effort_v[cols])
        # The moment the QP is asked: about the true CoM, the one the torso turns about.
        out = self._stance_qp.solve(
            f,
            M,
            p_contact,
            normals,
            c,
            self._mu,
            jacobians=jac,
            bias=bias,
            effort=effort,
        )
        if out.status != "solved":
            self.qp_failures += 1
            return split()[1]
        return out.forces

    def _measure_foothold(self, measured, info, solution, k, planned, legs, early, p_feet):
        """The `measured_foothold` output: the step the feet stand on, and whether
        the robot took off early (see the port's description)."""
        sos = np.asarray(solution.horizon.step_of_sample)
        if planned.any() and not legs and np.any(early[planned] == 2.0):
            measured[5] = 1.0
            return
        if not legs or not all(self.last_contact[leg] for leg in legs):
            return
        if planned.any():
            pattern, j = planned, int(sos[k])
        else:  # an early touchdown: the feet of the next stance
            nxt = info.next_stance[k][info.next_stance[k] >= 0]
            if not nxt.size:
                return
            kn = int(nxt.min())
            pattern, j = info.stance[kn], int(sos[kn])
        if sorted(legs) != [i for i in range(4) if pattern[i]]:
            return
        # The midpoint of the contact points on the terrain (the MPC's Eq. 11 point).
        mid = p_feet[legs].mean(axis=0)[:2]
        measured[:5] = (
            1.0,
            int(solution.first_step) + j,
            mid[0],
            mid[1],
            float(self._terrain_height(mid[0], mid[1])),
        )

    def _contact_stance(
        self,
        info,
        k,
        t,
        planned,
        was_stance,
        early,
        p_feet,
        v_feet,
        liftoff_time,
        c_dot,
        landing_state,
    ) -> np.ndarray:
        """The feet standing at tick t: the plan's schedule corrected by the feet's
        contact (`contact_events.effective_stance`); updates the `early` flags."""
        if self._flat:
            normals = self._up
            ground = np.full(4, float(self._terrain_height(0.0, 0.0)))
        else:
            normals = self._terrain.normal(p_feet[:, 0], p_feet[:, 1])
            ground = np.array([float(self._terrain_height(x, y)) for x, y in p_feet[:, :2]])
        gap = (p_feet[:, 2] - ground) * normals[:, 2] - self._foot_radius
        speed = np.einsum("ij,ij->i", v_feet.reshape(4, 3), normals)
        contact = foot_in_contact(gap, speed)
        phase = np.zeros(4)
        took_off = np.zeros(4, dtype=bool)
        next_k = self._swing_next
        pre_flight_end = False
        self._takeoff_time = None
        self._flight_next = False
        for leg in range(4):
            if planned[leg]:
                took_off[leg] = early[leg] == 2.0
                k1 = k
                while k1 + 1 < info.n and info.stance[k1 + 1, leg]:
                    k1 += 1
                if k1 + 1 < info.n and not info.stance[k1 + 1].any():
                    t_end = info.t0 + (k1 + 1) * info.dt
                    self._flight_next = True
                    if t_end - t < self._gains.takeoff_window:
                        pre_flight_end = True
                        self._takeoff_time = t_end
                        self._takeoff_velocity = info.com_velocity[k1 + 1]
                        self._takeoff_height = float(info.com_position[k1 + 1][2])
                # A foot that took off early flies to its stance after this one.
                next_k[leg] = info.next_stance[k1 + 1, leg] if k1 + 1 < info.n else -1
            else:
                kn = info.next_stance[k, leg]
                next_k[leg] = kn
                t1 = info.t0 + kn * info.dt if kn >= 0 else info.t_end
                phase[leg] = (t - liftoff_time[leg]) / max(t1 - liftoff_time[leg], 1e-3)
        if not planned.any():
            landing_state[:] = 1.0  # a planned flight: every foot lands from it
        landing = landing_state != 0.0
        stance, touched = effective_stance(
            planned,
            was_stance != 0.0,
            contact,
            early == 1.0,
            phase,
            took_off,
            pre_flight_end,
            landing,
        )
        landing_state[stance] = 0.0
        if self._takeoff_time is not None and self._take_off_now(t, planned, p_feet, c_dot):
            stance &= ~planned
        self._reaching[:] = False
        for leg in range(4):
            if planned[leg] and not stance[leg]:
                if took_off[leg] or was_stance[leg] != 0.0:
                    early[leg] = 2.0  # took off early: flies until its next stance
                else:
                    next_k[leg] = k  # late touchdown: reach for this stance's foothold
                    self._reaching[leg] = True
            elif planned[leg]:
                early[leg] = 0.0
            else:
                early[leg] = 1.0 if touched[leg] else 0.0
        self.last_contact = contact
        return stance

    def _foothold_point(self, legs) -> np.ndarray:
        """The point-mass foothold of the stance feet: their contact points' midpoint
        (the MPC's measured foothold) [m]."""
        p = self._p_feet[legs].mean(axis=0)
        return p - (0.0, 0.0, self._foot_radius)

    def _crouch(self, c_d: np.ndarray, legs) -> float:
        """`takeoff_crouch`, less where it would take the point-mass leg ||c_d - p||
        below the plan's leg_length_min (Eq. 9, with LEG_BOUND_MARGIN), which the MPC
        would then find violated at its first sample [m]."""
        room = float(np.linalg.norm(c_d - self._foothold_point(legs)))
        room -= self._robot.leg_length_min + LEG_BOUND_MARGIN
        return min(self._gains.takeoff_crouch, max(0.0, room))

    def _pushoff_force(self, legs, c_pm, c_dot, t) -> float:
        """The vertical force of the push-off law (`control.takeoff`): m (a_z + g), a_z
        the acceleration that reaches the energy-equivalent take-off velocity within the
        rise the stance legs have left (at most `takeoff_max_acceleration`) [N]; sets
        the law's take-off velocity."""
        reach = self._gains.takeoff_reach * self._leg_length
        ctx = self._plant_context_for_hips
        rise = min(
            reach_rise(
                self._plant.EvalBodyPoseInWorld(ctx, self._hip_bodies[leg]).translation(),
                self._p_feet[leg],
                reach,
            )
            for leg in legs
        )
        # Nor past the plan's leg_length_max (Eq. 9) from the foothold, which the MPC
        # would find violated at its last stance sample.
        rise = min(
            rise,
            reach_rise(
                c_pm,
                self._foothold_point(legs),
                self._robot.leg_length_max - LEG_BOUND_MARGIN,
            ),
        )
        g = -float(GRAVITY[2])
        v_to = float(self._takeoff_velocity[2])
        time_left = self._takeoff_time - t
        height = min(rise, rise_before(float(c_dot[2]), v_to, time_left))
        v_req = energy_takeoff_velocity(self._takeoff_height, v_to, c_pm[2] + height, g)
        self._pushoff_velocity = v_req
        a = pushoff_acceleration(float(c_dot[2]), v_req, rise, time_left)
        return self._mass * (min(a, self._gains.takeoff_max_acceleration) + g) if a > 0 else 0.0

    def _take_off_now(self, t, planned, p_feet, c_dot) -> bool:
        """Whether the stance before a flight takes off at tick t: `takeoff_lead`
        before the plan's take-off, or once the CoM has the plan's vertical take-off
        velocity, or once a stance leg's hip-foot distance reaches `takeoff_reach` of
        the leg's length (a foot about to leave the ground alone)."""
        g = self._gains
        if t + g.takeoff_lead >= self._takeoff_time:
            return True
        v_to = self._takeoff_velocity[2]
        if self._pushoff_velocity is not None:
            v_to = self._pushoff_velocity
        if c_dot[2] >= v_to - 1e-3:
            return True
        ctx = self._plant_context_for_hips
        for leg in range(4):
            if planned[leg]:
                hip = self._plant.EvalBodyPoseInWorld(ctx, self._hip_bodies[leg]).translation()
                if np.linalg.norm(p_feet[leg] - hip) >= g.takeoff_reach * self._leg_length:
                    return True
        return False

    def _terrain_pitch(self, c: np.ndarray, heading: float) -> float:
        """The torso pitch that keeps the hips equally high above the terrain under
        them, along the heading: -atan((h_front - h_hind) / 2 L), clipped to
        ±`max_terrain_pitch` [rad] (0 on flat ground)."""
        if self._flat:
            return 0.0
        L = self._robot.hip_half_length
        u = np.array([np.cos(heading), np.sin(heading)])
        front = c[:2] + L * u
        hind = c[:2] - L * u
        rise = float(self._terrain_height(*front)) - float(self._terrain_height(*hind))
        limit = self._gains.max_terrain_pitch
        return float(np.clip(-np.arctan2(rise, 2.0 * L), -limit, limit))

    def _attitude_moment(
        self,
        R_WB: np.ndarray,
        heading: float,
        w_WB: np.ndarray,
        c: np.ndarray,
        pitch: float = 0.0,
    ) -> np.ndarray:
        """M = K_R e_R - K_ω ω - K_L L [N·m]: the attitude PD in the heading frame
        toward roll = pitch = 0, yaw = `heading`, and the damping of the whole robot's
        angular momentum L about its CoM `c` (in the controller's plant context)."""
        R_d = rotation_z(heading)
        if pitch != 0.0:
            cp, sp = np.cos(pitch), np.sin(pitch)
            R_d = R_d @ np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
        E = R_d @ R_WB.T
        e_W = 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
        M = R_d @ (self._att_kp * (R_d.T @ e_W) - self._att_kd * (R_d.T @ w_WB))
        if self._gains.momentum_kd > 0.0:
            L = self._plant.CalcSpatialMomentumInWorldAboutPoint(self._context, c).rotational()
            M -= self._gains.momentum_kd * L
        return M

    def _has_mpc(self, context) -> bool:
        if self._mpc_connected is None:
            self._mpc_connected = self.mpc_solution_input.HasValue(context)
        return self._mpc_connected

    def _has_desired_grf(self, context) -> bool:
        if self._grf_connected is None:
            self._grf_connected = self.desired_grf_input.HasValue(context)
        return self._grf_connected

    def _swing_target(self, info, k, leg, t, t0, p0, shift) -> tuple[np.ndarray, np.ndarray]:
        """Desired position and velocity of a swing foot's sphere centre [m, m/s], for a
        swing that left contact point p0 at time t0."""
        if info is None:
            return p0 + (0.0, 0.0, self._foot_radius), np.zeros(3)
        kn = self._swing_next[leg]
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
        p[2] += self._foot_radius
        if self._reaching[leg]:
            # Late touchdown: reach down until the foot meets the ground.
            p[2] -= self._gains.touchdown_reach
        # Feed-forward velocity of the arc (its terrain clamp ignored).
        v = np.zeros(3)
        if s < 1.0:
            ds_dt = 1.0 / duration
            v[:2] = (30.0 * s * s * (1.0 - s) ** 2 * ds_dt) * (p1[:2] - p0[:2])
            z_top = max(p0[2], p1[2]) + self._swing_height
            z_from = p0[2] if s <= 0.5 else p1[2]
            v[2] = (z_top - z_from) * np.pi * np.cos(np.pi * s) * ds_dt
        if self._pillars and 0.0 < s < 1.0:
            bump, n = obstacle_detour(p0, p1, self._pillars, self._gains.swing_max_detour)
            if bump > 0.0:
                p[:2] += bump * np.sin(np.pi * s) * n
                v[:2] += bump * np.pi * np.cos(np.pi * s) / duration * n
        return p, v


# ----------------------------------------------------------------------------------
# Gains for a robot of another size.


@dataclass(frozen=True)
class RobotScale:
    """What the gains are scaled by: a robot's total mass m [kg], the composite
    rotational inertia of the whole robot about its CoM in the standing posture,
    diagonal in the base frame (I_xx, I_yy, I_zz) [kg·m²], the mass of one leg [kg] and
    the leg reach R (the standing base height, `RobotDescription.standing_base_height`,
    the built-in model's 0.54 m) [m]."""

    mass: float
    inertia: tuple
    leg_mass: float
    reach: float


def robot_scale(plant: MultibodyPlant) -> RobotScale:
    """The RobotScale of the robot in `plant`, in its default (standing) posture."""
    parts = robot_in_plant(plant)
    context = plant.CreateDefaultContext()
    mass = float(plant.CalcTotalMass(context, [parts.model]))
    c = plant.CalcCenterOfMassPositionInWorld(context, [parts.model])
    R_WB = plant.EvalBodyPoseInWorld(context, parts.base).rotation().matrix()
    inertia = np.zeros((3, 3))
    for index in plant.GetBodyIndices(parts.model):
        body = plant.get_body(index)
        M_BBo_B = body.CalcSpatialInertiaInBodyFrame(context)
        X_WB = plant.EvalBodyPoseInWorld(context, body)
        M_W = M_BBo_B.ReExpress(X_WB.rotation()).Shift(c - X_WB.translation())
        inertia += M_W.CalcRotationalInertia().CopyToFullMatrix3()
    inertia = R_WB.T @ inertia @ R_WB
    # A leg: every body outboard of its hip ab/adduction joint.
    hips = [
        plant.GetJointByName(leg[0], parts.model).index() for leg in parts.description.leg_joints
    ]
    leg_bodies = plant.GetBodiesKinematicallyAffectedBy(hips)
    leg_mass = sum(plant.get_body(i).default_mass() for i in leg_bodies) / 4.0
    return RobotScale(
        mass=mass,
        inertia=tuple(float(v) for v in np.diag(inertia)),
        leg_mass=float(leg_mass),
        reach=float(parts.description.standing_base_height),
    )


def scaled_gains(gains: ControllerGains, ref: RobotScale, robot: RobotScale) -> ControllerGains:
    """`gains` (tuned for the robot `ref`) carried over to `robot` by dynamic similarity:
    time scales with sqrt(R/g), so a frequency ω with f = sqrt(R_ref / R); stiffnesses
    and dampings carry the mass or inertia they act on:

        com_kp ∝ f², com_kd ∝ f, momentum_kd ∝ f            (per unit mass)
        attitude_kp_i ∝ I_ii f², attitude_kd_i ∝ I_ii f     (whole-robot inertia)
        swing_kp ∝ m_leg f², swing_kd ∝ m_leg f, swing_joint_damping ∝ m_leg R² f
        foothold_kv ∝ 1/f; foothold_max_shift, swing margins ∝ R; regularization ∝ R²
        min_normal_force ∝ m

    (foothold_kp and friction_margin are dimensionless and stay)."""
    f = float(np.sqrt(ref.reach / robot.reach))
    length = robot.reach / ref.reach
    leg = robot.leg_mass / ref.leg_mass
    inertia = np.asarray(robot.inertia) / np.asarray(ref.inertia)
    return ControllerGains(
        com_kp=tuple(float(v) * f * f for v in gains.com_kp),
        com_kd=tuple(float(v) * f for v in gains.com_kd),
        attitude_kp=tuple(float(v * r) * f * f for v, r in zip(gains.attitude_kp, inertia)),
        attitude_kd=tuple(float(v * r) * f for v, r in zip(gains.attitude_kd, inertia)),
        momentum_kd=gains.momentum_kd * f,
        swing_kp=gains.swing_kp * leg * f * f,
        swing_kd=gains.swing_kd * leg * f,
        swing_joint_damping=gains.swing_joint_damping * leg * length**2 * f,
        foothold_kp=gains.foothold_kp,
        foothold_kv=gains.foothold_kv / f,
        foothold_max_shift=gains.foothold_max_shift * length,
        swing_obstacle_margin=gains.swing_obstacle_margin * length,
        swing_max_detour=gains.swing_max_detour * length,
        min_normal_force=gains.min_normal_force * robot.mass / ref.mass,
        friction_margin=gains.friction_margin,
        force_regularization=gains.force_regularization * length**2,
        takeoff_crouch=gains.takeoff_crouch * length,
        takeoff_max_acceleration=gains.takeoff_max_acceleration,
        landing_reach=gains.landing_reach,
        single_foot_no_moment=gains.single_foot_no_moment,
    )


def gains_for_plant(plant: MultibodyPlant) -> ControllerGains:
    """ControllerGains for the robot in `plant`: the defaults (tuned on the built-in
    model) as they are for the built-in model, `scaled_gains` from it for another."""
    description = robot_in_plant(plant).description
    if description.model == BUILTIN:
        return ControllerGains()
    return scaled_gains(ControllerGains(), _builtin_scale(), robot_scale(plant))


@functools.lru_cache(maxsize=1)
def _builtin_scale() -> RobotScale:
    plant = MultibodyPlant(time_step=0.0)
    add_quadruped(plant)
    plant.Finalize()
    return robot_scale(plant)
