"""The scenario tree: every input of the planners, the MPC and the simulation.

A scenario file is a YAML mapping from scenario names to `Scenario` nodes. It is read
only through `load_scenario`, which checks the raw YAML against this tree first (so that
an unknown field, a wrong type or a number outside its field's range, `_LIMITS_TEXT`, is
reported with its path), then builds the dataclasses with
`pydrake.common.yaml.yaml_load_typed`, then checks physical consistency and the Drake
solvers' options (`planning/solver_options.py`). Every field carries its unit. A
scenario is not edited after loading: derived scenarios are made with
`dataclasses.replace` or with `--scenario_text` overrides at load time.
"""

import copy
import dataclasses
import difflib
import math
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed

from drake_locomotion.planning.solver_options import (
    Interval,
    SolverOptionError,
    check_number,
    normalize_solver_options,
)
from drake_locomotion.robots.catalog import BUILTIN, ROBOT_MODELS

SOLVER_NAMES = ("sqp", "snopt", "ipopt")
GAIT_KINDS = ("walking_trot", "flying_trot", "pace", "biped")
TERRAIN_KINDS = ("flat", "slope", "step", "height_map")
OBSTACLE_KINDS = ("vertical", "horizontal")
PLANT_KINDS = ("point_mass", "multibody")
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

    # True: every cylinder is also kept clear of the torso box of the robot model
    # (drake_locomotion/torso.py), yawed to the heading, at every knot, in the long-term
    # plan and in the MPC. Off by default: the paper's Eq. (16) keeps the CoM point
    # clear, and the scenarios written for it (duck_under) are infeasible with the box.
    torso: bool = False
    # Largest spacing between the sample points of the torso's cross-section that the
    # rows hold clear; the rows' radius grows by the sagitta this leaves [m].
    torso_sample_spacing: float = 0.1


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
class SqpOptions:
    """Options of this package's SQP (`planning/sqp.py`): exact-curvature sequential
    quadratic programming on a sparse QP solver kept alive between iterations."""

    # Largest number of SQP iterations per solve [-].
    max_iterations: int = 60
    # Converged when the undamped QP step's infinity norm is below this, relative to
    # 1 + ||z||∞ [-] ...
    tolerance: float = 1e-6
    # ... or when the scaled KKT residual (stationarity and complementarity) is below
    # this [-] ...
    kkt_tolerance: float = 1e-6
    # ... and, in both cases, every row is violated by at most this [-].
    feasibility_tolerance: float = 1e-7
    # QP solver: piqp (sparse proximal interior point, warm-started) or clarabel
    # (interior point); the other one is the retry when a QP fails numerically.
    qp_solver: str = "piqp"
    # Tolerance handed to the QP solver (PIQP's eps_abs and eps_rel, Clarabel's gap and
    # feasibility tolerances) [-].
    qp_tolerance: float = 1e-8
    # Diagonal regularization δ of the QP Hessian [-].
    regularization: float = 1e-6
    # Constraint curvature in the QP: augmented (exact Lagrangian Hessian, made convex
    # by σ JᵀJ on the equality rows and checked, falling back to projected), projected
    # (PSD part of each row's term) or gauss_newton (the cost's Hessian alone).
    hessian: str = "augmented"
    # σ of the augmented Hessian [-].
    augmentation: float = 100.0
    # When a QP's linearized rows are infeasible, it is solved again in elastic mode:
    # the inequality rows get slacks at this ℓ1 price, the equality rows stay hard [-].
    elastic_weight: float = 1e4
    # Real-time iteration: up to max_iterations full steps from the warm start, stopping
    # at the first iterate whose rows hold within real_time_tolerance (no convergence
    # test); when the caller names the applied first stage (the MPC: its first
    # sample), only that stage's rows, and the rest within real_time_horizon_tolerance.
    real_time: bool = False
    # Largest row violation a real-time iterate may have to be accepted (the first
    # stage's rows, or every row) [-].
    real_time_tolerance: float = 1e-3
    # Largest row violation of the rows past the first stage of an accepted real-time
    # iterate (a bound on the prediction's residual, which later periods reduce) [-].
    real_time_horizon_tolerance: float = 0.1
    # Print one line per iteration.
    verbose: bool = False


@dataclass
class Solver:
    """The nonlinear programming solver; the solver is data."""

    # sqp (this package's SQP, exact curvature), snopt or ipopt (Drake's).
    name: str = "sqp"
    # The sqp solver's options (used when name is sqp).
    sqp: SqpOptions = field(default_factory=SqpOptions)
    # Options handed to snopt or ipopt as Drake SolverOptions, over the defaults in
    # planning/solve.py (used when name is snopt or ipopt).
    options: typing.Dict[str, typing.Union[bool, int, float, str]] = field(default_factory=dict)


