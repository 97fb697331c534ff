"""The reactive closed loop of the paper's Sec. 4-5.3 as a Drake Diagram, and its run.

    PerturbationSource --disturbance_acceleration--> PointMassPlant
    PointMassPlant --com_state--> VectorFieldSystem --guidance--> MpcSystem
    PointMassPlant --com_state--> MpcSystem --force--> PointMassPlant

The plant is behind ports: anything with a `force` (3) [N] input and a `com_state` (6)
output can take the point mass's place (`add_reactive_planner` adds the vector field
and the MPC alone). `build_reactive_diagram` builds this point-mass loop whatever
`simulation.plant` says. VectorLogSinks record `com_state`, the disturbance and the
deviation ε at the control period. The Diagram exports `com_state` and `mpc_solution`.

`run_reactive` simulates until the target is reached and the robot stopped, or the time
limit, and returns a `RunResult` (what `visualization.figures.plot_run` draws, plus the
summary figures). With a `meshcat` (made by the caller) the environment and the
long-term plan are drawn, a CoM sphere moves during the run, and after the run the
reactive path, its footholds and an animation of the CoM and leg are added (for
`meshcat.StaticHtml()`).

With `simulation.plant: multibody`, `run_reactive` hands over to `run_multibody`: the
same planners drive the quadruped as a discrete MultibodyPlant with contact
(`systems.multibody.build_multibody_diagram`); the run also stops when the robot falls,
its RunResult adds `fell`, `max_roll_pitch_deg` and `max_torque_ratio` to the summary
(`MULTIBODY_SUMMARY_KEYS`), and its Meshcat replay records the robot and its contact
forces together with the point-mass drawing.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Cylinder, Meshcat, MeshcatAnimation, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, EventStatus, LeafSystem
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from drake_locomotion.planning.check import smallest_obstacle_clearance
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.plan import Plan
from drake_locomotion.quadruped import FOOT_RADIUS, LEG_NAMES
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import Scenario
from drake_locomotion.systems.mpc_system import MpcSystem
from drake_locomotion.systems.multibody import (
    ROBOT_MODEL_PREFIX,
    ControllerGains,
    MultibodyDiagram,
    build_multibody_diagram,
)
from drake_locomotion.systems.perturbation import PerturbationSource
from drake_locomotion.systems.point_mass_plant import PointMassPlant
from drake_locomotion.systems.robot_poser import MpcHorizonPublisher, add_robot_view
from drake_locomotion.systems.vector_field_system import VectorFieldSystem
from drake_locomotion.terrain import TerrainModel
from drake_locomotion.visualization.meshcat_draw import (
    FOOTHOLD_RGBA,
    LEG_RGBA,
    draw_environment,
    draw_plan,
)
from drake_locomotion.visualization.replay import set_camera

# Meshcat prefixes and colours: long-term plan black (as in the paper's Fig. 10),
# reactive run red.
LONG_TERM_PREFIX = "long_term"
REACTIVE_PREFIX = "reactive"
LONG_TERM_RGBA = Rgba(0.1, 0.1, 0.1, 1.0)
REACTIVE_RGBA = Rgba(0.9, 0.0, 0.0, 1.0)
# CoM sphere radius [m] and leg radius [m] in Meshcat.
COM_RADIUS = 0.05
LEG_RADIUS = 0.01
# The run stops as fallen when the CoM is lower than this fraction of
# robot.com_height_min above the terrain [-].
FALL_HEIGHT_FRACTION = 0.5
# Keys of the run summary (apps/simulate.py --summary_json).
SUMMARY_KEYS = (
    "steps_planned",
    "steps_taken",
    "final_position_error",
    "max_deviation",
    "replans",
    "mpc_failures",
    "mpc_solve_time_median_s",
    "mpc_solve_time_p95_s",
    "mpc_solve_time_max_s",
    "realtime_factor",
    "success",
    "smallest_obstacle_clearance",
    "time_shift_s",
)
# Keys a multibody run's summary adds to SUMMARY_KEYS.
MULTIBODY_SUMMARY_KEYS = ("fell", "max_roll_pitch_deg", "max_torque_ratio")
# A multibody run has fallen when the torso's roll or pitch exceeds this [deg] ...
FALL_TILT_DEG = 20.0
# ... or the torso is lower than this fraction of robot.nominal_com_height above the
# terrain [-].
FALL_TORSO_HEIGHT_FRACTION = 0.6
# Smallest target tolerance of a multibody run [m] (the "within 10 cm").
MULTIBODY_TARGET_TOLERANCE = 0.10
# A multibody run has reached the target when it stays within the tolerance and slower
# than simulation.stop_speed this long [s] (the trot's sway crosses the speed bound
# while the robot still walks).
MULTIBODY_SETTLE_TIME = 0.3


@dataclass
class ReactiveDiagram:
    """The built Diagram and handles to its systems."""

    diagram: Diagram
    plant: PointMassPlant
    perturbation: PerturbationSource
    vector_field: VectorFieldSystem
    mpc: MpcSystem
    # Loggers of com_state (6), disturbance_acceleration (3) and deviation ε (1).
    com_logger: VectorLogSink
    disturbance_logger: VectorLogSink
    deviation_logger: VectorLogSink
    # Control period T [s].
    dt: float
    # The quadruped's MeshcatVisualizer (posed by RobotPoser), with a meshcat only.
    robot_visualizer: object = None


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


def nominal_step_duration(scenario: Scenario) -> float:
    """Stance plus aerial duration of the last gait segment [s]: the nominal step
    beyond the plan."""
    last = scenario.gait.segments[-1]
    return last.stance_duration + last.aerial_duration


def add_reactive_planner(
    builder: DiagramBuilder,
    scenario: Scenario,
    plan: Plan,
    *,
    mpc: Mpc | None = None,
    planner: Callable = plan_long_term,
) -> tuple[VectorFieldSystem, MpcSystem]:
    """Adds the VectorFieldSystem ("vector_field") and the MpcSystem ("mpc") to
    `builder`, with guidance connected; the caller connects both `com_state` inputs and
    uses `force` (or `mpc_solution`) for its plant. `mpc` defaults to
    `Mpc(scenario, plan)`; `planner` is the vector field's long-term re-planner."""
    mpc = mpc or Mpc(scenario, plan)
    vector_field = builder.AddNamedSystem(
        "vector_field",
        VectorFieldSystem(scenario, plan, mpc.horizon_samples, mpc.dt, planner=planner),
    )
    mpc_system = builder.AddNamedSystem("mpc", MpcSystem(mpc, scenario.robot.mass))
    builder.Connect(vector_field.GetOutputPort("guidance"), mpc_system.GetInputPort("guidance"))
    # Repeated MPC failures halt the robot and re-plan, like leaving the convergence space.
    builder.Connect(mpc_system.GetOutputPort("mpc_solution"), vector_field.GetInputPort("mpc_solution"))
    return vector_field, mpc_system


