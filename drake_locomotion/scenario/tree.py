"""The scenario tree's dataclasses: every input of the planners, the MPC and the
simulation, each field with its unit (the package docstring says how it is read)."""

import typing
from dataclasses import dataclass, field

from drake_locomotion.scenario.mpc_options import Mpc
from drake_locomotion.scenario.sqp_options import Solver

SOLVER_NAMES = ("sqp", "snopt", "ipopt")
GAIT_KINDS = ("walking_trot", "flying_trot", "pace", "biped")
TERRAIN_KINDS = ("flat", "slope", "step", "height_map")
OBSTACLE_KINDS = ("vertical", "horizontal")
PLANT_KINDS = ("point_mass", "multibody")
# Drake discrete contact approximations a multibody run can use.
CONTACT_APPROXIMATIONS = ("lagged", "similar", "sap", "tamsi")
# Most obstacles and pushes a scenario may hold [-].
MAX_OBSTACLES = 100
MAX_PUSHES = 1000


class ScenarioError(Exception):
    """A bad scenario: the message names the file and the field or the cause."""


@dataclass
class Robot:
    """The point-mass robot: mass, leg and step reach, CoP box (paper Sec. 2-3).

    With `model` a real robot, every field below it that the scenario leaves unset is
    derived from the model's kinematics when the scenario is loaded (robots/derive.py);
    the defaults written here are the built-in model's."""

    # The robot: builtin (the light hand-made model, models/quadruped.urdf) or one of
    # go1, a1, anymal_c, hyq, solo12 from the example-robot-data package (the extra
    # drake_locomotion[robots]).
    model: str = "builtin"

    # Total mass m of the robot [kg].
    mass: float = 40.0
    # Nominal CoM height above the supporting foothold r̃^z (Eq. 6) [m]; the paper uses
    # the hip height, 0.54 m.
    nominal_com_height: float = 0.54
    # Lower leg length bound r_low of ||c - p^f|| (Eq. 9) [m].
    leg_length_min: float = 0.45
    # Upper leg length bound r_upp of ||c - p^f|| (Eq. 9) [m]; the model's legs reach
    # 0.6225 m straight down and 0.615 m leaning 45° (models/quadruped.urdf), less a
    # margin for the inverse kinematics.
    leg_length_max: float = 0.60
    # Step length box l^{df} of p^f_{j+1} - p^f_j along the heading (Eq. 10) [m].
    step_forward_min: float = -0.15
    # Upper forward step length [m].
    step_forward_max: float = 0.35
    # Lateral step length bounds, across the heading (Eq. 10) [m].
    step_lateral_min: float = -0.10
    # Upper lateral step length [m].
    step_lateral_max: float = 0.10
    # CoP box l^p around the foothold, along the heading (Eq. 12) [m].
    cop_forward_min: float = -0.05
    # Upper forward CoP offset [m].
    cop_forward_max: float = 0.05
    # CoP box across the heading (Eq. 12) [m].
    cop_lateral_min: float = -0.03
    # Upper lateral CoP offset [m].
    cop_lateral_max: float = 0.03
    # Half the distance between front and hind hips, along the body [m]; sets the trot
    # and pace lines r_trot (Eq. 13).
    hip_half_length: float = 0.30
    # Half the distance between left and right hips, across the body [m].
    hip_half_width: float = 0.15
    # Coulomb friction coefficient of the linearized friction pyramid [-]; 0 disables it.
    friction_coefficient: float = 0.8
    # CoM height bounds above the supporting foothold (Eq. 8) [m].
    com_height_min: float = 0.40
    # Upper CoM height above the supporting foothold [m].
    com_height_max: float = 0.60
    # Bound on each horizontal CoM velocity component (Eq. 8) [m/s].
    com_speed_max: float = 1.5
    # Bound on each CoM acceleration component in stance (Eq. 8) [m/s²].
    com_acceleration_max: float = 15.0


