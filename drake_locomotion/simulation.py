"""One closed-loop run of a scenario on either plant (paper Sec. 4-5.3):
`run(scenario, plan)` builds the point-mass loop (`diagrams.point_mass`) or the
multibody loop (`diagrams.multibody`) as `simulation.plant` says, simulates it from the
plan's start until the target is reached, the robot falls or `simulation.time_limit`,
and returns one RunResult.

Ends of a run:
- point mass: reached when the CoM (horizontal) is within `simulation.target_tolerance`
  of `task.target` and slower than `simulation.stop_speed`; fallen when the CoM is lower
  than FALL_HEIGHT_FRACTION of `robot.com_height_min` above the terrain;
- multibody: fallen when the torso's roll or pitch exceeds FALL_TILT_DEG or the torso is
  lower than FALL_TORSO_HEIGHT_FRACTION of `robot.nominal_com_height` above the terrain
  (under its two ends: `torso_ground`);
  reached when the CoM has stayed within max(`simulation.target_tolerance`,
  MULTIBODY_TARGET_TOLERANCE) of the target and slower than `simulation.stop_speed` for
  MULTIBODY_SETTLE_TIME (the whole-body controller does not put the real CoM within the
  point mass's 5 cm). Its RunResult adds the multibody figures measured at every plant
  step (`MULTIBODY_SUMMARY_KEYS` and the fields after them).

With a `meshcat` (the caller's; nothing here starts one) the scene and the live views
are drawn during the run, and after it the reactive path, its footholds and the CoM are
added to the robot's recording, which is published (for `meshcat.StaticHtml()`).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus

from drake_locomotion.body_clearance import BodyClearanceMonitor
from drake_locomotion.diagrams.multibody import MultibodyDiagram, build_multibody_diagram
from drake_locomotion.diagrams.point_mass import PointMassDiagram, build_point_mass_diagram
from drake_locomotion.diagrams.reactive_planner import ClosedLoop
from drake_locomotion.planning.check import smallest_obstacle_clearance
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.plan import Plan
from drake_locomotion.planning.solved_timing import plan_at_solved_timing
from drake_locomotion.quadruped import robot_in_plant
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.run_result import RunResult, push_sign
from drake_locomotion.scenario import Scenario
from drake_locomotion.systems.quadruped_controller import ControllerGains
from drake_locomotion.terrain import TerrainModel
from drake_locomotion.visualization.live import draw_run, draw_run_scene, hide_plant_world_geometry

# The point mass has fallen when its CoM is lower than this fraction of
# robot.com_height_min above the terrain [-].
FALL_HEIGHT_FRACTION = 0.5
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
# A multibody run counts as airborne when every foot sphere is this far above the
# terrain [m] for at least FLIGHT_MIN_DURATION [s].
FLIGHT_FOOT_GAP = 0.004
FLIGHT_MIN_DURATION = 0.02
# A multibody run checks the target (and redraws the progress bar) this often [s].
MULTIBODY_CHECK_PERIOD = 0.01
PLANTS = ("point_mass", "multibody")


def closed_loop_timing(scenario: Scenario, plan: Plan, name: str = "") -> tuple:
    """(scenario, plan) for the closed loop. A plan whose step durations were decisions
    (gait.segments[].timing) runs at its solved durations: the scenario's gait becomes
    those durations rounded to the MPC's sample interval T (fixed timing: the MPC
    samples at T) and the long-term plan is solved again on that schedule, from the same
    start, warm-started from the free plan (`solved_timing.plan_at_solved_timing`); the
    plan is None when that solve fails. Unchanged
    without free timing."""
    if not any(seg.timing is not None for seg in scenario.gait.segments):
        return scenario, plan
    fixed, result = plan_at_solved_timing(scenario, plan, name or plan.metadata.get("scenario", ""))
    return fixed, result.plan if result.success else None


def run(
    scenario: Scenario,
    plan: Plan,
    *,
    meshcat: Meshcat | None = None,
    progress: bool = True,
    mpc: Mpc | None = None,
    planner: Callable = plan_long_term,
    gains: ControllerGains | None = None,
    obstacles_collide: bool = True,
) -> RunResult:
    """Simulates the reactive loop of `scenario` on `simulation.plant` from the start of
    the long-term `plan` (see the module docstring) and returns its RunResult.
    `progress` draws a bar on stderr. `mpc`: the Mpc to use (default `Mpc(scenario,
    plan)`); `planner`: the vector field's long-term re-planner. Multibody only:
    `gains` (the controller's) and `obstacles_collide=False` (obstacles visual only: a
    diagnosis, does the robot fall because a foot hits one?)."""
    kind = scenario.simulation.plant
    scenario, timed = closed_loop_timing(scenario, plan)
    if timed is None:
        raise ValueError("gait.segments[].timing: the plan at its solved durations did not solve")
    plan = timed
    if kind not in PLANTS:
        raise ValueError(f"simulation.plant: expected point_mass or multibody, got {kind!r}")
    terrain = TerrainModel(scenario.terrain)
    if meshcat is not None:
        draw_run_scene(meshcat, scenario, plan)
    if kind == "point_mass":
        built = build_point_mass_diagram(scenario, plan, terrain, meshcat, mpc=mpc, planner=planner)
    else:
        built = build_multibody_diagram(
            scenario,
            plan,
            terrain,
            meshcat,
            mpc=mpc,
            planner=planner,
            gains=gains,
            obstacles_collide=obstacles_collide,
        )
    simulator = Simulator(built.diagram)
    simulator.set_target_realtime_rate(scenario.simulation.target_realtime_rate)
    context = simulator.get_mutable_context()
    if isinstance(built, PointMassDiagram):
        watch = _PointMassWatch(scenario, built, context, terrain)
    else:
        watch = _MultibodyWatch(scenario, built, context, terrain)
    vector_field = built.planner.vector_field
    vf_context = vector_field.GetMyContextFromRoot(context)
    bar = _Progress(scenario.simulation.time_limit, progress)

    def monitor(root_context):
        t = root_context.get_time()
        ended = watch.step(t)
        vf = vector_field.get_state(vf_context)
        if not ended and vf.gave_up:
            ended = f"gave up: {vf.gave_up}"
        if watch.distance is not None:
            bar.update(t, watch.distance, vector_field.get_state(vf_context).mode)
        if ended:
            return EventStatus.ReachedTermination(built.diagram, ended)
        return EventStatus.DidNothing()

    simulator.set_monitor(monitor)
    recorder = built.recorder
    wall_start = time.perf_counter()
    try:
        if recorder is not None:
            recorder.StartRecording(set_transforms_while_recording=True)
        simulator.Initialize()
        if meshcat is not None and isinstance(built, MultibodyDiagram):
            hide_plant_world_geometry(meshcat, built.loop.plant, built.loop.scene_graph)
        status = simulator.AdvanceTo(scenario.simulation.time_limit)
    finally:
        wall = time.perf_counter() - wall_start
        bar.close()
        if recorder is not None:
            recorder.StopRecording()
    try:
        result = _collect(scenario, plan, built, context, watch, wall, status.message())
        if meshcat is not None:
            animation = recorder.get_mutable_recording() if recorder is not None else None
            draw_run(meshcat, result, built.planner.dt, animation=animation)
            if recorder is not None:
                recorder.PublishRecording()
    finally:
        built.planner.mpc.release()  # else every run's Mpc stays in memory (its docstring)
    return result


class _PointMassWatch:
    """What the monitor checks of a point-mass run after every step."""

    def __init__(self, scenario: Scenario, built: PointMassDiagram, context, terrain) -> None:
        self._plant = built.plant
        self._plant_context = built.plant.GetMyContextFromRoot(context)
        self._target = np.asarray(scenario.task.target, dtype=float)
        self._terrain = terrain
        self._fall_height = FALL_HEIGHT_FRACTION * scenario.robot.com_height_min
        self._sim = scenario.simulation
        self.tolerance = float(scenario.simulation.target_tolerance)
        self.reached = False
        self.distance: float | None = None

    def step(self, t: float) -> str:
        """Why the run ends at time `t` [s], or ""."""
        x = self._plant.com_state_output.Eval(self._plant_context)
        self.distance = float(np.linalg.norm(x[:2] - self._target))
        if (
            self.distance < self._sim.target_tolerance
            and np.linalg.norm(x[3:5]) < self._sim.stop_speed
        ):
            self.reached = True
            return "target reached"
        if x[2] - float(self._terrain.height(x[0], x[1])) < self._fall_height:
            return "fell: CoM too close to the ground"
        return ""

    def figures(self, com_position: np.ndarray) -> dict:
        """The RunResult fields of this plant, given the logged CoM positions [m]."""
        final_error = float(np.linalg.norm(com_position[-1, :2] - self._target))
        return {
            "plant": "point_mass",
            "success": self.reached,
            "target_tolerance": self.tolerance,
            "final_position_error": final_error,
        }


def torso_ground(terrain, p, R, half_length: float) -> float:
    """The ground under a torso at `p` with rotation matrix `R` [m]: the mean of
    f_terr under its two ends, `half_length` before and behind `p` along its forward
    axis (on a plane, f_terr under `p`). A torso across a step's edge, over both
    levels like its legs, is measured from between them: from the top alone, the
    robot standing on a pair that straddles the edge in step_transition read 0.27 m,
    below FALL_TORSO_HEIGHT_FRACTION of the nominal height, with its legs loaded and
    its torso within 9° of level. The terrain under `p` itself when lower: a torso
    before the edge whose front end reaches over the top, crouched for the jump onto
    it (0.46 m up, as low as the plan's take-off stance less `takeoff_crouch`), read
    0.32 m from between the levels, and its run ended as a fall."""
    dx, dy = half_length * float(R[0, 0]), half_length * float(R[1, 0])
    front = float(terrain.height(p[0] + dx, p[1] + dy))
    ends = 0.5 * (front + float(terrain.height(p[0] - dx, p[1] - dy)))
    return min(ends, float(terrain.height(p[0], p[1])))


class _MultibodyWatch:
    """What the monitor measures of a multibody run at every plant step: the torso's
    tilt and height, the actuators' torques, the feet's gap to the obstacles, and
    whether the robot has fallen or settled at the target."""

    def __init__(self, scenario: Scenario, built: MultibodyDiagram, context, terrain) -> None:
        loop = built.loop
        self.plant = loop.plant
        self.plant_context = loop.plant.GetMyContextFromRoot(context)
        self.controller = loop.controller
        self.controller_context = loop.controller.GetMyContextFromRoot(context)
        parts = robot_in_plant(self.plant)
        self.torso = parts.base
        self.feet = parts.feet
        self.foot_radius = foot_radius = parts.description.foot_radius
        self.offset = loop.estimator.com_height_offset
        self.limits = loop.controller.effort_limits
        self.joint_names = [
            loop.plant.get_joint_actuator(a).name()
            for a in loop.plant.GetJointActuatorIndices(loop.model)
        ]
        self.peak_torque = np.zeros_like(self.limits)
        self.terrain = terrain
        self._flat_height = float(terrain.height(0.0, 0.0)) if terrain.kind == "flat" else None
        self.fall_height = FALL_TORSO_HEIGHT_FRACTION * scenario.robot.nominal_com_height
        self.hip_half_length = float(scenario.robot.hip_half_length)
        self.max_tilt = np.radians(FALL_TILT_DEG)
        self.has_obstacles = bool(scenario.obstacles)
        self.obstacles = [
            (ob.kind, float(ob.center[0]), float(ob.center[1]), float(ob.radius) + foot_radius)
            for ob in scenario.obstacles
        ]
        self.target = np.asarray(scenario.task.target, dtype=float)
        self.stop_speed = scenario.simulation.stop_speed
        self.tolerance = max(
            float(scenario.simulation.target_tolerance), MULTIBODY_TARGET_TOLERANCE
        )
        self.tilt = 0.0
        self.min_height = np.inf
        self.gap = np.inf
        self.contact_time: float | None = None
        self.bodies = (
            BodyClearanceMonitor(
                loop.plant, loop.scene_graph, loop.model, parts.base, scenario.obstacles
            )
            if scenario.obstacles
            else None
        )
        self.fell = ""
        self.reached = False
        self.distance: float | None = None
        self._since: float | None = None
        self._next_check = 0.0
        self.flights: list = []
        self._flight: dict | None = None

    def step(self, t: float) -> str:
        """Updates the figures from the state at time `t` [s]; returns why the run
        ends (fallen, or settled at the target), or ""."""
        self.distance = None
        fell = self._measure(t)
        if fell:
            return fell
        if t + 1e-9 < self._next_check:
            return ""
        self._next_check = t + MULTIBODY_CHECK_PERIOD
        x = self.com_state()
        self.distance = float(np.linalg.norm(x[:2] - self.target))
        if self.distance < self.tolerance and np.linalg.norm(x[3:5]) < self.stop_speed:
            if self._since is None:
                self._since = t
            if t - self._since >= MULTIBODY_SETTLE_TIME - 1e-9:
                self.reached = True
                return "target reached"
        else:
            self._since = None
        return ""

    def _height(self, x: float, y: float) -> float:
        """f_terr(x, y) [m] (flat ground without numpy: this runs at every step)."""
        if self._flat_height is not None:
            return self._flat_height
        return float(self.terrain.height(x, y))

    def _torso_ground(self, p, R) -> float:
        """`torso_ground` (flat ground without numpy)."""
        if self._flat_height is not None:
            return self._flat_height
        return torso_ground(self.terrain, p, R, self.hip_half_length)

    def _measure(self, t: float) -> str:
        plant, ctx = self.plant, self.plant_context
        X = plant.EvalBodyPoseInWorld(ctx, self.torso)
        R = X.rotation().matrix()
        p = X.translation().tolist()
        # R = Rz(yaw) Ry(pitch) Rx(roll): R20 = -sin(pitch), R21 / R22 = tan(roll).
        pitch = abs(math.asin(min(max(-float(R[2, 0]), -1.0), 1.0)))
        roll = abs(math.atan2(float(R[2, 1]), float(R[2, 2])))
        self.tilt = max(self.tilt, roll, pitch)
        height = p[2] - self._torso_ground(p, R)
        self.min_height = min(self.min_height, height)
        u = self.controller.actuation_output.Eval(self.controller_context)
        np.maximum(self.peak_torque, np.abs(u), out=self.peak_torque)
        for body in self.feet if self.obstacles else ():
            f = plant.EvalBodyPoseInWorld(ctx, body).translation().tolist()
            for kind, a, b, r in self.obstacles:
                second = f[1] if kind == "vertical" else f[2]
                self.gap = min(self.gap, math.hypot(f[0] - a, second - b) - r)
        if self.contact_time is None and self.gap <= 0.0:
            self.contact_time = t
        if self.bodies is not None:
            self.bodies.update(ctx, t)
        self._record_flight(t)
        if roll > self.max_tilt or pitch > self.max_tilt:
            self.fell = f"fell: torso tilted {np.degrees(max(roll, pitch)):.1f} deg"
        elif height < self.fall_height:
            self.fell = f"fell: torso {height:.3f} m above the ground"
        return self.fell

    def _record_flight(self, t: float) -> None:
        """Flight bookkeeping: all four feet off the ground (FLIGHT_FOOT_GAP)."""
        plant, ctx = self.plant, self.plant_context
        airborne = True
        for body in self.feet:
            f = plant.EvalBodyPoseInWorld(ctx, body).translation().tolist()
            if f[2] - self.foot_radius - self._height(f[0], f[1]) < FLIGHT_FOOT_GAP:
                airborne = False
                break
        if airborne:
            x = self.com_state()
            height = float(x[2] - self.terrain.height(x[0], x[1]))
            if self._flight is None:
                self._flight = {
                    "takeoff_time_s": t,
                    "takeoff_velocity": x[3:].tolist(),
                    "apex_height_m": height,
                }
            self._flight["apex_height_m"] = max(self._flight["apex_height_m"], height)
            self._flight["touchdown_time_s"] = t
        elif self._flight is not None:
            flight, self._flight = self._flight, None
            if flight["touchdown_time_s"] - flight["takeoff_time_s"] >= FLIGHT_MIN_DURATION:
                self.flights.append(flight)

    def _body_figures(self) -> dict:
        """The RunResult fields of the whole body's gap to the cylinders."""
        if self.bodies is None:
            return {}
        clearance = self.bodies.result
        return {
            "min_body_obstacle_gap": float(clearance.gap),
            "min_body_obstacle_gap_body": clearance.body,
            "body_obstacle_contact_time_s": clearance.contact_time,
        }

    def com_state(self) -> np.ndarray:
        """(c, ċ) of the point mass, as the StateEstimator gives it [m, m/s]."""
        c = self.plant.CalcCenterOfMassPositionInWorld(self.plant_context)
        v = self.plant.CalcCenterOfMassTranslationalVelocityInWorld(self.plant_context)
        return np.concatenate([c + (0.0, 0.0, self.offset), v])

    def figures(self, com_position: np.ndarray) -> dict:
        """The RunResult fields of this plant (the final error from the CoM at the end
        of the run, not from the last log sample)."""
        ratio = self.peak_torque / self.limits
        worst = int(np.argmax(ratio))
        return {
            "plant": "multibody",
            "success": self.reached and not self.fell,
            "target_tolerance": self.tolerance,
            "final_position_error": float(np.linalg.norm(self.com_state()[:2] - self.target)),
            "fell": bool(self.fell),
            "max_roll_pitch_deg": float(np.degrees(self.tilt)),
            "max_torque_ratio": float(ratio[worst]),
            "max_torque_joint": self.joint_names[worst],
            "max_torque_nm": float(self.peak_torque[worst]),
            "min_torso_height": float(self.min_height),
            "min_foot_obstacle_gap": float(self.gap) if self.has_obstacles else None,
            "foot_obstacle_contact_time_s": self.contact_time,
            **self._body_figures(),
            "flights": list(self.flights),
        }


def _collect(
    scenario: Scenario, plan: Plan, built: ClosedLoop, context, watch, wall: float, message: str
) -> RunResult:
    """The RunResult of a finished run: the loggers, the systems' final states and the
    watch's figures."""
    com = built.loggers.com.FindLog(context)
    times = com.sample_times().copy()
    x = com.data().T.copy()
    disturbance = built.loggers.disturbance.FindLog(context).data().T.copy()
    deviation = built.loggers.deviation.FindLog(context).data()[0].copy()
    vector_field, mpc = built.planner.vector_field, built.planner.mpc
    vf_state = vector_field.get_state(vector_field.GetMyContextFromRoot(context))
    stats = mpc.get_stats(mpc.GetMyContextFromRoot(context))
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

    def percentile(q: float) -> float:
        return float(np.percentile(solve_times, q)) if len(solve_times) else 0.0

    figures = watch.figures(x[:, :3])
    return RunResult(
        times=times,
        com_position=x[:, :3],
        com_velocity=x[:, 3:],
        disturbance=disturbance,
        deviation=deviation,
        push_active=active,
        push_sign=np.where(active, push_sign(disturbance, direction), 0),
        footholds=np.array(stats.footholds, dtype=float).reshape(-1, 3),
        support=support,
        long_term=plan,
        final_plan=vf_state.plan,
        halt_times=list(vf_state.halt_times),
        replan_times=list(vf_state.replan_times),
        push_windows=built.planner.pushes.push_windows(),
        steps_planned=len(plan.footholds),
        steps_taken=len(stats.footholds),
        max_deviation=max(vf_state.max_abs_eps, float(np.max(np.abs(deviation), initial=0.0))),
        replans=vf_state.replans,
        replan_failures=vf_state.replan_failures,
        mpc_failures=stats.failures,
        mpc_within_tolerance=stats.within_tolerance,
        mpc_solve_time_median_s=percentile(50),
        mpc_solve_time_p95_s=percentile(95),
        mpc_solve_time_max_s=float(solve_times.max(initial=0.0)),
        realtime_factor=sim_time / max(wall, 1e-9),
        sim_time_s=sim_time,
        wall_time_s=wall,
        smallest_obstacle_clearance=(
            smallest_obstacle_clearance(x[:, :3], stats.footholds, scenario.obstacles)
            if scenario.obstacles
            else None
        ),
        time_shift_s=sim_time - plan.duration,
        termination=message or ("target reached" if watch.reached else "time limit"),
        solve_times=solve_times,
        **figures,
    )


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