def build_reactive_diagram(
    scenario: Scenario,
    plan: Plan,
    meshcat: Meshcat | None = None,
    *,
    mpc: Mpc | None = None,
    planner: Callable = plan_long_term,
) -> ReactiveDiagram:
    """The point-mass closed loop tracking the long-term `plan` (see the module
    docstring; `mpc` and `planner` as in `add_reactive_planner`). The plant starts at
    the plan's first knot."""
    builder = DiagramBuilder()
    mass = scenario.robot.mass
    vector_field, mpc_system = add_reactive_planner(
        builder, scenario, plan, mpc=mpc, planner=planner
    )
    plant = builder.AddNamedSystem(
        "plant",
        PointMassPlant(
            mass, initial_position=plan.com_position[0], initial_velocity=plan.com_velocity[0]
        ),
    )
    perturbation = builder.AddNamedSystem(
        "perturbation",
        PerturbationSource(
            scenario.simulation.pushes, plan.step_start_times(), nominal_step_duration(scenario)
        ),
    )
    com_state = plant.GetOutputPort("com_state")
    builder.Connect(
        perturbation.GetOutputPort("disturbance_acceleration"),
        plant.GetInputPort("disturbance_acceleration"),
    )
    builder.Connect(com_state, vector_field.GetInputPort("com_state"))
    builder.Connect(com_state, mpc_system.GetInputPort("com_state"))
    builder.Connect(mpc_system.GetOutputPort("force"), plant.GetInputPort("force"))
    builder.ExportOutput(com_state, "com_state")
    builder.ExportOutput(mpc_system.GetOutputPort("mpc_solution"), "mpc_solution")
    dt = mpc_system.mpc.dt
    loggers = [
        LogVectorOutput(port, builder, publish_period=dt)
        for port in (
            com_state,
            perturbation.GetOutputPort("disturbance_acceleration"),
            vector_field.GetOutputPort("deviation"),
        )
    ]
    for logger, name in zip(loggers, ("com_log", "disturbance_log", "deviation_log"), strict=True):
        logger.set_name(name)
    if meshcat is not None:
        draw_environment(meshcat, scenario)
        draw_plan(meshcat, plan, prefix=LONG_TERM_PREFIX, color=LONG_TERM_RGBA)
        set_camera(meshcat, plan)
        viewer = builder.AddNamedSystem("com_meshcat", ComMeshcatPublisher(meshcat, dt))
        builder.Connect(com_state, viewer.GetInputPort("com_state"))
        # The quadruped posed from the current plan at every publish, and the MPC's
        # horizon (live).
        mpc_solution = mpc_system.GetOutputPort("mpc_solution")
        robot_visualizer = add_robot_view(builder, com_state, mpc_solution, scenario, meshcat, dt)
        horizon = builder.AddNamedSystem("mpc_horizon_meshcat", MpcHorizonPublisher(meshcat, dt))
        builder.Connect(mpc_solution, horizon.mpc_solution_input)
    else:
        robot_visualizer = None
    diagram = builder.Build()
    diagram.set_name("reactive_locomotion")
    return ReactiveDiagram(
        diagram, plant, perturbation, vector_field, mpc_system, *loggers, dt, robot_visualizer
    )