@dataclass
class Planner:
    """The long-term program's discretization."""

    # Sampling interval T of the CoM trajectory (Eq. 20) [s].
    sample_interval: float = 0.05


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
class MpcTiming:
    """Online timing adaptation (beyond the paper, issue 13 "Online"): at each control
    period the MPC also solves the horizons with the step in progress or the next step
    one sample shorter or longer than as timed now, and keeps the best (stepping earlier
    after a push), within these bounds per step (reactive/timing.py). Every horizon keeps
    the same number of samples, so their costs compare; they compare only between
    converged solves, so with timing set an sqp MPC in the real-time mode runs in the
    converged mode ({real_time: false, hessian: augmented, max_iterations: 5})."""

    # Most samples a step (in progress or next) may be shortened by, and lengthened by,
    # against its long-term step [-].
    max_shorten_samples: int = 2
    max_lengthen_samples: int = 2
    # An adapted horizon is kept only if its cost is below (1 - this) times the
    # unadapted one's [-] (the solves stop after a few iterations; small differences
    # are noise).
    min_improvement: float = 0.02
    # Price of each sample a step's stance differs from the long-term step's, added to
    # a candidate horizon's cost (reactive/timing.py, timing_score) [-].
    cut_cost: float = 0.01


@dataclass
class MpcSupportLine:
    """The support-line strip of Eq. (13) in the MPC's horizon (the long-term plan keeps
    planning.problem.SUPPORT_LINE_HALF_WIDTH, half the foot radius)."""

    # Half-width of the strip on the horizon's first sample, the one the MPC applies now
    # [m]: the CoP may sit this far off the line between the two supporting feet. The
    # model's feet are spheres of radius 0.025 m (models/quadruped.urdf); the moment
    # about the line this leaves, m w (c̈_z + g) for one control period, goes into the
    # torso's angular momentum. A push across the line moves the CoM across it within
    # the sample, and with one constant c̈ per sample the narrow strip cannot be held
    # at both ends.
    current_sample_half_width: float = 0.025
    # Half-width of the strip on the horizon's later samples [m].
    half_width: float = 0.025


@dataclass
class MpcPushEstimate:
    """The MPC's estimate of a push (beyond the paper): a constant extra horizontal CoM
    acceleration ê, from what the last period's applied c̈ does not explain,
    ê ← ê + β ((ċ(t) - ċ(t - T)) / T - c̈_applied - ê), predicted to fade over the
    horizon, ê exp(-t / τ) (the dynamics rows alone; the contact rows stay on f/m).
    On the point-mass plant only: under `simulation.plant: multibody` the estimate is off
    (the controller's tracking error would be taken for a push)."""

    # Gain β of the estimate per control period [-]; 0 turns it off.
    gain: float = 1.0
    # Largest horizontal estimate, per axis [m/s²].
    max_acceleration: float = 3.0
    # Time constant τ over which the predicted push fades in the horizon [s]: a push
    # is not known to last; about one stance (0.5 s) is held for the step in progress
    # and the next one (0.25 s left 2x and 3x pushes of 2-3 steps falling, a push held
    # over the whole horizon made it infeasible; push_levels sweep, 2026-12-16).
    fade_time: float = 0.5


@dataclass
class Mpc:
    """The receding-horizon program of Sec. 4."""

    # Horizon length in steps [-] (the paper: 3).
    horizon_steps: int = 3
    # The MPC's own solver; same names as the long-term solver. Its sqp default is the
    # real-time iteration: up to 6 full SQP steps per control period (most periods
    # take one), stopping at the first iterate whose applied sample's rows hold within
    # real_time_tolerance, on the convex-by-construction projected Hessian, the
    # iterate carried into the next period. The converged mode is
    # {sqp: {real_time: false, hessian: augmented, max_iterations: 5}}.
    solver: Solver = field(
        default_factory=lambda: Solver(
            sqp=SqpOptions(max_iterations=6, tolerance=1e-4, real_time=True, hessian="projected")
        )
    )
    # Consecutive failed solves after which the robot halts and re-plans [-]; the
    # fallback follows the last solution for at most this many periods, then brakes.
    max_consecutive_failures: int = 3
    # A solve stopped at its iteration limit is applied only if no row, equality or
    # inequality (contact, friction, CoP box, leg, obstacles), is violated by more than
    # this [-] (in each row's own units); otherwise the period falls back and counts as
    # failed.
    accept_violation: float = 1e-3
    # Weight of the terminal pull toward the long-term path one horizon ahead [1/(m²)]
    # (beyond the paper: closes the along-path gap the vector field leaves open).
    terminal_weight: float = 2.0
    # Long-term re-plans (successful or failed) a run may make; past them the robot
    # stays halted and the run ends, saying so, instead of re-planning without end [-].
    max_replans: int = 5
    # A halted robot that is still moving faster than simulation.stop_speed this long
    # after the halt cannot be stopped: the run ends [s].
    halt_timeout: float = 5.0
    # Online timing adaptation of the step in progress, or None for the plan's timing.
    # (typing.Optional: _check_node and yaml_load_typed read typing.Union.)
    timing: typing.Optional[MpcTiming] = None  # noqa: UP045
    # The support-line strip in the horizon (Eq. 13).
    support_line: MpcSupportLine = field(default_factory=MpcSupportLine)
    # The push estimate in the horizon's dynamics.
    push_estimate: MpcPushEstimate = field(default_factory=MpcPushEstimate)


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
    # Swing foot lift height above the terrain [m].
    swing_height: float = 0.08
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