@dataclass
class StepTiming:
    """Step durations as decision variables (beyond the paper, whose durations are
    inputs): each step of the segment gets its own stance and aerial durations within
    these bounds, and the optimizer picks them (planning/constraints.add_dynamics_free_timing).
    A bound pair left empty keeps that duration fixed at the segment's value."""

    # [min, max] of each step's stance duration [s]; the segment's stance_duration is the
    # initial guess and must lie within.
    stance_duration: typing.List[float] = field(default_factory=list)
    # [min, max] of the aerial duration after each stance [s]; min may be 0, so that the
    # optimizer decides whether a step flies (a walking_trot step with a flight is a
    # flying trot step); the segment's aerial_duration is the guess.
    aerial_duration: typing.List[float] = field(default_factory=list)
    # Weight ω_T of the segment's total duration in the cost (a linear term ω_T Σ t) [1/s].
    duration_weight: float = 0.0
    # Once the optimizer makes a step of the segment fly (a free flight longer than
    # gait.SNAP_FLIGHT), its aerial duration is at least this [s]: the
    # program is solved again with those flights' lower bounds raised
    # (timing.lengthen_short_flights), so that the optimizer still decides which steps
    # fly, but a step that flies is a jump the legs can time. None: any length within
    # aerial_duration. Beyond the paper.
    flight_duration_min: typing.Optional[float] = None  # noqa: UP045


@dataclass
class GaitSegment:
    """A run of steps of one gait; segments follow each other in order."""

    # One of walking_trot, flying_trot, pace, biped.
    kind: str = "walking_trot"
    # Number of steps in this segment [-].
    steps: int = 8
    # Stance (support) duration of each step [s] (Table 1: walk 0.5, jump 0.4).
    stance_duration: float = 0.5
    # Aerial (flight) duration after each stance [s]; > 0 only for flying_trot (Table 1:
    # 0.3).
    aerial_duration: float = 0.0
    # Durations as decision variables within bounds, or None for the fixed durations above.
    # (typing.Optional: _check_node and yaml_load_typed read typing.Union, not `X | None`.)
    timing: typing.Optional[StepTiming] = None  # noqa: UP045


@dataclass
class Gait:
    """The contact schedule (paper Table 1), written as a list of segments."""

    # The segments, in time order; a transition is a change of segment.
    segments: typing.List[GaitSegment] = field(default_factory=lambda: [GaitSegment()])


@dataclass
class Terrain:
    """The ground height f_terr(x, y) of Eq. (15)."""

    # One of flat, slope, step, height_map.
    kind: str = "flat"
    # Height of the flat ground and of the slope at the origin [m].
    height: float = 0.0
    # Slope angle, rising along slope_direction_deg [deg].
    slope_angle_deg: float = 0.0
    # Direction in which the slope rises, from the x axis [deg].
    slope_direction_deg: float = 0.0
    # Height of the step above `height` [m] (the paper's step is 0.23 m).
    step_height: float = 0.0
    # Position of the step edge along x [m]; the ground is higher for x > step_x.
    step_x: float = 1.0
    # Footholds keep at least this distance from the step edge in the planner [m].
    step_edge_margin: float = 0.05
    # Eq. (9) for a pair straddling the step's edge measured from below its foothold,
    # where the lower foot's hip is (planning/leg_rows.py), in the long-term plan and
    # the MPC; false: from the foothold, at the mean of the two levels (the paper's).
    straddle_leg_rows: bool = False
    # Height map: grid origin (x, y) [m].
    map_origin: typing.List[float] = field(default_factory=lambda: [0.0, 0.0])
    # Height map: grid spacing [m].
    map_spacing: float = 0.25
    # Height map: heights [m], heights[i][j] at (origin_x + i·spacing, origin_y +
    # j·spacing); bilinear in between, clamped at the edges.
    map_heights: list[list[float]] = field(default_factory=list)


@dataclass
class Obstacle:
    """A cylinder obstacle of Eq. (16-17)."""

    # vertical (axis along z: CoM and footholds kept out in x-y) or horizontal (axis
    # along y: CoM kept out in x-z).
    kind: str = "vertical"
    # Vertical: axis position (x, y); horizontal: axis position (x, z) [m].
    center: typing.List[float] = field(default_factory=lambda: [1.0, 0.0])
    # Cylinder radius r_obs [m].
    radius: float = 0.1
    # Security radius r_sec added to r_obs [m].
    security_radius: float = 0.05
    # False: the long-term planner does not know this obstacle; only the MPC sees it.
    known_to_planner: bool = True


