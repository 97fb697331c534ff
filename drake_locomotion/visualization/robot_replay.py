"""The quadruped following a point-mass plan: its whole-body motion (feet from the plan,
joints from the IK) and its replay as a Meshcat animation.

`robot_motion_from_plan` places the feet with `feet_from_plan`, solves `LegIk` at every
knot and measures the result: how far the stance feet are from the plan's footholds, how
high the feet are above the terrain, and how close the joints come to their limits.

`RobotReplay` is a small kinematic Diagram (MultibodyPlant with time_step 0, SceneGraph,
MeshcatVisualizer under `live.ROBOT_MODEL_PREFIX`) built once on the caller's `meshcat`;
`record` turns a joint trajectory into a Meshcat animation through the visualizer's
recording (StartRecording / ForcedPublish per frame / StopRecording / PublishRecording).
Nothing here starts a Meshcat server.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Meshcat, MeshcatAnimation, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from drake_locomotion.foot_placement import feet_from_plan
from drake_locomotion.planning.plan import Plan
from drake_locomotion.quadruped import LegIk, add_quadruped, step_layout
from drake_locomotion.robots.description import RobotDescription, load_description
from drake_locomotion.scenario import Scenario
from drake_locomotion.terrain import TerrainModel
from drake_locomotion.visualization.live import ROBOT_MODEL_PREFIX

# ----------------------------------------------------------------------------------
# Whole-body motion.


@dataclass
class RobotMotion:
    """The quadruped's configuration at every knot of a plan, and how well it follows it."""

    # Knot times t_k, shape (N+1,) [s].
    times: np.ndarray
    # Generalized positions q_k (torso quaternion wxyz, torso xyz, twelve joints), shape
    # (N+1, nq) [-, m, rad].
    q: np.ndarray
    # Foot contact-point targets p_WC from `feet_from_plan`, shape (N+1, 4, 3) [m], legs
    # in LEG_NAMES order.
    feet_targets: np.ndarray
    # Contact points p_WC reached by the IK (forward kinematics of q), shape (N+1, 4, 3) [m].
    feet: np.ndarray
    # ||p_WC(q_k) - target|| per foot, shape (N+1, 4) [m].
    foot_errors: np.ndarray
    # Whether each foot supports on interval [t_k, t_k+1), shape (N+1, 4) [-].
    in_stance: np.ndarray
    # Every (knot, leg name) whose foot ends farther than the IK tolerance from its target.
    unreachable: list
    # Largest distance between the midpoint of step j's supporting pair (reached contact
    # points) and the plan's foothold p^f_j, over the knots of its stance [m].
    max_foothold_error: float
    # Largest ||p_WC(q) - target|| over the feet in stance [m].
    max_stance_foot_error: float
    # Smallest height of a reached contact point above the terrain beneath it, over all
    # feet and knots [m]; negative when a foot is below the ground.
    min_foot_clearance: float
    # Smallest distance of a joint to its nearer position limit, over all joints and
    # knots [rad]; negative when a limit is violated.
    joint_limit_margin: float
    # Largest violation of a joint position limit, max(0, -joint_limit_margin) [rad].
    joint_limit_violation: float
    # Wall time of the IK over the whole plan [s].
    ik_time_s: float

    @property
    def joint_limits_ok(self) -> bool:
        """True when no joint leaves its limits by more than 1e-6 rad."""
        return self.joint_limit_violation <= 1e-6

    def figures(self) -> dict:
        """The scalar figures, for a summary table or JSON."""
        return {
            "max_foothold_error": self.max_foothold_error,
            "max_stance_foot_error": self.max_stance_foot_error,
            "min_foot_clearance": self.min_foot_clearance,
            "joint_limit_margin": self.joint_limit_margin,
            "joint_limit_violation": self.joint_limit_violation,
            "joint_limits_ok": self.joint_limits_ok,
            "num_unreachable": len(self.unreachable),
            "ik_time_s": self.ik_time_s,
        }