# ----------------------------------------------------------------------------------
# Loading.


# The range of every number in the tree, by dataclass and field, with its unit: a
# value outside it (1e308, inf, nan included) is bad input, caught before anything is
# computed from it. Lists take the range element-wise.
_LIMITS_TEXT: dict[type, dict[str, str]] = {
    Robot: {
        "mass": "(0, 1000] kg",
        "nominal_com_height": "(0, 5] m",
        "leg_length_min": "(0, 5] m",
        "leg_length_max": "(0, 5] m",
        "step_forward_min": "[-5, 5] m",
        "step_forward_max": "[-5, 5] m",
        "step_lateral_min": "[-5, 5] m",
        "step_lateral_max": "[-5, 5] m",
        "cop_forward_min": "[-1, 1] m",
        "cop_forward_max": "[-1, 1] m",
        "cop_lateral_min": "[-1, 1] m",
        "cop_lateral_max": "[-1, 1] m",
        "hip_half_length": "[0, 5] m",
        "hip_half_width": "[0, 5] m",
        "friction_coefficient": "[0, 10]",
        "com_height_min": "(0, 5] m",
        "com_height_max": "(0, 5] m",
        "com_speed_max": "(0, 20] m/s",
        "com_acceleration_max": "(0, 500] m/s²",
    },
    GaitSegment: {
        "steps": "[1, 1000]",
        "stance_duration": "(0, 60] s",
        "aerial_duration": "[0, 10] s",
    },
    StepTiming: {
        "stance_duration": "(0, 60] s",
        "aerial_duration": "[0, 10] s",
        "duration_weight": "[0, 1e6] 1/s",
    },
    Terrain: {
        "height": "[-1000, 1000] m",
        "slope_angle_deg": "[-60, 60] deg",
        "slope_direction_deg": "[-360, 360] deg",
        "step_height": "[-5, 5] m",
        "step_x": "[-1000, 1000] m",
        "step_edge_margin": "[0, 1] m",
        "map_origin": "[-1000, 1000] m",
        "map_spacing": "[0.001, 100] m",
        "map_heights": "[-1000, 1000] m",
    },
    Obstacle: {
        "center": "[-1000, 1000] m",
        "radius": "(0, 100] m",
        "security_radius": "[0, 10] m",
    },
    ObstacleAvoidance: {"torso_sample_spacing": "[0.01, 1] m"},
    Task: {
        "start": "[-1000, 1000] m",
        "target": "[-1000, 1000] m",
        "final_position_tolerance": "(0, 10] m",
        "final_velocity_tolerance": "[0, 10] m/s",
        "desired_speed": "[0, 20] m/s",
    },
    CostWeights: {
        "forward_velocity": "[0, 1e6] s/m²",
        "lateral_velocity": "[0, 1e6] s/m²",
        "vertical_velocity": "[0, 1e6] s/m²",
        "acceleration": "[0, 1e6] s³/m²",
        "cop": "[0, 1e6] s³/m⁴",
        "com_height": "[0, 1e6] 1/(m² s)",
    },
    SqpOptions: {
        "max_iterations": "[1, 10000]",
        "tolerance": "(0, 1)",
        "kkt_tolerance": "(0, 1)",
        "feasibility_tolerance": "(0, 1)",
        "qp_tolerance": "(0, 1)",
        "regularization": "[0, 1e12)",
        "augmentation": "[0, 1e12)",
        "elastic_weight": "[0, 1e12)",
        "real_time_tolerance": "(0, 1)",
        "real_time_horizon_tolerance": "(0, 1)",
    },
    Planner: {"sample_interval": "[0.001, 1] s"},
    VectorField: {
        "convergence_speed": "(0, 10] m/s",
        "convergence_ratio": "[1, 100]",
        "convergence_distance": "(0, 100] m",
    },
    Mpc: {
        "horizon_steps": "[1, 20]",
        "max_consecutive_failures": "[1, 1000]",
        "accept_violation": "[0, 1]",
        "terminal_weight": "[0, 1e6] 1/m²",
        "max_replans": "[0, 1000]",
        "halt_timeout": "(0, 3600] s",
    },
    MpcTiming: {
        "max_shorten_samples": "[0, 100]",
        "max_lengthen_samples": "[0, 100]",
        "min_improvement": "[0, 1)",
        "cut_cost": "[0, 1e6]",
    },
    MpcPushEstimate: {
        "gain": "[0, 1]",
        "max_acceleration": "[0, 50] m/s²",
        "fade_time": "(0, 100] s",
    },
    MpcSupportLine: {
        "current_sample_half_width": "[0, 0.1] m",
        "half_width": "[0, 0.1] m",
    },
    Push: {
        "steps": "[0, 10000]",
        "time_window": "[0, 3600] s",
        "acceleration": "[-50, 50] m/s²",
    },
    Simulation: {
        "time_limit": "(0, 3600] s",
        "target_tolerance": "(0, 10] m",
        "stop_speed": "(0, 10] m/s",
        "multibody_time_step": "[1e-5, 0.01] s",
        "swing_height": "[0, 1] m",
        "target_realtime_rate": "[0, 1000]",
        "visualizer_publish_period": "[0.001, 1] s",
    },
}