@dataclass
class ObstacleAvoidance:
    """What the obstacle rows keep clear (beyond the paper's CoM point and footholds)."""

    # True: every cylinder is also kept clear of the body envelope of the robot model
    # (drake_locomotion/torso.py: the torso box grown to hold the hips), yawed to the
    # heading, at every knot, in the long-term plan and in the MPC. False: the paper's
    # Eq. (16) keeps the CoM point clear only. "auto" (default): on when
    # simulation.plant is multibody (a robot with a body), off for the point mass (the
    # paper's rows and figures).
    torso: typing.Union[bool, str] = "auto"  # noqa: UP007 (typing.Union: see StepTiming)
    # Margin the envelope keeps from each cylinder's surface r_obs [m]; null: the
    # cylinder's security radius r_sec (the CoM point's margin for a body around it).
    torso_margin: typing.Optional[float] = None  # noqa: UP045
    # Eq. (9)'s r_low while the envelope is kept out (the crouch under a bar: the point
    # mass needs no crouch, so its rows keep robot.leg_length_min); null: the robot's [m].
    torso_leg_length_min: typing.Optional[float] = None  # noqa: UP045
    # Largest spacing between the sample points of the torso's cross-section that the
    # rows hold clear; the rows' radius grows by the sagitta this leaves [m].
    torso_sample_spacing: float = 0.1
    # The long-term plan keeps the envelope this much farther from each vertical
    # cylinder than the MPC does, so that a robot lagging its plan round a post meets
    # the MPC's rows less often [m].
    torso_plan_margin: float = 0.0
    # The MPC's tube round each vertical cylinder: the envelope's rows at prediction
    # time t (from the horizon's first knot) keep min(torso_tube_rate t, torso_tube_max)
    # more margin, room for the robot's drift from the prediction [m/s], [m]. Off by
    # default: at 0.1 m/s and 0.04 m multibody obstacle_target fails 0 MPC periods
    # instead of 18, but stalls 1.5 s before the post (0.56 m of the plan's 1.57 m in
    # 4 s, which tests/test_multibody_scenarios.py refuses; round 10).
    torso_tube_rate: float = 0.0
    torso_tube_max: float = 0.0


@dataclass
class Task:
    """Where the robot starts and where it must stop (Eq. 18-19)."""

    # CoM start position (x, y) [m]; the CoM starts at rest at the nominal height.
    start: typing.List[float] = field(default_factory=lambda: [0.0, 0.0])
    # CoM target position (x, y) [m].
    target: typing.List[float] = field(default_factory=lambda: [2.0, 0.0])
    # Half-size of the final CoM position box c_F (Eq. 19) [m].
    final_position_tolerance: float = 0.005
    # Half-size of the final CoM velocity box ċ_F (Eq. 18) [m/s].
    final_velocity_tolerance: float = 0.05
    # Desired walking speed along the heading ṽ^x (Eq. 4) [m/s]; 0 means the distance
    # divided by the planned duration.
    desired_speed: float = 0.0


@dataclass
class CostWeights:
    """Weights ω of the least-squares costs (Eq. 3-6), each integrated over time."""

    # CoM velocity along the heading against the desired speed (Eq. 4) [s/m²].
    forward_velocity: float = 1.0
    # CoM velocity across the heading (Eq. 4) [s/m²].
    lateral_velocity: float = 1.0
    # Vertical CoM velocity (Eq. 4) [s/m²].
    vertical_velocity: float = 1.0
    # CoM acceleration (Eq. 4) [s³/m²].
    acceleration: float = 0.01
    # CoP alignment ||r × (c̈ - g)||² per unit mass (Eq. 5) [s³/m⁴].
    cop: float = 1.0
    # CoM height above the support against the nominal height (Eq. 6) [1/(m² s)].
    com_height: float = 50.0