# ----------------------------------------------------------------------------------
# The run.


@dataclass
class RunResult:
    """A closed-loop run: logs at the control period and the summary figures."""

    # Log times (M,) [s]; CoM position and velocity (M, 3) [m, m/s]; push acceleration
    # (M, 3) [m/s²]; signed deviation ε (M,) [m].
    times: np.ndarray
    com_position: np.ndarray
    com_velocity: np.ndarray
    disturbance: np.ndarray
    deviation: np.ndarray
    # A push acts (M,), and its sign along the start->target direction (M,) in {+1, -1,
    # 0} (for a push across it, the sign of its largest component).
    push_active: np.ndarray
    push_sign: np.ndarray
    # Footholds the MPC used, one per step taken in stance (K, 3) [m].
    footholds: np.ndarray
    # Per log sample, the index into `footholds` of the supporting foothold, -1 aerial.
    support: np.ndarray
    # The long-term plan the run started with, and the one tracked at the end.
    long_term: Plan
    final_plan: Plan
    # Simulated times of halts and of successful long-term re-plans [s].
    halt_times: list
    replan_times: list
    # The pushes resolved to (t0, t1, acceleration) [s, s, m/s²].
    push_windows: list
    steps_planned: int
    steps_taken: int
    # |c_xy - target| at the end [m]; largest |ε| [m].
    final_position_error: float
    max_deviation: float
    replans: int
    replan_failures: int
    mpc_failures: int
    mpc_solve_time_median_s: float
    mpc_solve_time_p95_s: float
    mpc_solve_time_max_s: float
    # Simulated time over wall time of the simulation [-].
    realtime_factor: float
    # Target reached within simulation.target_tolerance and stopped before time_limit.
    success: bool
    sim_time_s: float
    wall_time_s: float
    # Smallest margin |q - P| - (r_obs + r_sec) of the logged CoM and the footholds over
    # every obstacle, known to the planner or not (None without obstacles) [m].
    smallest_obstacle_clearance: float | None = None
    # How much later than the long-term plan the run ended: sim time minus the plan's
    # duration [s] (the paper saw about 2 s under its pushes).
    time_shift_s: float = 0.0
    termination: str = ""
    solve_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    # point_mass or multibody (simulation.plant of the run).
    plant: str = "point_mass"
    # The distance to the target that counted as reached [m] (multibody runs:
    # max(simulation.target_tolerance, MULTIBODY_TARGET_TOLERANCE)).
    target_tolerance: float = 0.0
    # Multibody runs only (zero / False / None for the point mass):
    # the run stopped because the robot fell (see `run_multibody`);
    fell: bool = False
    # largest |roll| or |pitch| of the torso over the run [deg];
    max_roll_pitch_deg: float = 0.0
    # largest |τ_i| / effort limit_i over the actuators and the run (the controller
    # clips at 1.0) [-], the joint where it occurred and that torque [N·m];
    max_torque_ratio: float = 0.0
    max_torque_joint: str = ""
    max_torque_nm: float = 0.0
    # lowest torso height above the terrain beneath it [m];
    min_torso_height: float | None = None
    # smallest gap between a foot sphere (any foot, stance or swing) and an obstacle
    # cylinder's surface (r_obs, no security radius) over the run, ≤ 0 when a foot
    # touched it [m] (None without obstacles), and when a foot first touched one [s]
    # (None: never).
    min_foot_obstacle_gap: float | None = None
    foot_obstacle_contact_time_s: float | None = None

    def summary(self) -> dict:
        """The figures of `SUMMARY_KEYS`, and for a multibody run those of
        `MULTIBODY_SUMMARY_KEYS` after them."""
        keys = SUMMARY_KEYS + (MULTIBODY_SUMMARY_KEYS if self.plant == "multibody" else ())
        return {key: getattr(self, key) for key in keys}