_LIMITS = {
    cls: {name: Interval.parse(text) for name, text in fields.items()}
    for cls, fields in _LIMITS_TEXT.items()
}


def field_limit(schema: type, name: str) -> Interval | None:
    """The range of numeric field `name` of dataclass `schema`, or None."""
    return _LIMITS.get(schema, {}).get(name)


def check_field_value(schema: type, name: str, value) -> str | None:
    """Why `value` does not fit field `name` of `schema` (type and range), or None."""
    hint = typing.get_type_hints(schema)[name]
    limit = field_limit(schema, name)
    if limit is None:
        return None
    return check_number(value, limit, integer=hint is int)


# Largest number of YAML nodes a scenario may hold (a guard against alias bombs).
_MAX_NODES = 200_000


def _shown(value) -> str:
    text = "null" if value is None else repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _join(path: str, key) -> str:
    return f"{path}.{key}" if path else str(key)


def _check_node(value, schema, path: str, limit: Interval | None = None, budget=None) -> None:
    """Raises ScenarioError naming `path` where raw YAML `value` does not fit `schema`:
    its shape, its types and the range of its numbers (`limit`)."""
    budget = [_MAX_NODES] if budget is None else budget
    budget[0] -= 1
    if budget[0] < 0:
        raise ScenarioError(f"{path or 'scenario'}: more than {_MAX_NODES} values (YAML aliases?)")
    where = path or "scenario"
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)
    if dataclasses.is_dataclass(schema):
        if not isinstance(value, dict):
            hint = " (write {} for the defaults)" if value is None else ""
            raise ScenarioError(
                f"{where}: expected a mapping of {schema.__name__} fields, got"
                f" {_shown(value)}{hint}"
            )
        hints = typing.get_type_hints(schema)
        for key, item in value.items():
            if key not in hints:
                close = difflib.get_close_matches(str(key), list(hints), n=1)
                hint = f"did you mean '{close[0]}'? " if close else ""
                raise ScenarioError(
                    f"{_join(path, key)}: unknown field ({hint}known: {', '.join(hints)})"
                )
            _check_node(item, hints[key], _join(path, key), field_limit(schema, key), budget)
        return
    if origin is typing.Union:
        if value is None and type(None) in args:
            return
        errors = []
        for arg in args:
            if arg is type(None) or (arg in (int, float) and isinstance(value, bool)):
                continue
            if arg in (bool, int, float, str) and not isinstance(value, arg):
                continue
            try:
                _check_node(value, arg, path, limit, budget)
                return
            except ScenarioError as e:
                errors.append(str(e))
        kinds = ", ".join(_type_name(a) for a in args if a is not type(None))
        raise ScenarioError(
            errors[0] if errors else f"{where}: expected one of {kinds}, got {_shown(value)}"
        )
    if origin in (list, typing.List):
        if not isinstance(value, list):
            raise ScenarioError(f"{where}: expected a list, got {_shown(value)}")
        for i, item in enumerate(value):
            _check_node(item, args[0], f"{path}[{i}]", limit, budget)
        return
    if origin in (dict, typing.Dict):
        if not isinstance(value, dict):
            raise ScenarioError(f"{where}: expected a mapping, got {_shown(value)}")
        for key, item in value.items():
            _check_node(item, args[1], _join(path, key), None, budget)
        return
    if schema in (float, int):
        integer = schema is int
        why = check_number(value, limit, integer=integer) if limit is not None else None
        if limit is None:
            if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)):
                why = f"expected {'an integer' if integer else 'a number'}, got {_shown(value)}"
            elif isinstance(value, float) and not math.isfinite(value):
                why = f"{value} is not a finite number"
        if why is not None:
            raise ScenarioError(f"{where}: {why}")
        return
    if schema is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{where}: expected true or false, got {_shown(value)}")
        return
    if schema is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{where}: expected a string, got {_shown(value)}")
        return
    raise ScenarioError(f"{where}: unsupported schema type {_type_name(schema)}")


def _type_name(t) -> str:
    return getattr(t, "__name__", str(t))