@dataclass
class TakeoffRows:
    """Rows that keep each take-off of the long-term plan within what its stance legs
    can give (planning/takeoff_rows.py): Eq. (9) at the take-off knot for each stance
    leg from its own hip, and the take-off energy row. Beyond the paper."""

    # Largest hip-to-foot distance of a stance leg at the take-off knot, to the foot's
    # point on the ground [m]: the controller's takeoff_reach (0.93) of the built-in
    # leg (0.60 m hip to foot centre) plus the foot radius (0.025 m).
    reach: float = 0.58
    # Torso pitch nose-up toward the rise that the hips are placed with on a pair
    # across two levels (at most atan(rise / 2 hip_half_length)) [deg]; under full
    # physics the straddling take-off held 1.9-7.5° (the controller aims at 9.7°).
    torso_pitch_deg: float = 2.0
    # a_leg: the upward CoM acceleration the stance legs give at the push [m/s²] (the
    # torque limits through the legs' Jacobians on step_transition's straddle: 27-36).
    acceleration: float = 29.0
    # True: only the stances whose pair stands on two levels (a step's edge); false:
    # every stance that ends in a flight.
    straddle_only: bool = True
    # True: the MPC's horizon gets the same rows, row 1's reach relaxed for a take-off
    # stance in progress to its legs' measured (model) distance when already past it
    # (reactive/mpc_spec.py); false: the long-term plan's only.
    in_mpc: bool = False
    # True: Eq. (8)'s upper bound on c̈_z is `acceleration` (a_leg) on the take-off
    # stances' samples of the long-term plan instead of robot.com_acceleration_max, so
    # the energy row counts the push at the legs' a_leg (takeoff_rows.takeoff_upper_eq8).
    acceleration_eq8: bool = False
    # True: the same on the take-off stances of the MPC's horizons (its own Eq. 8;
    # the reach rows only with in_mpc).
    acceleration_eq8_in_mpc: bool = False


@dataclass
class Planner:
    """The long-term program's discretization."""

    # Sampling interval T of the CoM trajectory (Eq. 20) [s].
    sample_interval: float = 0.05
    # The long-term plan's own upper forward step of Eq. (10) [m], at most
    # robot.step_forward_max (which the MPC keeps), or None for robot.step_forward_max.
    # A tighter plan leaves the MPC the difference as slack for a foothold short of the
    # plan's; on a step terrain the plan's guessed footholds are spaced within it too
    # (`problem.plan_step_box_guess`), so its pieces can be reached.
    step_forward_max: typing.Optional[float] = None  # noqa: UP045
    # The take-off rows of the long-term plan (TakeoffRows; {} for its defaults), or
    # None: the paper's rows only. The MPC gets them with their `in_mpc`.
    takeoff_rows: typing.Optional[TakeoffRows] = None  # noqa: UP045


@dataclass
class VectorField:
    """The vector field guidance of Eq. (22-25)."""

    # Largest convergence speed v_C [m/s].
    convergence_speed: float = 0.3
    # Convergence ratio κ >= 1 [-].
    convergence_ratio: float = 1.0
    # Convergence space half-width d [m]; |ε| > d halts the robot and re-plans.
    convergence_distance: float = 0.3


@dataclass
class Push:
    """One push: a constant extra CoM acceleration over a window."""

    # First and last step index (0-based) during which the push acts; used when
    # time_window is empty.
    steps: typing.List[int] = field(default_factory=list)
    # Start and end time [s]; overrides `steps` when given.
    time_window: typing.List[float] = field(default_factory=list)
    # Extra CoM acceleration (x, y, z) [m/s²]; the force is mass times this.
    acceleration: typing.List[float] = field(default_factory=lambda: [0.3, 0.0, 0.0])


