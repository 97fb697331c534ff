"""The whole-body controller's gains (`ControllerGains`) and their scaling from the
built-in model to a real robot by dynamic similarity (`scaled_gains`, `gains_for_plant`)."""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_locomotion.planning.leg_rows import STRADDLE_TORSO_PITCH
from drake_locomotion.quadruped import add_quadruped, robot_in_plant
from drake_locomotion.robots.catalog import BUILTIN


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
    # A swing foot is held off higher ground (a step's riser) until its sphere's bottom
    # is this much above it (times the arc's sin(π s)), and this much plus its radius
    # away from it horizontally (`swing.edge_clearance_progress`) [m].
    swing_edge_clearance: float = 0.04
    # True: that hold reads the lower of the arc's bottom and the measured sphere's (the
    # swing PD lags the arc's rise by up to 9 cm at step_walk's edge, so a hold released
    # on the arc alone drove the foot into the riser's corner; round 19). False: the arc's.
    swing_edge_measured: bool = False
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
    # Whether the stance QP answers from its unconstrained minimizer when that meets
    # every row (`StanceQp`'s interior shortcut: the QP's exact solution, PIQP's to
    # 1e-3 N; the multibody loop about 1.2x faster). Off: push_recovery_2x is so close
    # to its limits that this difference turns its reaching into a fall.
    qp_shortcut: bool = False
    # The controller decides (contact events, net force, attitude, stance QP, swing
    # targets) every this many ticks and turns the last decision into torques with
    # fresh kinematics at the others (`controller_torque`) [-]; 1: every tick decides.
    # 2 with `split_adaptive` (round 18): the 18-row table and 9 push phases at 3x reach
    # as with 1, and the multibody loop runs faster (docs/notes/speed.md, README).
    force_every: int = 2
    # ... except after a tick whose torques used more than this fraction of a joint's
    # effort limit (a hard push): the next tick decides [-].
    split_torque_ratio: float = 0.5
    # ... and (with force_every > 1) at the first tick of a new MPC solution, while the
    # solution is a failed period's, and within `split_step_window` after a planned
    # contact change of the horizon (`controller_torque`'s adaptive triggers) [-].
    split_adaptive: bool = True
    # The window after a planned contact change in which every tick decides [s].
    split_step_window: float = 0.01
    # Largest normal force of a stance foot in the stance QP [N].
    max_normal_force: float = 1500.0
    # A swing leg's joint torques are kept within this fraction of their effort limits
    # before the clip (`control.torque_limits`: its PD force scaled down); 1: off [-].
    torque_limit_fraction: float = 0.95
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
    # Largest torso pitch toward the terrain's rise under the hips [rad] (the straddle
    # rows of Eq. 9 plan with the same pitch).
    max_terrain_pitch: float = STRADDLE_TORSO_PITCH
    # With this time T > 0, a stance whose terrain pitch is not level on a terrain that
    # is not a plane (a step's edge under the hips; on a slope it stays a set point)
    # follows a quintic pitch reference reaching it within T (from the torso's pitch
    # and rate at the stance's start), with the reference's rate and acceleration fed
    # forward and the torso's pitch rate damped instead of the whole robot's momentum
    # about the heading's y axis (`controller_stance._stance_pitch`; outside a take-off
    # window) [s] (0: off, the terrain pitch as a set point).
    straddle_pitch_time: float = 0.0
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
    # With the push-off law: in the take-off window the stance holds its height at the
    # window's lowest reference (it does not rise with the MPC's) and the push starts
    # only once the time left to the plan's take-off is what the stroke to the legs'
    # reach needs, 2 (h_reach - c_z) / (v_z + v_req) (`control.takeoff.
    # timed_push_starts`): it leaves at the plan's time from the stance's low
    # (pair with a longer `takeoff_window`, e.g. 0.25 s) [-].
    takeoff_timed_push: bool = False
    # With a_leg > 0: the stance before a flight aims its push at the legs' reach on
    # the plan's flight arc (`control.takeoff.arc_stroke`): it leaves where its legs
    # run out of reach at the arc's point of that height (the plan's flight energy,
    # apex and landing time), its stroke at a_leg backward from there (the stroke's
    # low held before it) [m/s²] (0: off, the push-off law above).
    takeoff_arc_stroke: float = 0.0
    # With `takeoff_arc_stroke`: the stroke also pushes horizontally toward the plan's
    # landing place (`control.takeoff.landing_place_acceleration`) [-].
    takeoff_arc_stroke_xy: bool = False
    # A foot in a flight (planned, or after an early take-off) is held within this
    # fraction of the leg's length from its hip, and the feet of a landing at a common
    # gap above their own ground: the touchdown posture (0: off) [-].
    landing_reach: float = 0.95
    # In a flight, the landing pair's feet move across their support line (at most
    # this far [m], 0: off) so that the line passes through the CoP of the horizon's
    # first stance sample (`control.takeoff.landing_line_shift`): the MPC's Eq. (13)
    # strip (mpc.support_line, half-width 0.025 m) lets that CoP sit off the line, two
    # point feet cannot (the force then loses its part across the line).
    landing_cop_max_shift: float = 0.025
    # A foot in its touchdown posture (held at the landing gap or within reach) keeps
    # its landing point's horizontal position with zero horizontal velocity (1), not the
    # CoM's velocity (0), which carries it (swing_kd / swing_kp) ċ past the point: 0.3-1
    # cm across the support line in jump_slope (benchmarks/jump_diagnosis.py).
    landing_fixed_xy: bool = True
    # The arc height of a swing foot with a flight before its touchdown (it swings
    # through the other pair's landing) [m] (0: the scenario's simulation.swing_height).
    flight_swing_height: float = 0.14
    # In a flight, the landing pair's line moved across itself by the offset whose
    # point-foot stance (zero moment about the line, from the ballistic touchdown state)
    # takes off with the horizon's velocity across the line, solved once per flight
    # (`reactive.landing_foothold.landing_line_offset`; replaces landing_cop_max_shift
    # and the capture-point shift of those feet) (1/0) ...
    landing_pendulum: bool = True
    # ... from the touchdown velocity with the impact's jump across the line (a rigid
    # sticking impact of the pair's feet on the robot's inertia,
    # `reactive.landing_foothold.impact_velocity_change`) (1/0) ...
    landing_impact: bool = True
    # ... touching down when the CoM has fallen by the pair's gap (1; 0: at the plan's
    # touchdown), on feet that roll with the legs (1; 0: point feet) ...
    landing_touchdown_gap: bool = True
    landing_rolling_feet: bool = True
    # ... or, with this gain k > 0 instead, the Raibert correction k (v - v_plan)·n̂ T/2
    # from the velocity error at touchdown (`raibert_line_offset`) [-] ...
    landing_raibert_gain: float = 0.0
    # ... at most this far [m], solved this long after the last foot left the ground [s].
    landing_max_offset: float = 0.05
    landing_solve_delay: float = 0.2
    # ... and solved again this often until touchdown (0: once per flight) [s].
    landing_resolve_period: float = 0.02
    # In a flight, the torso's attitude PD toward the landing attitude, realized by
    # the legs' least torque change (`control.takeoff.flight_attitude_torques`):
    # ω̇_d = kp e - kd ω [1/s², 1/s] (kp 0: off) ...
    flight_attitude_kp: float = 0.0
    flight_attitude_kd: float = 20.0
    # ... in which a leg of the pair landing next weighs this much against 1 [-].
    flight_landing_weight: float = 10.0
    # In a flight, the lift-off points of the feet that do not land next move this many
    # times the CoM's horizontal motion [-] (0: off; 1: those feet no longer sweep back
    # under the flying body; above 1 they swing forward, against the landing pair's
    # backward sweep, whose reaction pitches the torso nose-up).
    flight_carry_free_feet: float = 0.0
    # In a flight, the common landing gap of the touchdown posture is the lowest reach
    # of the pair that lands next alone (False: of every flying foot, also those that
    # swing on through that landing, whose hips can hold the landing pair up).
    landing_gap_pair_only: bool = False
    # ... and at least the CoM's ballistic fall until that pair's planned touchdown
    # (the feet then touch at the plan's touchdown, not before).
    landing_gap_timed: bool = False
    # In a planned flight falling (v_z < 0) with its CoM more than this below the
    # horizon's at the tick (a take-off short of the plan), the landing pair's feet
    # leave their arcs for the pair's common landing gap (the lowest they reach, or
    # their ground): they touch as soon as their legs reach the ground, higher and
    # slower than at the arc's end (`controller_flight._low_flight_reach`) [m] (0: off).
    landing_low_flight_margin: float = 0.0
    # In the take-off window, the stance aims the whole robot's angular momentum about
    # its CoM at I_yy κ v_to about the heading's y axis (nose-down for a forward
    # take-off at v_to, the plan's forward take-off speed), κ this value [rad/m]: the
    # legs' sweep back under the flying body turns the torso nose-up by about κ per
    # metre of flight travel, and this momentum turns it back by the same (0: off, the
    # momentum damped toward 0). 0.3: jump_slope reaches from 20 of 21 start offsets,
    # tilted at most 14.4 deg (off: 7 of 21; AVX2 kernels, docs/notes round 12).
    takeoff_pitch_momentum: float = 0.3
    # In a horizon with a flight, a stance foot sliding along the ground faster than
    # stance_slip_speed [m/s] is damped by stance_slip_kd [N·s/m] (0: off).
    stance_slip_speed: float = 0.1
    stance_slip_kd: float = 400.0
    # ... the slide measured at the contact point (1), not at the sphere centre (0),
    # which also moves when the foot rolls: at the end of a push-off the centre moves
    # 0.1-0.14 m/s over a contact point at rest, and its damping pushes the body forward
    # with 50-60 N per foot beyond the stance QP's forces (benchmarks/jump_stance_budget.py).
    stance_slip_at_contact: bool = False
    # A foot that stands alone pushes only along the line to the CoM (no moment about
    # it: a foot landing before the others would spin the torso) (1/0).
    single_foot_no_moment: bool = True
    # In a walking swing from a pair to a pair, the landing pair's line moves across
    # itself by the offset whose point-foot stance leaves with the horizon's velocity
    # across the line, from the touchdown state the standing pair's point-foot stance
    # carries the measured CoM to, at most this far [m] (the flight's landing_pendulum
    # on a walk; `controller_swing._walking_line_offset`): the MPC's Eq. (13) strip
    # and its point mass at the torso's height promise a lateral force two point feet
    # under the true CoM do not give (0: off). On since round 14: on the AVX2 table
    # duck_under and push_recovery_3x reach with it (they gave up without), every row
    # that reached still reaches, and the failed MPC periods fall (obstacle_target 40
    # -> 5, push_recovery_2x 9 -> 0); docs/notes/full_physics.md, round 14.
    walk_line_max_offset: float = 0.05
    # While the MPC's period failed (the controller follows the last accepted horizon,
    # made from a state the robot has left), the foothold feedback's shift may be this
    # long instead of foothold_max_shift, and the walking landing line (which integrates
    # that horizon's accelerations) is not used: the swing lands on the measured
    # capture point error, the LIP's stepping rule (0: off, foothold_max_shift applies).
    # docs/notes/full_physics.md, round 16 (helper push3x).
    failed_foothold_max_shift: float = 0.0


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
        swing_edge_clearance=gains.swing_edge_clearance * length,
        swing_edge_measured=gains.swing_edge_measured,
        min_normal_force=gains.min_normal_force * robot.mass / ref.mass,
        friction_margin=gains.friction_margin,
        force_regularization=gains.force_regularization * length**2,
        takeoff_crouch=gains.takeoff_crouch * length,
        takeoff_max_acceleration=gains.takeoff_max_acceleration,
        takeoff_timed_push=gains.takeoff_timed_push,
        takeoff_arc_stroke=gains.takeoff_arc_stroke,
        takeoff_arc_stroke_xy=gains.takeoff_arc_stroke_xy,
        landing_reach=gains.landing_reach,
        landing_cop_max_shift=gains.landing_cop_max_shift * length,
        landing_fixed_xy=gains.landing_fixed_xy,
        flight_swing_height=gains.flight_swing_height * length,
        landing_pendulum=gains.landing_pendulum,
        landing_impact=gains.landing_impact,
        landing_touchdown_gap=gains.landing_touchdown_gap,
        landing_rolling_feet=gains.landing_rolling_feet,
        landing_raibert_gain=gains.landing_raibert_gain,
        landing_max_offset=gains.landing_max_offset * length,
        landing_solve_delay=gains.landing_solve_delay / f,
        landing_resolve_period=gains.landing_resolve_period / f,
        flight_attitude_kp=gains.flight_attitude_kp * f * f,
        flight_attitude_kd=gains.flight_attitude_kd * f,
        flight_landing_weight=gains.flight_landing_weight,
        flight_carry_free_feet=gains.flight_carry_free_feet,
        landing_gap_pair_only=gains.landing_gap_pair_only,
        landing_gap_timed=gains.landing_gap_timed,
        landing_low_flight_margin=gains.landing_low_flight_margin * length,
        takeoff_pitch_momentum=gains.takeoff_pitch_momentum / length,
        straddle_pitch_time=gains.straddle_pitch_time / f,
        stance_slip_speed=gains.stance_slip_speed * length * f,
        stance_slip_kd=gains.stance_slip_kd * leg * f,
        stance_slip_at_contact=gains.stance_slip_at_contact,
        single_foot_no_moment=gains.single_foot_no_moment,
        walk_line_max_offset=gains.walk_line_max_offset * length,
        failed_foothold_max_shift=gains.failed_foothold_max_shift * length,
        force_every=gains.force_every,
        split_torque_ratio=gains.split_torque_ratio,
        split_adaptive=gains.split_adaptive,
        split_step_window=gains.split_step_window / f,
        torque_limit_fraction=gains.torque_limit_fraction,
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