def _merge(base: dict, override: dict) -> dict:
    out = dict(base)
    for key, item in override.items():
        if isinstance(item, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], item)
        else:
            out[key] = item
    return out


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, reading YAML 1.2 floats too (1e-6 is a number, not the
    string that YAML 1.1 makes of it), and refusing a key given twice in one mapping
    (PyYAML keeps the last one silently)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:
                    continue  # unhashable: PyYAML reports it
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        None,
                        None,
                        f"key {_shown(key)} appears twice in one mapping",
                        key_node.start_mark,
                    )
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _drop_options_of_replaced_solvers(base: dict, override: dict) -> dict:
    """Options belong to their solver: where `override` names another solver than
    `base` without giving options, returns a copy of `base` without that solver's
    options (so `--solver ipopt` does not hand sqp options to IPOPT)."""
    out = copy.deepcopy(base) if isinstance(base, dict) else {}
    for path in (("solver",), ("mpc", "solver")):
        b, o = out, override
        for key in path:
            b = b.get(key) if isinstance(b, dict) else None
            o = o.get(key) if isinstance(o, dict) else None
        if isinstance(o, dict) and isinstance(b, dict) and "name" in o and "options" not in o:
            if b.get("name", "sqp") != o["name"]:
                b.pop("options", None)
    return out


def _parse_yaml(text: str, where: str):
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = f": line {mark.line + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise ScenarioError(f"{where}{line}: malformed YAML: {problem}") from None
    except RecursionError:
        raise ScenarioError(f"{where}: malformed YAML: nested too deeply") from None


def scenario_names(scenario_file: str | Path) -> list[str]:
    """The names of the scenarios in a file."""
    path = Path(scenario_file)
    raw = _read_file(path)
    return list(raw)


# Largest scenario file read [bytes].
_MAX_FILE_BYTES = 16 * 2**20


def _read_file(path: Path) -> dict:
    if path.is_dir():
        raise ScenarioError(f"{path}: is a directory, not a scenario file")
    if path.exists() and not path.is_file():
        raise ScenarioError(f"{path}: is not a regular file (a scenario file is YAML text)")
    if not path.is_file():
        raise ScenarioError(f"{path}: no such scenario file")
    try:
        data = path.read_bytes()
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read the scenario file: {e.strerror or e}") from None
    if len(data) > _MAX_FILE_BYTES:
        raise ScenarioError(
            f"{path}: {len(data)} bytes; a scenario file is YAML text of at most"
            f" {_MAX_FILE_BYTES} bytes"
        )
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ScenarioError(
            f"{path}: not a UTF-8 text file (byte 0x{data[e.start]:02x} at offset {e.start}); "
            "a scenario file is YAML text"
        ) from None
    raw = _parse_yaml(text, str(path))
    if not isinstance(raw, dict) or not raw:
        raise ScenarioError(
            f"{path}: expected a mapping from scenario names to scenarios, got {_shown(raw)}"
        )
    for name in raw:
        if not isinstance(name, str) or not name.strip():
            raise ScenarioError(
                f"{path}: scenario name {_shown(name)}: a scenario name must be a non-empty string"
            )
    return raw


def resolve_scenario_name(scenario_file: str | Path, scenario_name: str | None) -> str:
    """The scenario that `scenario_name` picks in the file: the only one, or the one
    named after the file's stem when no name is given."""
    path = Path(scenario_file)
    raw = _read_file(path)
    if scenario_name is None:
        if len(raw) == 1:
            return next(iter(raw))
        if path.stem in raw:
            return path.stem
        raise ScenarioError(
            f"{path}: holds several scenarios ({', '.join(raw)}); pick one with --scenario_name"
        )
    if scenario_name not in raw:
        raise ScenarioError(f"{path}: no scenario named '{scenario_name}' (has: {', '.join(raw)})")
    return scenario_name