@dataclass
class Simulation:
    """The closed-loop run of apps/simulate.py."""

    # point_mass or multibody.
    plant: str = "point_mass"
    # Pushes applied to the robot, in any order.
    pushes: typing.List[Push] = field(default_factory=list)
    # Longest simulated time [s].
    time_limit: float = 40.0
    # Target reached when the CoM is within this distance of it [m] ...
    target_tolerance: float = 0.05
    # ... and slower than this [m/s].
    stop_speed: float = 0.05
    # Discrete time step of the multibody plant [s].
    multibody_time_step: float = 0.001
    # Drake's discrete contact approximation of the multibody plant (point contact):
    # lagged (convex, SAP), similar (convex), sap (convex, linear dissipation of
    # SceneGraph's relaxation_time 0.1 s) or tamsi, whose step costs about 0.2 ms
    # less of the 1 ms plant step (the multibody loop about 1.3x faster) but changes
    # outcomes: push_recovery_3x then ends at its time limit 6 cm from the target
    # instead of reaching it. lagged bounds friction by μ k x0 (1 - d vn0)₊ from the
    # step's start state, and vn0 carries the legs' J̇v·δt drift: a loaded foot whose
    # leg turns fast (a push-off's end, a landing) gets no friction once d·vn0 >= 1;
    # similar, sap and tamsi keep Coulomb's law (benchmarks/contact_friction_check.py,
    # benchmarks/lagged_friction_repro.py, README).
    contact_approximation: str = "lagged"
    # Hunt-Crossley dissipation d of every contact geometry (SceneGraph's default
    # proximity property; two equal values combine to d) [s/m]. Under lagged, friction
    # vanishes when the start state's normal velocity reaches 1/d (2 cm/s at 50); 5
    # keeps jump_slope's loaded feet at Coulomb's law (and changes the impacts).
    contact_dissipation: float = 50.0
    # Update period of the multibody whole-body controller, a whole multiple of
    # multibody_time_step; the torques are held between updates. 0.002 (500 Hz) runs
    # the multibody loop about 1.35x faster, but obstacle_dead_ahead's CoM then enters
    # the obstacle's security radius by 5 mm (+0.3 mm clear at 1 kHz) [s].
    controller_period: float = 0.001
    # Swing foot lift height above the terrain [m].
    swing_height: float = 0.08
    # Multibody: the arc height of a swing foot with a flight before its touchdown (it
    # swings through the other pair's landing) [m], 0: swing_height; None: the
    # controller's `ControllerGains.flight_swing_height` (0.14 m, for jump_slope's
    # slope, where the 8 cm arc struck the slope after each landing).
    # (typing.Optional: _check_node and yaml_load_typed read typing.Union.)
    flight_swing_height: typing.Optional[float] = None  # noqa: UP045
    # Multibody: in a flight, the feet that do not land next are carried this many
    # times the CoM's horizontal motion [-] (their swing's lift-off point moves), so
    # that their swing forward offsets the landing pair's sweep back under the flying
    # body, whose reaction pitches the torso nose-up; None: the controller's
    # `ControllerGains.flight_carry_free_feet` (0, off).
    flight_carry_free_feet: typing.Optional[float] = None  # noqa: UP045
    # Multibody: in a flight, the feet of the pair that lands next are held above
    # their ground by the gap their own reach needs (false: by the largest reach gap
    # of every flying foot, which a foot swinging on through the landing can set:
    # step_transition's landing pair was 8-9 cm up at the plan's touchdown); true sets
    # `ControllerGains.landing_gap_pair_only`.
    landing_gap_pair_only: bool = False
    # Multibody: ... and at least the CoM's ballistic fall until the pair's planned
    # touchdown (they touch then, not before); true sets
    # `ControllerGains.landing_gap_timed`.
    landing_gap_timed: bool = False
    # Multibody: in a planned flight falling more than this below the horizon's CoM
    # (a take-off short of the plan), the landing pair leaves its swing arcs for the
    # lowest its legs reach and touches as soon as they reach its ground [m]; None:
    # the controller's `ControllerGains.landing_low_flight_margin` (0, off).
    landing_low_flight_margin: typing.Optional[float] = None  # noqa: UP045
    # Multibody: the take-off push held at the stance's low until the time left to the
    # plan's take-off is what the stroke to the legs' reach needs (it leaves at the
    # plan's time with the plan's flight energy); true sets
    # `ControllerGains.takeoff_timed_push` (use with a longer `takeoff_window`).
    takeoff_timed_push: bool = False
    # Multibody: the take-off stroke aimed at the legs' reach on the plan's flight arc,
    # at this acceleration a_leg (the legs' push, 26-28 m/s² measured on the straddle):
    # the stance leaves where its legs run out of reach at the arc's point of that
    # height (the plan's apex and landing time), the stroke's low held before it; sets
    # `ControllerGains.takeoff_arc_stroke` [m/s²]; None: off (0).
    takeoff_arc_stroke: typing.Optional[float] = None  # noqa: UP045
    # Multibody: with `takeoff_arc_stroke`, the stroke also pushes horizontally toward
    # the plan's landing place; true sets `ControllerGains.takeoff_arc_stroke_xy`.
    takeoff_arc_stroke_xy: bool = False
    # Multibody: the last part of a stance a flight follows that is its take-off
    # window (early take-off, the push-off law) [s]; None: the controller's
    # `ControllerGains.takeoff_window` (0.12).
    takeoff_window: typing.Optional[float] = None  # noqa: UP045
    # Multibody: how much lower a stance a flight follows tracks the plan's CoM [m];
    # None: the controller's `ControllerGains.takeoff_crouch` (0.02).
    takeoff_crouch: typing.Optional[float] = None  # noqa: UP045
    # Multibody: the take-off's angular momentum about the CoM that pre-compensates
    # the legs' sweep in the flight, κ [rad/m] of the torso's nose-up turn per metre of
    # flight travel (the stance leaves with L = I_yy κ v_to nose-down); None: the
    # controller's `ControllerGains.takeoff_pitch_momentum` (0.3; 0: off).
    takeoff_pitch_momentum: typing.Optional[float] = None  # noqa: UP045
    # Multibody: a stance whose terrain pitch is not level on a terrain that is not a
    # plane (a pair straddling a step's edge; not a slope) follows a quintic pitch
    # reference to it, reached within this time [s], with its rate and acceleration
    # fed forward and the torso's pitch rate damped instead of the whole robot's
    # momentum about the heading's y axis, so that the straddle
    # holds the nose-up pitch the plan's straddle rows assume; None: the controller's
    # `ControllerGains.straddle_pitch_time` (0: off, the terrain pitch as a set point).
    straddle_pitch_time: typing.Optional[float] = None  # noqa: UP045
    # Multibody: in a walking swing from a pair to a pair, the landing line moves
    # across itself, at most this far [m], so that its point-foot stance leaves with
    # the horizon's velocity across the line (the MPC's Eq. 13 strip and its point
    # mass at the torso's height promise lateral force two point feet do not give);
    # None: the controller's `ControllerGains.walk_line_max_offset` (0.05; 0: off).
    walk_line_max_offset: typing.Optional[float] = None  # noqa: UP045
    # Multibody: while the MPC's period failed, the swing's foothold feedback may shift
    # the landing this far [m] (instead of 0.15 m) and the walking landing line is not
    # used; None: the controller's `ControllerGains.failed_foothold_max_shift` (0, off).
    failed_foothold_max_shift: typing.Optional[float] = None  # noqa: UP045
    # Multibody: the whole-body controller decides every this many ticks and turns the
    # last decision into torques at the ticks between (the split rate,
    # `systems/controller_torque.py`); None: the controller's
    # `ControllerGains.force_every` (2; 1: every tick decides).
    force_every: typing.Optional[int] = None  # noqa: UP045
    # Multibody, with force_every > 1: a tick between decisions decides too at the first
    # tick of a new MPC solution, while the MPC's period failed, and in the 10 ms after
    # a planned contact change; None: the controller's `ControllerGains.split_adaptive`
    # (true) [-].
    force_every_adaptive: typing.Optional[bool] = None  # noqa: UP045
    # Multibody: a swing foot up a step's edge is held off the riser until its measured
    # sphere (not only the arc's) is above the top by the hold's clearance; None: the
    # controller's `ControllerGains.swing_edge_measured` (false: the arc's height).
    swing_edge_measured: typing.Optional[bool] = None  # noqa: UP045
    # Simulated time per wall time the simulator paces itself to; 0 runs as fast as it
    # can [-].
    target_realtime_rate: float = 0.0
    # Publish period of a multibody run's Meshcat visualizers, also the frame period of
    # its replay [s].
    visualizer_publish_period: float = 1.0 / 30.0


@dataclass
class Scenario:
    """One complete task: robot, gait, terrain, obstacles, costs, solvers, run."""

    robot: Robot = field(default_factory=Robot)
    gait: Gait = field(default_factory=Gait)
    terrain: Terrain = field(default_factory=Terrain)
    obstacles: typing.List[Obstacle] = field(default_factory=list)
    obstacle_avoidance: ObstacleAvoidance = field(default_factory=ObstacleAvoidance)
    task: Task = field(default_factory=Task)
    costs: CostWeights = field(default_factory=CostWeights)
    solver: Solver = field(default_factory=Solver)
    planner: Planner = field(default_factory=Planner)
    vector_field: VectorField = field(default_factory=VectorField)
    mpc: Mpc = field(default_factory=Mpc)
    simulation: Simulation = field(default_factory=Simulation)