def _push_sign(acceleration: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Per row, sign(a · direction), or the sign of the largest component of a push
    perpendicular to it; 0 without a push."""
    along = acceleration[:, :2] @ direction
    largest = acceleration[np.arange(len(acceleration)), np.argmax(np.abs(acceleration), axis=1)]
    sign = np.where(np.abs(along) > 1e-12, np.sign(along), np.sign(largest))
    return sign.astype(int)


class _Progress:
    """A one-line progress bar on stderr, redrawn with '\\r' at most every 0.2 s."""

    def __init__(self, time_limit: float, enabled: bool) -> None:
        self._limit, self._enabled, self._last = time_limit, enabled, -np.inf
        self._latest: tuple | None = None

    def update(self, t: float, distance: float, mode: str, force: bool = False) -> None:
        self._latest = (t, distance, mode)
        now = time.perf_counter()
        if not self._enabled or (now - self._last < 0.2 and not force):
            return
        self._last = now
        filled = int(30 * min(t / self._limit, 1.0))
        sys.stderr.write(
            f"\r[{'#' * filled}{'.' * (30 - filled)}] t = {t:6.2f} / {self._limit:.1f} s"
            f"  |c - target| = {distance:.3f} m  {mode:5s}"
        )
        sys.stderr.flush()

    def close(self) -> None:
        """Draws the latest state and ends the line."""
        if self._enabled:
            if self._latest is not None:
                self.update(*self._latest, force=True)
            sys.stderr.write("\n")
            sys.stderr.flush()


def run_reactive(
    scenario: Scenario,
    plan: Plan,
    meshcat: Meshcat | None = None,
    progress: bool = True,
    *,
    mpc: Mpc | None = None,
    planner: Callable = plan_long_term,
) -> RunResult:
    """Simulates the closed loop from the plan's start until the target is reached
    (horizontal CoM within `simulation.target_tolerance` of `task.target` and slower than
    `simulation.stop_speed`), the robot falls (CoM below FALL_HEIGHT_FRACTION of
    robot.com_height_min above the terrain) or `simulation.time_limit`; see the module
    docstring. `progress` draws a bar on stderr.

    With `simulation.plant: multibody` the run is `run_multibody`'s (same arguments,
    same RunResult, plus the multibody figures)."""
    if scenario.simulation.plant == "multibody":
        return run_multibody(scenario, plan, meshcat, progress, mpc=mpc, planner=planner)
    if scenario.simulation.plant != "point_mass":
        raise ValueError(
            f"simulation.plant: expected point_mass or multibody, got {scenario.simulation.plant!r}"
        )
    built = build_reactive_diagram(scenario, plan, meshcat, mpc=mpc, planner=planner)
    diagram, sim_config = built.diagram, scenario.simulation
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(0.0)
    context = simulator.get_mutable_context()
    plant_context = built.plant.GetMyContextFromRoot(context)
    vf_context = built.vector_field.GetMyContextFromRoot(context)
    target = np.asarray(scenario.task.target, dtype=float)
    terrain = TerrainModel(scenario.terrain)
    fall_height = FALL_HEIGHT_FRACTION * scenario.robot.com_height_min
    bar = _Progress(sim_config.time_limit, progress)
    outcome = {"reached": False}

    def monitor(root_context):
        x = built.plant.com_state_output.Eval(plant_context)
        distance = float(np.linalg.norm(x[:2] - target))
        bar.update(root_context.get_time(), distance, built.vector_field.get_state(vf_context).mode)
        if (
            distance < sim_config.target_tolerance
            and np.linalg.norm(x[3:5]) < sim_config.stop_speed
        ):
            outcome["reached"] = True
            return EventStatus.ReachedTermination(diagram, "target reached")
        if x[2] - float(terrain.height(x[0], x[1])) < fall_height:
            return EventStatus.ReachedTermination(diagram, "fell: CoM too close to the ground")
        return EventStatus.DidNothing()

    simulator.set_monitor(monitor)
    recording = built.robot_visualizer is not None
    wall_start = time.perf_counter()
    try:
        if recording:
            built.robot_visualizer.StartRecording(set_transforms_while_recording=True)
        simulator.Initialize()
        status = simulator.AdvanceTo(sim_config.time_limit)
    finally:
        wall = time.perf_counter() - wall_start
        bar.close()
        if recording:
            built.robot_visualizer.StopRecording()
    run = _collect(
        scenario,
        plan,
        built,
        built.perturbation,
        context,
        outcome["reached"],
        wall,
        status.message(),
    )
    run.target_tolerance = float(sim_config.target_tolerance)
    if recording:
        draw_run(meshcat, run, built.dt, animation=built.robot_visualizer.get_mutable_recording())
        built.robot_visualizer.PublishRecording()
    elif meshcat is not None:
        draw_run(meshcat, run, built.dt)
    return run


def _collect(
    scenario, plan, built, pushes: PerturbationSource, context, reached, wall, message
) -> RunResult:
    """Reads the loggers and the systems' final states into a RunResult. `built` has
    `com_logger`, `disturbance_logger`, `deviation_logger`, `vector_field` and `mpc`
    (a ReactiveDiagram or a MultibodyDiagram); `pushes` the PerturbationSource."""
    com = built.com_logger.FindLog(context)
    times = com.sample_times().copy()
    x = com.data().T.copy()
    disturbance = built.disturbance_logger.FindLog(context).data().T.copy()
    deviation = built.deviation_logger.FindLog(context).data()[0].copy()
    vf_state = built.vector_field.get_state(built.vector_field.GetMyContextFromRoot(context))
    stats = built.mpc.get_stats(built.mpc.GetMyContextFromRoot(context))
    direction = np.asarray(scenario.task.target, float) - np.asarray(scenario.task.start, float)
    direction = direction / max(float(np.linalg.norm(direction)), 1e-12)
    active = np.linalg.norm(disturbance, axis=1) > 0.0
    trace_t = np.array([t for t, _ in stats.support_trace])
    trace_i = np.array([i for _, i in stats.support_trace], dtype=int)
    at = np.searchsorted(trace_t, times + 1e-9, side="right") - 1
    support = (
        np.where(at >= 0, trace_i[np.clip(at, 0, None)], -1)
        if len(trace_t)
        else np.full(len(times), -1)
    )
    solve_times = np.asarray(stats.solve_times, dtype=float)
    sim_time = float(context.get_time())
    final_error = float(np.linalg.norm(x[-1, :2] - np.asarray(scenario.task.target, float)))
    pct = (lambda q: float(np.percentile(solve_times, q))) if len(solve_times) else (lambda q: 0.0)
    return RunResult(
        times=times,
        com_position=x[:, :3],
        com_velocity=x[:, 3:],
        disturbance=disturbance,
        deviation=deviation,
        push_active=active,
        push_sign=np.where(active, _push_sign(disturbance, direction), 0),
        footholds=np.array(stats.footholds, dtype=float).reshape(-1, 3),
        support=support,
        long_term=plan,
        final_plan=vf_state.plan,
        halt_times=list(vf_state.halt_times),
        replan_times=list(vf_state.replan_times),
        push_windows=pushes.push_windows(),
        steps_planned=len(plan.footholds),
        steps_taken=len(stats.footholds),
        final_position_error=final_error,
        max_deviation=max(vf_state.max_abs_eps, float(np.max(np.abs(deviation), initial=0.0))),
        replans=vf_state.replans,
        replan_failures=vf_state.replan_failures,
        mpc_failures=stats.failures,
        mpc_solve_time_median_s=pct(50),
        mpc_solve_time_p95_s=pct(95),
        mpc_solve_time_max_s=float(solve_times.max(initial=0.0)),
        realtime_factor=sim_time / max(wall, 1e-9),
        success=bool(reached),
        sim_time_s=sim_time,
        wall_time_s=wall,
        smallest_obstacle_clearance=(
            smallest_obstacle_clearance(x[:, :3], stats.footholds, scenario.obstacles)
            if scenario.obstacles
            else None
        ),
        time_shift_s=sim_time - plan.duration,
        termination=message or ("target reached" if reached else "time limit"),
        solve_times=solve_times,
    )


# ----------------------------------------------------------------------------------
# The run on the multibody robot.


class _MultibodyWatch:
    """What `run_multibody`'s monitor measures at every plant step: the torso's tilt
    and height, the actuators' torques, the feet's gap to the obstacles, and whether
    the robot has fallen or settled at the target."""

    def __init__(self, scenario: Scenario, built: MultibodyDiagram, context) -> None:
        loop = built.loop
        self.plant = loop.plant
        self.plant_context = loop.plant.GetMyContextFromRoot(context)
        self.controller = loop.controller
        self.controller_context = loop.controller.GetMyContextFromRoot(context)
        self.torso = self.plant.GetBodyByName("torso", loop.model)
        self.feet = [self.plant.GetBodyByName(f"{leg}_foot", loop.model) for leg in LEG_NAMES]
        self.offset = loop.estimator.com_height_offset
        self.limits = loop.controller.effort_limits
        self.peak_torque = np.zeros_like(self.limits)
        self.terrain = TerrainModel(scenario.terrain)
        self.fall_height = FALL_TORSO_HEIGHT_FRACTION * scenario.robot.nominal_com_height
        self.max_tilt = np.radians(FALL_TILT_DEG)
        self.obstacles = [
            (ob.kind, float(ob.center[0]), float(ob.center[1]), float(ob.radius) + FOOT_RADIUS)
            for ob in scenario.obstacles
        ]
        self.tilt = 0.0
        self.min_height = np.inf
        self.gap = np.inf
        self.contact_time: float | None = None
        self.fell = ""

    def step(self, t: float) -> str:
        """Updates the figures from the state at time `t` [s]; returns why the robot
        fell, or ""."""
        plant, ctx = self.plant, self.plant_context
        X = plant.EvalBodyPoseInWorld(ctx, self.torso)
        R = X.rotation().matrix()
        p = X.translation()
        # R = Rz(yaw) Ry(pitch) Rx(roll): R20 = -sin(pitch), R21 / R22 = tan(roll).
        pitch = abs(float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0))))
        roll = abs(float(np.arctan2(R[2, 1], R[2, 2])))
        self.tilt = max(self.tilt, roll, pitch)
        height = float(p[2] - self.terrain.height(p[0], p[1]))
        self.min_height = min(self.min_height, height)
        u = self.controller.actuation_output.Eval(self.controller_context)
        np.maximum(self.peak_torque, np.abs(u), out=self.peak_torque)
        for body in self.feet if self.obstacles else ():
            f = plant.EvalBodyPoseInWorld(ctx, body).translation()
            for kind, a, b, r in self.obstacles:
                second = f[1] if kind == "vertical" else f[2]
                self.gap = min(self.gap, float(np.hypot(f[0] - a, second - b)) - r)
        if self.contact_time is None and self.gap <= 0.0:
            self.contact_time = t
        if roll > self.max_tilt or pitch > self.max_tilt:
            self.fell = f"fell: torso tilted {np.degrees(max(roll, pitch)):.1f} deg"
        elif height < self.fall_height:
            self.fell = f"fell: torso {height:.3f} m above the ground"
        return self.fell

    def com_state(self) -> np.ndarray:
        """(c, ċ) of the point mass, as the StateEstimator gives it [m, m/s]."""
        c = self.plant.CalcCenterOfMassPositionInWorld(self.plant_context)
        v = self.plant.CalcCenterOfMassTranslationalVelocityInWorld(self.plant_context)
        return np.concatenate([c + (0.0, 0.0, self.offset), v])


def run_multibody(
    scenario: Scenario,
    plan: Plan,
    meshcat: Meshcat | None = None,
    progress: bool = True,
    *,
    mpc: Mpc | None = None,
    planner: Callable = plan_long_term,
    gains: ControllerGains | None = None,
    obstacles_collide: bool = True,
) -> RunResult:
    """The reactive loop on the full-physics quadruped (`systems.multibody.
    build_multibody_diagram`: a discrete MultibodyPlant with contact at
    `simulation.multibody_time_step`, StateEstimator → VectorFieldSystem + MpcSystem →
    QuadrupedController, pushes as forces on the torso), from the plan's start until

    - fallen: the torso's roll or pitch exceeds FALL_TILT_DEG (20°), or the torso is
      lower than FALL_TORSO_HEIGHT_FRACTION (60 %) of `robot.nominal_com_height` above
      the terrain;
    - reached: the CoM (horizontal) has stayed within max(`simulation.target_tolerance`,
      MULTIBODY_TARGET_TOLERANCE) of `task.target` and slower than
      `simulation.stop_speed` for MULTIBODY_SETTLE_TIME. The tolerance is at least
      10 cm (the issue's "reaches the target within 10 cm"): the whole-body controller
      does not put the real CoM within the point mass's 5 cm;
    - or `simulation.time_limit`.

    Success: reached and not fallen. The RunResult has the point-mass run's figures
    (logged at the control period, from the estimator's com_state), `plant =
    "multibody"`, and `fell`, `max_roll_pitch_deg`, `max_torque_ratio` (largest |τ| /
    effort limit of the applied torques), `max_torque_joint`, `min_torso_height` and
    `min_foot_obstacle_gap` / `foot_obstacle_contact_time_s`, measured at every plant
    step; `final_position_error` is
    the CoM's at the end of the run.

    With a `meshcat` (made by the caller): the environment and the long-term plan are
    drawn as for the point mass, the robot and its contact forces by a MeshcatVisualizer
    and a ContactVisualizer (publishing at 30 Hz, live), recorded during the run; the
    reactive path, its footholds and the CoM are then added to that recording, which is
    published (for `meshcat.StaticHtml()`). `mpc`, `planner`: as in `run_reactive`;
    `gains`: the controller's; `obstacles_collide=False` makes the obstacles visual only
    (a diagnosis: does the robot fall because a foot hits one?)."""
    built = build_multibody_diagram(
        scenario,
        plan,
        meshcat,
        mpc=mpc,
        planner=planner,
        gains=gains,
        obstacles_collide=obstacles_collide,
    )
    diagram, sim_config = built.diagram, scenario.simulation
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(0.0)
    context = simulator.get_mutable_context()
    vf_context = built.vector_field.GetMyContextFromRoot(context)
    watch = _MultibodyWatch(scenario, built, context)
    target = np.asarray(scenario.task.target, dtype=float)
    tolerance = max(float(sim_config.target_tolerance), MULTIBODY_TARGET_TOLERANCE)
    # The target is checked (and the bar drawn) every check_period of simulated time [s].
    check_period = 0.01
    bar = _Progress(sim_config.time_limit, progress)
    outcome = {"reached": False, "since": None, "next": 0.0}

    def monitor(root_context):
        t = root_context.get_time()
        fell = watch.step(t)
        if fell:
            return EventStatus.ReachedTermination(diagram, fell)
        if t + 1e-9 < outcome["next"]:
            return EventStatus.DidNothing()
        outcome["next"] = t + check_period
        x = watch.com_state()
        distance = float(np.linalg.norm(x[:2] - target))
        bar.update(t, distance, built.vector_field.get_state(vf_context).mode)
        if distance < tolerance and np.linalg.norm(x[3:5]) < sim_config.stop_speed:
            if outcome["since"] is None:
                outcome["since"] = t
            if t - outcome["since"] >= MULTIBODY_SETTLE_TIME - 1e-9:
                outcome["reached"] = True
                return EventStatus.ReachedTermination(diagram, "target reached")
        else:
            outcome["since"] = None
        return EventStatus.DidNothing()

    simulator.set_monitor(monitor)
    recording = meshcat is not None and built.visualizer is not None
    if meshcat is not None:
        draw_environment(meshcat, scenario)
        draw_plan(meshcat, plan, prefix=LONG_TERM_PREFIX, color=LONG_TERM_RGBA)
        set_camera(meshcat, plan)
    wall_start = time.perf_counter()
    try:
        if recording:
            built.visualizer.StartRecording(set_transforms_while_recording=True)
        simulator.Initialize()
        if meshcat is not None:
            _hide_plant_world_geometry(meshcat, built)
        status = simulator.AdvanceTo(sim_config.time_limit)
    finally:
        wall = time.perf_counter() - wall_start
        bar.close()
        if recording:
            built.visualizer.StopRecording()
    run = _collect(
        scenario,
        plan,
        built,
        built.pushes,
        context,
        outcome["reached"] and not watch.fell,
        wall,
        status.message(),
    )
    final = watch.com_state()
    names = [
        built.loop.plant.get_joint_actuator(a).name()
        for a in built.loop.plant.GetJointActuatorIndices(built.loop.model)
    ]
    ratio = watch.peak_torque / watch.limits
    worst = int(np.argmax(ratio))
    run.plant = "multibody"
    run.target_tolerance = tolerance
    run.final_position_error = float(np.linalg.norm(final[:2] - target))
    run.fell = bool(watch.fell)
    run.max_roll_pitch_deg = float(np.degrees(watch.tilt))
    run.max_torque_ratio = float(ratio[worst])
    run.max_torque_joint = names[worst]
    run.max_torque_nm = float(watch.peak_torque[worst])
    run.min_torso_height = float(watch.min_height)
    run.min_foot_obstacle_gap = float(watch.gap) if scenario.obstacles else None
    run.foot_obstacle_contact_time_s = watch.contact_time
    if recording:
        animation = built.visualizer.get_mutable_recording()
        draw_run(meshcat, run, built.dt, animation=animation)
        built.visualizer.PublishRecording()
    return run


def _hide_plant_world_geometry(meshcat: Meshcat, built: MultibodyDiagram) -> None:
    """Hides the plant's own drawing of the ground and obstacles (world-body
    illustration geometry), which `draw_environment` draws already: two coincident
    surfaces flicker."""
    plant, scene_graph = built.loop.plant, built.loop.scene_graph
    inspector = scene_graph.model_inspector()
    for geometry_id in plant.GetVisualGeometriesForBody(plant.world_body()):
        name = inspector.GetName(geometry_id).split("::")[-1]
        path = f"{ROBOT_MODEL_PREFIX}/{name}"
        if meshcat.HasPath(path):
            meshcat.SetProperty(path, "visible", False)


# ----------------------------------------------------------------------------------
# Meshcat replay of a run.


def draw_run(
    meshcat: Meshcat, run: RunResult, dt: float, animation: MeshcatAnimation | None = None
) -> MeshcatAnimation:
    """Draws the reactive CoM path (red line) and footholds (green) under "reactive",
    the final long-term plan if it was re-planned, and sets an animation at 1/dt frames
    per second: the CoM sphere, each foothold shown from its first use, and the leg
    from the supporting foothold to the CoM. Returns the animation.

    With an `animation` (e.g. a MeshcatVisualizer's recording) the key frames are added
    to it instead, at its own frame rate (log sample k at frame round(t_k fps)), and it
    is not handed to Meshcat: the caller publishes it."""
    meshcat.SetLine(
        f"{REACTIVE_PREFIX}/com_path", np.asfortranarray(run.com_position.T), 3.0, REACTIVE_RGBA
    )
    if run.replans:
        draw_plan(
            meshcat,
            run.final_plan,
            prefix=f"{LONG_TERM_PREFIX}_replanned",
            color=Rgba(0.2, 0.2, 0.8, 1.0),
        )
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
        meshcat.SetObject(path, Sphere(0.025), FOOTHOLD_RGBA)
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