def load_scenario(
    scenario_file: str | Path | None = None,
    scenario_name: str | None = None,
    scenario_text: str = "{}",
    solver_name: str | None = None,
) -> Scenario:
    """Loads, checks and returns one scenario.

    `scenario_file` holds named scenarios; `scenario_name` picks one (see
    `resolve_scenario_name`). `scenario_text` is YAML merged over the chosen scenario
    (e.g. "{task: {target: [3, 0]}}"); `solver_name` then overrides solver.name. Raises
    ScenarioError with a one-line message naming the file and the field.
    """
    where = "<defaults>"
    node: dict = {}
    if scenario_file is not None:
        path = Path(scenario_file)
        scenario_name = resolve_scenario_name(path, scenario_name)
        node = _read_file(path)[scenario_name]
        where = f"{path}: {scenario_name}"
        if not isinstance(node, dict):
            hint = " (write {} for the defaults)" if node is None else ""
            raise ScenarioError(
                f"{where}: expected a mapping of scenario sections (robot, gait, ...), got"
                f" {_shown(node)}{hint}"
            )
    override = _parse_yaml(scenario_text or "{}", "--scenario_text")
    override = {} if override is None else override
    if not isinstance(override, dict):
        raise ScenarioError(
            f"--scenario_text: expected a mapping of scenario sections, got {_shown(override)}"
        )
    if solver_name is not None:
        override = _merge(override, {"solver": {"name": solver_name}})
    node = _drop_options_of_replaced_solvers(node, override)
    for source, data in ((where, node), ("--scenario_text", override)):
        try:
            _check_node(data, Scenario, "")
        except ScenarioError as e:
            raise ScenarioError(f"{source}: {e}") from None
    merged = _with_derived_robot(_merge(node, override), where)
    try:
        scenario = yaml_load_typed(
            schema=Scenario, data=yaml.safe_dump(merged), allow_schema_with_no_yaml=True
        )
    except Exception as e:  # noqa: BLE001 - any loader failure is a bad scenario
        message = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise ScenarioError(f"{where}: {message}") from None
    try:
        validate_scenario(scenario)
        scenario = dataclasses.replace(
            scenario,
            solver=_with_normalized_options(scenario.solver, "solver"),
            mpc=dataclasses.replace(
                scenario.mpc, solver=_with_normalized_options(scenario.mpc.solver, "mpc.solver")
            ),
        )
    except ScenarioError as e:
        raise ScenarioError(f"{where}: {e}") from None
    return scenario


def _with_derived_robot(merged: dict, where: str) -> dict:
    """`merged` with the robot fields it leaves unset derived from a real `robot.model`
    (`robots.derive.derive_robot`); unchanged for the built-in model."""
    robot = merged.get("robot") or {}
    model = robot.get("model", BUILTIN)
    if model == BUILTIN or not isinstance(model, str):
        return merged
    try:
        _require_one_of(model, ROBOT_MODELS, "robot.model", "robot model")
    except ScenarioError as e:
        raise ScenarioError(f"{where}: {e}") from None
    # Imported here: the derivation parses the model and runs the IK (pydrake multibody),
    # needed only for a real robot.
    from drake_locomotion.robots.derive import derive_robot  # noqa: PLC0415
    from drake_locomotion.robots.description import (  # noqa: PLC0415
        INSTALL_HINT,
        RobotUnavailable,
        example_robot_data_share,
    )

    try:
        example_robot_data_share()
        derived = derive_robot(model)
    except RobotUnavailable:
        raise ScenarioError(
            f"{where}: robot.model: '{model}' needs the example-robot-data models: {INSTALL_HINT}"
        ) from None
    return {**merged, "robot": {**derived.fields, **robot}}


def _option_path(where: str, name: str) -> str:
    return f"{where}.options.{name}" if re.fullmatch(r"\w+", name) else f"{where}.options.'{name}'"


def _with_normalized_options(solver: Solver, where: str) -> Solver:
    """`solver` with its Drake options as Drake's solver takes them (solver_options.py);
    raises ScenarioError naming a bad option. The sqp solver takes none."""
    if solver.name == "sqp":
        if solver.options:
            raise ScenarioError(
                f"{where}.options: the sqp solver takes no Drake options (got "
                f"{', '.join(map(str, solver.options))}); its options are {where}.sqp"
            )
        return solver
    try:
        options = normalize_solver_options(solver.name, solver.options)
    except SolverOptionError as e:
        raise ScenarioError(f"{_option_path(where, e.option)}: {e.message}") from None
    return dataclasses.replace(solver, options=options)


SQP_QP_SOLVERS = ("piqp", "clarabel")
SQP_HESSIAN_MODES = ("augmented", "projected", "gauss_newton")


def _validate_sqp_options(where: str, o: SqpOptions) -> None:
    """The sqp options' kinds are checked by the schema; their ranges and names here."""
    for name in (
        "tolerance",
        "kkt_tolerance",
        "feasibility_tolerance",
        "qp_tolerance",
        "real_time_tolerance",
        "real_time_horizon_tolerance",
    ):
        value = getattr(o, name)
        _require(0 < value < 1, f"{where}.sqp.{name}: must lie in (0, 1), got {value}")
    for name in ("regularization", "augmentation", "elastic_weight"):
        value = getattr(o, name)
        _require(0 <= value < 1e12, f"{where}.sqp.{name}: must lie in [0, 1e12), got {value}")
    _require(
        1 <= o.max_iterations <= 10000,
        f"{where}.sqp.max_iterations: must lie in [1, 10000], got {o.max_iterations}",
    )
    _require_one_of(o.qp_solver, SQP_QP_SOLVERS, f"{where}.sqp.qp_solver", "QP solver")
    _require_one_of(o.hessian, SQP_HESSIAN_MODES, f"{where}.sqp.hessian", "mode")


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ScenarioError(message)