def scenario_gains(scenario, gains: ControllerGains) -> ControllerGains:
    """`gains` with the controller choices a scenario makes (`simulation.
    flight_swing_height` [m], `simulation.flight_carry_free_feet` [-],
    `simulation.takeoff_pitch_momentum` [rad/m], `simulation.straddle_pitch_time` [s],
    `simulation.walk_line_max_offset` [m], `simulation.takeoff_window` [s],
    `simulation.takeoff_crouch` [m], `simulation.landing_low_flight_margin` [m],
    `simulation.takeoff_arc_stroke` [m/s²]
    and `simulation.failed_foothold_max_shift` [m], and `simulation.force_every` [ticks],
    when set, replace the gains of the same names; `simulation.landing_gap_pair_only`,
    `simulation.landing_gap_timed`, `simulation.takeoff_timed_push` and
    `simulation.takeoff_arc_stroke_xy` true set
    theirs, `simulation.force_every_adaptive` true sets `split_adaptive`,
    `simulation.swing_edge_measured` sets its own)."""
    chosen = {
        name: float(value)
        for name in (
            "flight_swing_height",
            "flight_carry_free_feet",
            "takeoff_pitch_momentum",
            "straddle_pitch_time",
            "walk_line_max_offset",
            "failed_foothold_max_shift",
            "takeoff_window",
            "takeoff_crouch",
            "landing_low_flight_margin",
            "takeoff_arc_stroke",
        )
        if (value := getattr(scenario.simulation, name)) is not None
    }
    for name in (
        "landing_gap_pair_only",
        "landing_gap_timed",
        "takeoff_timed_push",
        "takeoff_arc_stroke_xy",
    ):
        if getattr(scenario.simulation, name):
            chosen[name] = True
    if scenario.simulation.force_every is not None:
        chosen["force_every"] = int(scenario.simulation.force_every)
    if scenario.simulation.swing_edge_measured is not None:
        chosen["swing_edge_measured"] = bool(scenario.simulation.swing_edge_measured)
    if scenario.simulation.force_every_adaptive is not None:
        chosen["split_adaptive"] = bool(scenario.simulation.force_every_adaptive)
    return dataclasses.replace(gains, **chosen) if chosen else gains