def robot_motion_from_plan(plan: Plan, scenario: Scenario, ik: LegIk | None = None) -> RobotMotion:
    """The quadruped following `plan`: feet from `feet_from_plan` (swing height
    `scenario.simulation.swing_height`, terrain of `scenario.terrain`), joints from
    `LegIk.solve_trajectory` (a new `LegIk` when `ik` is None; a given one is reset to the
    standing posture first; `scenario.robot.model`'s robot), and the figures of
    `RobotMotion`."""
    terrain = TerrainModel(scenario.terrain)
    trajectories = feet_from_plan(
        plan, scenario.robot, scenario.simulation.swing_height, terrain.height
    )
    if ik is None:
        ik = LegIk(description=load_description(scenario.robot.model))
    ik.reset()
    start = time.perf_counter()
    q, errors, unreachable = ik.solve_trajectory(trajectories)
    ik_time = time.perf_counter() - start

    feet = np.array([ik.foot_positions(q_k) for q_k in q])
    clearance = feet[..., 2] - np.asarray(terrain.height(feet[..., 0], feet[..., 1]))
    stance = trajectories.in_stance
    max_stance_error = float(errors[stance].max()) if stance.any() else 0.0

    foothold_error = 0.0
    step_of_sample = np.asarray(plan.step_of_sample, dtype=int)
    for j, p_f in enumerate(np.asarray(plan.footholds, dtype=float)):
        samples = np.flatnonzero(step_of_sample == j)
        if len(samples) == 0:
            continue
        front, hind, _ = step_layout(plan.supports[j], j % 2, scenario.robot)
        # The knots that open the step's stance intervals (at its closing knot a leg that
        # the next pair shares, at a trot/pace change, already stands at its next place).
        knots = samples
        midpoint = 0.5 * (feet[knots, front] + feet[knots, hind])
        foothold_error = max(foothold_error, float(np.linalg.norm(midpoint - p_f, axis=1).max()))

    plant = ik.plant
    joints = ik.joint_position_indices.ravel()
    lower = plant.GetPositionLowerLimits()[joints]
    upper = plant.GetPositionUpperLimits()[joints]
    margin = float(np.minimum(q[:, joints] - lower, upper - q[:, joints]).min())

    return RobotMotion(
        times=np.asarray(trajectories.times, dtype=float),
        q=q,
        feet_targets=trajectories.feet,
        feet=feet,
        foot_errors=errors,
        in_stance=stance,
        unreachable=list(unreachable),
        max_foothold_error=foothold_error,
        max_stance_foot_error=max_stance_error,
        min_foot_clearance=float(clearance.min()),
        joint_limit_margin=margin,
        joint_limit_violation=max(0.0, -margin),
        ik_time_s=ik_time,
    )


# ----------------------------------------------------------------------------------
# Meshcat replay.


class RobotReplay:
    """A kinematic Diagram of the quadruped drawn on `meshcat` under `prefix`.

    The Diagram (MultibodyPlant with time_step 0, used only for kinematics; SceneGraph;
    MeshcatVisualizer) is built once, in the constructor. The visualizer's publish period
    is 1 / `frames_per_second`, which is also the frame rate of its recordings [1/s].
    `description`: the robot (default the built-in model), drawn with its visual meshes.
    """

    def __init__(
        self,
        meshcat: Meshcat,
        *,
        frames_per_second: float = 20.0,
        prefix: str = ROBOT_MODEL_PREFIX,
        description: RobotDescription | None = None,
    ):
        if frames_per_second <= 0:
            raise ValueError(f"frames_per_second must be positive, got {frames_per_second}")
        self._meshcat = meshcat
        self._fps = float(frames_per_second)
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
        add_quadruped(plant, description=description)
        plant.Finalize()
        params = MeshcatVisualizerParams()
        params.prefix = prefix
        params.publish_period = 1.0 / self._fps
        self._visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
        self._plant = plant
        self._diagram = builder.Build()
        self._context = self._diagram.CreateDefaultContext()
        self._plant_context = plant.GetMyMutableContextFromRoot(self._context)

    @property
    def plant(self) -> MultibodyPlant:
        return self._plant

    @property
    def frames_per_second(self) -> float:
        return self._fps

    @property
    def visualizer(self) -> MeshcatVisualizer:
        return self._visualizer

    def show(self, q: np.ndarray, t: float = 0.0) -> None:
        """Draws the robot at positions `q` now (not recorded)."""
        self._plant.SetPositions(self._plant_context, np.asarray(q, dtype=float))
        self._context.SetTime(float(t))
        self._diagram.ForcedPublish(self._context)

    def record(self, times, q_traj, *, publish: bool = True) -> MeshcatAnimation:
        """Records the robot at positions `q_traj[k]` (nq,) at time `times[k]` [s] into
        Meshcat's animation and returns that animation.

        The robot is first drawn at `q_traj[0]` (the scene's pose outside the animation);
        then, between the visualizer's StartRecording(set_transforms_while_recording=False)
        and StopRecording, each sample is published with `ForcedPublish` at the middle of
        its frame, (round(t fps) + 1/2) / fps, so that Meshcat's frame = floor(time · fps)
        is round(t fps) whatever the rounding of t. `publish`: hand the animation to
        Meshcat (PublishRecording); pass False to add more key frames to the returned
        animation first and call `visualizer.PublishRecording()` yourself.
        """
        times = np.asarray(times, dtype=float)
        q_traj = np.asarray(q_traj, dtype=float)
        if len(times) != len(q_traj) or len(times) == 0:
            raise ValueError(f"{len(times)} times for {len(q_traj)} configurations")
        if times.min() < 0:
            raise ValueError("recording times must be >= 0")
        self.show(q_traj[0], float(times[0]))
        self._visualizer.StartRecording(set_transforms_while_recording=False)
        try:
            for t, q in zip(times, q_traj, strict=True):
                frame = int(round(t * self._fps))
                self.show(q, (frame + 0.5) / self._fps)
        finally:
            self._visualizer.StopRecording()
        if publish:
            self._visualizer.PublishRecording()
        return self._visualizer.get_mutable_recording()


__all__ = ["RobotMotion", "RobotReplay", "robot_motion_from_plan"]