def _require_one_of(value: str, choices, path: str, what: str) -> None:
    if value in choices:
        return
    close = difflib.get_close_matches(value.lower(), list(choices), n=1, cutoff=0.5)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    raise ScenarioError(
        f"{path}: unknown {what} '{value}' (expected one of {', '.join(choices)}{hint})"
    )


# Largest number of samples in a long-term plan [-] (walk_long has 300).
MAX_PLAN_SAMPLES = 20_000


def _aerial_reach(seg: GaitSegment) -> float:
    """The longest aerial duration a step of `seg` may have: its own, or the bound of a
    free one (whose samples the program holds) [s]."""
    if seg.timing is not None and len(seg.timing.aerial_duration) == 2:
        return max(seg.aerial_duration, seg.timing.aerial_duration[1])
    return seg.aerial_duration


def _validate_step_timing(p: str, seg: GaitSegment) -> None:
    """Each bound pair of `seg.timing` is empty or [min, max] around the segment's value."""
    if seg.timing is None:
        return
    for name in ("stance_duration", "aerial_duration"):
        bounds = getattr(seg.timing, name)
        where = f"{p}.timing.{name}"
        if not bounds:
            continue
        _require(len(bounds) == 2, f"{where}: needs [min, max] [s], got {bounds}")
        lo, hi = bounds
        _require(lo <= hi, f"{where}: min {lo} s is above max {hi} s")
        value = getattr(seg, name)
        _require(
            lo - 1e-9 <= value <= hi + 1e-9,
            f"{where}: the segment's {name} {value} s (the guess) is outside [{lo}, {hi}] s",
        )


