"""The whole-body controller of the multibody quadruped: stance legs realize the MPC's
ground reaction force, swing legs fly their feet to the next footholds (the force split
is `control.force_distribution`, the swing's way around pillars `control.swing`). Its
stance methods are in `controller_stance`, its take-off and flight in
`controller_flight`, its swing target in `controller_swing`, its gains in
`controller_gains`."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.common.containers import namedview
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from drake_locomotion.control.force_distribution import (
    onto_support_line_plane_eq13,
    split_net_force,
)
from drake_locomotion.control.horizon import HorizonSchedule, ScheduleLists
from drake_locomotion.control.swing import Pillar
from drake_locomotion.control.takeoff import single_foot_force
from drake_locomotion.control.torque_limits import limit_swing_forces
from drake_locomotion.control.whole_body_qp import StanceQp, StanceQpWeights
from drake_locomotion.multibody_world import resolve_com_height_offset
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.quadruped import robot_in_plant
from drake_locomotion.reactive.mpc import MpcSolution
from drake_locomotion.scenario import Obstacle, Robot
from drake_locomotion.systems.controller_flight import FlightPhases
from drake_locomotion.systems.controller_gains import (  # noqa: F401 - re-exported
    ControllerGains,
    RobotScale,
    gains_for_plant,
    robot_scale,
    scaled_gains,
)
from drake_locomotion.systems.controller_inputs import (  # noqa: F401 - re-exported
    ControllerInputs,
    _horizon_first_pair,
)
from drake_locomotion.systems.controller_stance import StancePhases
from drake_locomotion.systems.controller_swing import SwingTargets
from drake_locomotion.systems.controller_torque import TorqueDecision, TorqueTicks
from drake_locomotion.terrain import TerrainModel

# The point the CoM is held at while standing (no horizon): whether it is set (1/0) and
# where (x, y, z) [m]; a discrete state group of the controller, with the feet's stance
# at the last update, lift-off times and lift-off contact points.
HoldPoint = namedview("HoldPoint", ["active", "x", "y", "z"])
# The cyclic index shifts of a cross product: (a × b)_i = a_{i+1} b_{i+2} - a_{i+2} b_{i+1}.
_NEXT = np.array([1, 2, 0])
_PREV = np.array([2, 0, 1])


class QuadrupedController(
    ControllerInputs, StancePhases, FlightPhases, SwingTargets, TorqueTicks, LeafSystem
):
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
    which the `actuation` output holds until the next update (a zero-order hold over one period):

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
       (`max_terrain_pitch`), with `straddle_pitch_time` along a fed-forward pitch
       reference (`controller_stance._stance_pitch`).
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
       `swing_obstacle_margin` from its surface. With `walk_line_max_offset` a
       walking pair's landing line moves across itself so that its point-foot stance
       leaves with the horizon's velocity (`controller_swing._walking_line_offset`;
       on by default, 0.05 m). In a flight the feet take the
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
        # f_terr(x, y) as a float, and the terrain's normal rows where it is constant.
        self._terrain_height = terrain.scalar_height()
        normal = terrain.constant_normal()
        self._normal_rows = None if normal is None else [np.tile(normal, (n, 1)) for n in range(5)]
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
        # The whole robot's pitch inertia about its CoM, standing [kg·m²].
        self._inertia_yy = (
            robot_scale(plant).inertia[1]
            if self._gains.takeoff_pitch_momentum > 0.0 or self._gains.straddle_pitch_time > 0.0
            else 0.0
        )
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
        # The same per axis as floats, and g [m/s²].
        self._com_kp_of = np.broadcast_to(self._com_kp, 3).tolist()
        self._com_kd_of = np.broadcast_to(self._com_kd, 3).tolist()
        self._gravity = np.asarray(GRAVITY, dtype=float).tolist()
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
            ),
            shortcut=g.qp_shortcut,
        )
        # Stance QP solves that failed (the split's forces were used instead) [-].
        self.qp_failures = 0
        # Ticks that decided (`controller_torque`; every tick with force_every = 1) [-].
        self.decisions = 0
        # Per-horizon data, cached outside the Context (derived from an input only).
        self._info_key: tuple = (None, 0)
        self._info: HorizonSchedule | None = None
        # The solution `_info` was last returned for (held: its identity is the key).
        self._info_solution: MpcSolution | None = None
        self._schedule_lists: ScheduleLists | None = None
        self._flat_height = float(terrain.height(0.0, 0.0))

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
        # The groups' indices as ints (DiscreteValues.get_mutable_value takes them).
        self._actuation_group = int(self._actuation_state)
        self._stance_group = int(self._stance_state)
        self._liftoff_time_group = int(self._liftoff_time_state)
        self._liftoff_position_group = int(self._liftoff_position_state)
        self._hold_group = int(self._hold_state)
        self._early_group = int(self._early_state)
        self._landing_group = int(self._landing_index)
        self._foothold_group = int(self._foothold_index)
        self._period = float(period or plant.time_step())
        # Decisions every `force_every` ticks, torques from them at every tick
        # (`controller_torque`); the last decision.
        self._force_every = int(self._gains.force_every)
        if self._force_every < 1:
            raise ValueError(f"force_every: expected >= 1, got {self._force_every}")
        self._decision: TorqueDecision | None = None
        # Its adaptive triggers (`controller_torque`), and the horizon whose planned
        # contact changes' samples are kept.
        self._split_adaptive = bool(self._gains.split_adaptive)
        self._split_step_window = float(self._gains.split_step_window)
        self._switch_info = None
        self._switch_samples: list = []
        # The planned stance of the last decision's sample and the time it began [s].
        self._switch_planned: list | None = None
        self._switch_last = -np.inf
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._period, offset_sec=0.0, update=self._update
        )
        self._torso = torso
        self._zero3 = np.zeros(3)
        self._eye3 = np.eye(3)
        self._all_stance = np.ones(4, dtype=bool)
        self._up = np.array([[0.0, 0.0, 1.0]] * 4)
        # Its first n rows per n, the same arrays at every tick (the stance QP keys its
        # rows on them).
        self._up_rows = [self._up[:n] for n in range(5)]
        # r n of those rows: the contact points' offset below the sphere centres [m].
        self._up_offsets = [self._foot_radius * up for up in self._up_rows]
        self._neg_effort = -self._effort
        # The normal rows the stance QP's [n]× were last built for, and those [n]×.
        self._skews_of: tuple = (None, None)
        # The attitude target of the last (heading, pitch): R_d and its transpose.
        self._attitude_key: tuple | None = None
        self._attitude_target: tuple = ()
        self._tau_clip = np.zeros(len(self._effort))
        # Scratch arrays: the feet's translational and angular Jacobians, their centres.
        self._J = np.zeros((12, self._nv))
        self._J_w = np.zeros((12, self._nv))
        self._p_feet = np.zeros((4, 3))
        # Each foot's rows in those (4, 3), each leg's joint columns (a slice where
        # they are contiguous, as in the built-in model).
        self._leg_rows = np.arange(12).reshape(4, 3)
        # Per tuple of stance legs: the stance QP's gather indices (`_solve_stance_qp`),
        # and the legs' index array with their rows in F (and those rows' x and y).
        self._legs_index: dict[tuple, tuple] = {}
        self._stance_index: dict[tuple, tuple] = {}
        self._leg_cols = [
            slice(int(ix[0]), int(ix[-1]) + 1) if np.all(np.diff(ix) == 1) else ix
            for ix in self._leg_v
        ]
        # Whether the optional inputs are connected (asked once: wiring is fixed).
        self._mpc_connected: bool | None = None
        self._grf_connected: bool | None = None
        # Last update's figures, for tests and logs (not part of the Context).
        self.last_grf = np.zeros((4, 3))
        self.last_net_force = np.zeros(3)
        # The CoM position and velocity tracked at the last update [m, m/s]
        # (`last_reference`).
        self._last_reference = (np.zeros(3), np.zeros(3))
        self.last_contact = np.ones(4, dtype=bool)
        # Per foot, the horizon sample a swinging foot flies to (-1: past the horizon).
        self._swing_next = np.zeros(4, dtype=int)
        # Per foot, landing late from a flight: its swing reaches below its foothold.
        self._reaching = np.zeros(4, dtype=bool)
        # Per foot, its swing held off higher ground this tick (`edge_clearance_progress`).
        self._edge_held = np.zeros(4, dtype=bool)
        # The walking line offset of the last horizon (`_walking_line_offset`): (the
        # HorizonSchedule it was solved on, the swing legs, its shift or None), and
        # every solve's (time, offset, converged).
        self._walk_line: tuple | None = None
        self.walk_line_solves: list = []
        # The plan's take-off time of the flight after this stance, when the tick is
        # in its take-off window [s] (None: not).
        self._takeoff_time: float | None = None
        self._takeoff_velocity = np.zeros(3)
        self._takeoff_height = 0.0
        # `takeoff_arc_stroke`: the horizon's take-off knot (z, v, t, xy) of the flight
        # after this stance when the tick is in its last `control.takeoff.ARC_WINDOW`.
        self._arc_takeoff: tuple | None = None
        # The push-off law's take-off velocity at this tick [m/s] (None: law off).
        self._pushoff_velocity: float | None = None
        # `takeoff_timed_push`: the window's lowest reference height [m] (None: out of
        # a window) and whether the timed push has started.
        self._timed_low: float | None = None
        self._timed_pushing = False
        # `takeoff_arc_stroke`: the stroke's push-off (acceleration [m/s²], v* [m/s]) at
        # this tick (None: off or out of a window), and per tick of it (t, z_reach, t*,
        # v*, a).
        self._arc_push: tuple[float, float] | None = None
        self.arc_strokes: list = []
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
    def last_reference(self) -> np.ndarray:
        """The CoM position and velocity the last update tracked (6) [m, m/s]."""
        return np.concatenate(self._last_reference)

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

    # -- the update -------------------------------------------------------------------
    def _update(self, context, discrete_state) -> None:
        t = context.get_time()
        if not self._decision_due(context, t) and self._torque_tick(context, discrete_state, t):
            return
        self.decisions += 1
        plant, ctx = self._plant, self._context
        x = self.plant_state_input.Eval(context)
        plant.SetPositionsAndVelocities(ctx, x)
        v = x[self._nq :]
        # The discrete state groups, as writable views.
        value = discrete_state.get_mutable_value
        was_stance = value(self._stance_group)
        liftoff_time = value(self._liftoff_time_group)
        liftoff_position = value(self._liftoff_position_group).reshape(4, 3)
        hold = value(self._hold_group)  # a HoldPoint: active, x, y, z
        early = value(self._early_group)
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
        J, J_w = self._J, self._J_w
        p_feet = self._p_feet
        kv, world, zero3 = JacobianWrtVariable.kV, self._world, self._zero3
        for i, (frame, body) in enumerate(zip(self._foot_frames, self._foot_bodies)):
            Ji = plant.CalcJacobianSpatialVelocity(ctx, kv, frame, zero3, world, world)
            J[3 * i : 3 * i + 3] = Ji[3:]
            J_w[3 * i : 3 * i + 3] = Ji[:3]
            p_feet[i] = plant.EvalBodyPoseInWorld(ctx, body).translation()
        F = np.zeros(12)  # force the actuators put on each foot [N]
        v_feet = J @ v
        self._reaching[:] = False
        self._edge_held[:] = False
        self._takeoff_time = None
        self._flight_next = False
        if info is None:
            stance = planned
            early[:] = 0.0
        else:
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
                value(self._landing_group),
            )
        stance_list = stance.tolist()
        legs = [i for i in range(4) if stance_list[i]]
        swing = [i for i in range(4) if not stance_list[i]]
        # The stance legs' index array and their rows in F (12) (kept per tuple of legs:
        # an index array gathers faster than a list, the same elements).
        legs_index = self._legs_index.get(tuple(legs))
        if legs_index is None:
            ix = np.array(legs, dtype=np.intp)
            rows_of = self._leg_rows[ix].ravel()
            legs_index = self._legs_index[tuple(legs)] = (ix, rows_of, rows_of[0::3], rows_of[1::3])
        legs_ix = legs_index[0]

        # Net force and the attitude target.
        self._arc_push = None
        if info is None:
            if hold[0] == 0.0:
                hold[1], hold[2] = c_pm[0], c_pm[1]
                hold[3] = self._height_at(c_pm[0], c_pm[1]) + self._robot.nominal_com_height
                hold[0] = 1.0
            c_d, v_d, a_d = hold[1:4].copy(), zero3, zero3
            heading = float(np.arctan2(R_WB[1, 0], R_WB[0, 0]))
        else:
            hold[0] = 0.0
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
            if gains.takeoff_timed_push:
                c_d, v_d, a_d = self._timed_push_hold(c_d, v_d, a_d)
            if gains.takeoff_arc_stroke > 0.0 and self._arc_takeoff is not None and legs:
                c_d, v_d, a_d = self._arc_stroke_reference(c_d, v_d, a_d, legs, c_pm, c_dot, t)
            if legs and not self._schedule_lists.any_stance[k]:
                # Early touchdown in a planned flight: the landing's first stance
                # acceleration, from the measured state.
                nxt = info.next_stance[k][info.next_stance[k] >= 0]
                if nxt.size:
                    a_d = info.com_acceleration[int(nxt.min())]
        if self._has_desired_grf(context):
            f = np.array(self.desired_grf_input.Eval(context), dtype=float)
        elif legs:
            # m (c̈_d - g + K_p (c_d - c) + K_d (ċ_d - ċ)), per axis in floats.
            m, g_, kp_, kd_ = self._mass, self._gravity, self._com_kp_of, self._com_kd_of
            cd, vd, ad = c_d.tolist(), v_d.tolist(), a_d.tolist()
            cp, cv = c_pm.tolist(), c_dot.tolist()
            f = np.array(
                [
                    m * (ad[i] - g_[i] + kp_[i] * (cd[i] - cp[i]) + kd_[i] * (vd[i] - cv[i]))
                    for i in range(3)
                ]
            )
        else:
            f = np.zeros(3)
        self._pushoff_velocity = None
        in_window = self._takeoff_time is not None or self._arc_push is not None
        if legs and in_window and gains.takeoff_max_acceleration > 0.0:
            f[2] = max(f[2], self._pushoff_force(legs, c_pm, c_dot, t))

        forces = np.zeros((4, 3))
        stance_rows = stance_force = f_x_n = None
        if legs:
            w_WB = v[self._v_torso : self._v_torso + 3]
            pitch, track = self._stance_pitch(t, c, heading, R_WB, w_WB, legs)
            momentum = self._takeoff_momentum_target(heading) if info is not None else None
            # In a take-off window the whole robot's momentum is damped toward the
            # flight's (the pitch target held): the torso's rate alone let the swing
            # legs' nose-up momentum into the flight (-1.9 N·m·s, 19° by the apex).
            M = self._attitude_moment(
                R_WB, heading, w_WB, c, pitch, momentum, track if momentum is None else None
            )
            if self._flat:
                normals = self._up_rows[len(legs)]
                p_contact = p_feet[legs_ix] - self._up_offsets[len(legs)]
            else:
                normals = self._ground_normals(p_feet, legs)
                p_contact = p_feet[legs_ix] - self._foot_radius * normals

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
                f = np.add.reduce(f_legs, axis=0)  # f_legs.sum(axis=0)
            else:
                f, f_legs = split()
            if len(legs) == 1 and gains.single_foot_no_moment:
                f_legs = single_foot_force(f_legs[0], p_contact[0], c)[None, :]
                f = f_legs[0]
            forces[legs_ix] = f_legs
            # The leg pushes the ground with -f at the contact point C = F - r n:
            # v_C = v_F + r [n]× ω, so J_Cᵀ(-f) = -J_Fᵀ f - r J_ωᵀ ([n]×ᵀ f), with
            # [n]×ᵀ f = f × n.
            rows = stance_rows = legs_index[1]
            F[rows] = stance_force = -f_legs.ravel()
            if gains.stance_slip_kd > 0.0 and info is not None:
                self._slip_damping(F, legs, v_feet, normals)
            f_x_n = np.zeros(12)
            if self._flat:
                # f × ẑ = (f_y, -f_x, 0), what the general form gives on n = ẑ.
                f_x_n[legs_index[2]] = f_legs[:, 1]
                f_x_n[legs_index[3]] = -f_legs[:, 0]
            else:
                f_x_n[rows] = (
                    f_legs[:, _NEXT] * normals[:, _PREV] - f_legs[:, _PREV] * normals[:, _NEXT]
                ).ravel()
            tau -= self._foot_radius * (J_w.T @ f_x_n)

        if swing:
            shift = self._zero3
            # A failed period's horizon (gains.failed_foothold_max_shift > 0): the
            # feedback may shift further and the walking landing line is not used.
            failed = gains.failed_foothold_max_shift > 0.0 and not getattr(
                solution, "success", True
            )
            if info is not None:
                shift = self._foothold_feedback_shift(c_pm, c_d, c_dot, v_d, failed)
            targets = {}
            if gains.flight_carry_free_feet > 0.0 and info is not None:
                self._carry_free_feet(legs, swing, liftoff_position, c_pm, k)
            if gains.walk_line_max_offset > 0.0 and info is not None and not failed:
                line = self._walking_line_offset(info, k, t, swing, legs, c, c_dot, p_feet)
                size = 0.0 if line is None else float(np.hypot(line[0], line[1]))
                if size > 0.0:
                    # The line's offset replaces the foothold feedback across the line.
                    n = line / size
                    shift = shift - (shift @ n) * n + line
            for leg in swing:
                if was_stance[leg] != 0.0:  # lift-off
                    liftoff_time[leg] = t
                    liftoff_position[leg] = p_feet[leg]
                    liftoff_position[leg, 2] -= self._foot_radius
                targets[leg] = self._swing_target(
                    info, k, leg, t, liftoff_time[leg], liftoff_position[leg], shift
                )
            if gains.landing_reach > 0.0 and info is not None:
                in_flight = not self._schedule_lists.any_stance[k]
                flying = [leg for leg in swing if in_flight or early[leg] == 2.0]
                landed = self._landing_foothold(info, targets, flying, legs, k, t, c, c_dot, shift)
                if not landed and getattr(solution, "success", True):  # not a failed horizon
                    self._landing_cop_shift(info, targets, flying)
                self._touchdown_posture(targets, flying, c_dot, t, info, swing, c_pm)
            kp, kd, damping = gains.swing_kp, gains.swing_kd, gains.swing_joint_damping
            for leg in swing:
                p_d, v_d_foot = targets[leg]
                rows = slice(3 * leg, 3 * leg + 3)
                F[rows] = kp * (p_d - p_feet[leg]) + kd * (v_d_foot - v_feet[rows])
                cols = self._leg_cols[leg]
                tau[cols] -= damping * v[cols]
            if gains.torque_limit_fraction < 1.0:
                limit_swing_forces(
                    F, tau, J, swing, self._leg_cols, self._effort_v, gains.torque_limit_fraction
                )
        tau += J.T @ F
        if not legs and info is not None and gains.flight_attitude_kp > 0.0:
            self._flight_attitude(tau, v, R_WB, heading, c, info)
        if self._force_every > 1:
            self._decision = TorqueDecision(
                t,
                stance_rows,
                stance_force,
                f_x_n,
                [(leg, *targets[leg]) for leg in swing] if swing else [],
                contact=None if info is None else self.last_contact.copy(),
            )
            if self._split_adaptive:
                decision = self._decision
                decision.solution = solution
                decision.failed = solution is not None and not getattr(solution, "success", True)
                if info is not None:
                    decision.switches = self._planned_switches(info, k)
        was_stance[:] = stance
        measured = value(self._foothold_group)
        measured[:] = 0.0
        if info is not None:
            self._measure_foothold(measured, info, solution, k, planned, legs, early, p_feet)

        tau_u = tau[self._u_v]
        np.minimum(
            np.maximum(tau_u, self._neg_effort, out=self._tau_clip),
            self._effort,
            out=value(self._actuation_group),
        )
        if self._force_every > 1:
            ratio = float(np.max(np.abs(tau_u) / self._effort))
            self._decision.stressed = ratio > gains.split_torque_ratio
        self.last_grf = forces
        self.last_net_force = f
        self._last_reference = (c_d, v_d)