def validate_scenario(s: Scenario) -> None:
    """Checks the kinds and ranges of every field, then physical consistency; raises
    ScenarioError naming the field."""
    _check_node(dataclasses.asdict(s), Scenario, "")
    r = s.robot
    _require_one_of(r.model, ROBOT_MODELS, "robot.model", "robot model")
    _require(r.mass > 0, f"robot.mass: must be positive, got {r.mass}")
    _require(
        0 < r.leg_length_min < r.leg_length_max,
        "robot.leg_length_min/leg_length_max: need 0 < min < max",
    )
    _require(
        r.com_height_min < r.nominal_com_height < r.com_height_max,
        "robot.nominal_com_height: must lie between com_height_min and com_height_max",
    )
    _require(
        r.nominal_com_height <= r.leg_length_max,
        "robot.nominal_com_height: longer than leg_length_max",
    )
    for a, b in (
        ("step_forward_min", "step_forward_max"),
        ("step_lateral_min", "step_lateral_max"),
        ("cop_forward_min", "cop_forward_max"),
        ("cop_lateral_min", "cop_lateral_max"),
    ):
        _require(getattr(r, a) < getattr(r, b), f"robot.{a}: must be below {b}")
    _require(r.friction_coefficient >= 0, "robot.friction_coefficient: must be >= 0")
    _require(len(s.gait.segments) > 0, "gait.segments: needs at least one segment")
    for i, seg in enumerate(s.gait.segments):
        p = f"gait.segments[{i}]"
        _require_one_of(seg.kind, GAIT_KINDS, f"{p}.kind", "gait")
        _require(seg.steps >= 1, f"{p}.steps: must be >= 1")
        _require(seg.stance_duration > 0, f"{p}.stance_duration: must be positive")
        _require(seg.aerial_duration >= 0, f"{p}.aerial_duration: must be >= 0")
        if seg.kind == "flying_trot":
            _require(
                seg.aerial_duration > 0, f"{p}.aerial_duration: a flying_trot needs an aerial phase"
            )
    T = s.planner.sample_interval
    _require(T > 0, "planner.sample_interval: must be positive")
    for i, seg in enumerate(s.gait.segments):
        _validate_step_timing(f"gait.segments[{i}]", seg)
    samples = (
        sum(seg.steps * (seg.stance_duration + _aerial_reach(seg)) for seg in s.gait.segments) / T
    )
    _require(
        samples <= MAX_PLAN_SAMPLES,
        f"gait.segments: {samples:.0f} samples of planner.sample_interval {T} s; a plan may"
        " have at "
        f"most {MAX_PLAN_SAMPLES} (fewer steps or a longer interval)",
    )
    for i, seg in enumerate(s.gait.segments):
        for name in ("stance_duration", "aerial_duration"):
            d = getattr(seg, name)
            _require(
                abs(d / T - round(d / T)) < 1e-6,
                f"gait.segments[{i}].{name}: {d} s is not a multiple of planner.sample_interval"
                f" {T} s",
            )
    t = s.terrain
    _require_one_of(t.kind, TERRAIN_KINDS, "terrain.kind", "terrain")
    if t.kind == "height_map":
        _require(
            len(t.map_heights) >= 2
            and all(len(row) == len(t.map_heights[0]) >= 2 for row in t.map_heights),
            "terrain.map_heights: needs a rectangular grid of at least 2 x 2",
        )
        _require(len(t.map_origin) == 2, "terrain.map_origin: needs (x, y)")
        _require(t.map_spacing > 0, "terrain.map_spacing: must be positive")
    if t.kind == "step":
        _require(t.step_edge_margin >= 0, "terrain.step_edge_margin: must be >= 0")
    for name in ("start", "target"):
        _require(len(getattr(s.task, name)) == 2, f"task.{name}: needs (x, y)")
    _require(s.task.final_position_tolerance > 0, "task.final_position_tolerance: must be positive")
    _require(s.task.final_velocity_tolerance >= 0, "task.final_velocity_tolerance: must be >= 0")
    _require_one_of(s.solver.name, SOLVER_NAMES, "solver.name", "solver")
    _require_one_of(s.mpc.solver.name, SOLVER_NAMES, "mpc.solver.name", "solver")
    for where, solver in (("solver", s.solver), ("mpc.solver", s.mpc.solver)):
        _validate_sqp_options(where, solver.sqp)
        _with_normalized_options(solver, where)
    _require(
        len(s.obstacles) <= MAX_OBSTACLES,
        f"obstacles: {len(s.obstacles)} obstacles; at most {MAX_OBSTACLES}",
    )
    for i, ob in enumerate(s.obstacles):
        p = f"obstacles[{i}]"
        _require_one_of(ob.kind, OBSTACLE_KINDS, f"{p}.kind", "obstacle")
        _require(len(ob.center) == 2, f"{p}.center: needs two coordinates")
        _require(ob.radius > 0, f"{p}.radius: must be positive")
        _require(ob.security_radius >= 0, f"{p}.security_radius: must be >= 0")
        R = ob.radius + ob.security_radius
        if ob.kind == "vertical":
            for name in ("start", "target"):
                q = getattr(s.task, name)
                _require(
                    math.hypot(q[0] - ob.center[0], q[1] - ob.center[1]) > R,
                    f"task.{name}: {q} lies inside {p} (radius + security radius {R} m)",
                )
        elif s.terrain.kind == "flat":
            # On flat ground the CoM starts exactly at the nominal height (on other
            # terrain the start height depends on the first foothold; not checked).
            x0, z0 = s.task.start[0], s.terrain.height + r.nominal_com_height
            _require(
                math.hypot(x0 - ob.center[0], z0 - ob.center[1]) > R,
                f"task.start: the CoM starts at (x, z) = ({x0}, {z0}) m, inside {p} (radius + "
                f"security radius {R} m)",
            )
    vf = s.vector_field
    _require(vf.convergence_ratio >= 1, "vector_field.convergence_ratio: must be >= 1")
    _require(vf.convergence_distance > 0, "vector_field.convergence_distance: must be positive")
    _require(s.mpc.horizon_steps >= 1, "mpc.horizon_steps: must be >= 1")
    _require_one_of(s.simulation.plant, PLANT_KINDS, "simulation.plant", "plant")
    limit = s.simulation.time_limit
    _require(
        len(s.simulation.pushes) <= MAX_PUSHES,
        f"simulation.pushes: {len(s.simulation.pushes)} pushes; at most {MAX_PUSHES}",
    )
    for i, push in enumerate(s.simulation.pushes):
        p = f"simulation.pushes[{i}]"
        _require(
            len(push.acceleration) == 3,
            f"{p}.acceleration: needs (x, y, z) [m/s²], got {push.acceleration}",
        )
        _require(
            bool(push.time_window or push.steps),
            f"{p}: needs time_window [t0, t1] or steps [first, last]",
        )
        if push.time_window:
            _require(
                len(push.time_window) == 2,
                f"{p}.time_window: needs [t0, t1] [s], got {push.time_window}",
            )
            t0, t1 = push.time_window
            _require(t0 < t1, f"{p}.time_window: t0 = {t0} s must come before t1 = {t1} s")
            _require(
                t0 < limit,
                f"{p}.time_window: starts at {t0} s, not before simulation.time_limit {limit} s"
                " (it would never act)",
            )
        if push.steps:
            _require(
                len(push.steps) in (1, 2),
                f"{p}.steps: needs [step] or [first, last] (0-based step indices), got"
                f" {push.steps}",
            )
            _require(
                push.steps[0] <= push.steps[-1],
                f"{p}.steps: first step {push.steps[0]} comes after last step {push.steps[-1]}",
            )
    # Reachability: the steps must be able to cover the distance.
    dx = s.task.target[0] - s.task.start[0]
    dy = s.task.target[1] - s.task.start[1]
    distance = math.hypot(dx, dy)
    steps = sum(seg.steps for seg in s.gait.segments)
    reach = (steps + 1) * r.step_forward_max
    _require(
        distance <= reach,
        f"task.target: {s.task.target} is {distance:.2f} m away but {steps} steps of at "
        f"most {r.step_forward_max} m reach {reach:.2f} m (add steps or lengthen "
        "robot.step_forward_max)",
    )
