"""A plan's full replay: environment, plan, point mass and quadruped in one Meshcat
animation, and the files apps/plan.py writes (PNG figure, self-contained HTML replay).

`show_plan` draws on the caller's `meshcat`. `write_plan_outputs` does the same on the
given `meshcat`, or, only as a fallback when it is None, on a private `Meshcat()` it makes
and drops (that opens a local server for the duration of the call: pass a Meshcat to
avoid it).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat

from drake_locomotion.planning.plan import Plan
from drake_locomotion.scenario import Scenario
from drake_locomotion.visualization.figures import plot_plan
from drake_locomotion.visualization.meshcat_draw import (
    animate_point_mass,
    draw_environment,
    draw_plan,
    write_static_html,
)
from drake_locomotion.visualization.robot_replay import (
    ROBOT_PREFIX,
    RobotReplay,
    robot_motion_from_plan,
)

# Prefix of the point-mass animation (CoM sphere and virtual legs).
POINT_MASS_PREFIX = "robot"
# Radius of the CoM sphere [m]: with the robot it pokes out of the 0.15 m thick torso.
COM_RADIUS_WITH_ROBOT = 0.09
# Direction from the view target to the camera: behind the robot (-x), on its right (-y),
# above [-].
CAMERA_DIRECTION = np.array([-0.45, -1.0, 0.55])
# Height of the camera's target above the lowest foothold [m].
CAMERA_TARGET_HEIGHT = 0.25


def set_camera(meshcat: Meshcat, plan: Plan) -> None:
    """Points Meshcat's camera at the middle of the CoM path from behind, right and above
    (CAMERA_DIRECTION), far enough that the robot at both ends of the path is in view in
    Meshcat's default perspective camera (vertical field of view 75°) at 1280 x 800."""
    c = np.asarray(plan.com_position, dtype=float)
    lo, hi = c.min(axis=0), c.max(axis=0)
    target = 0.5 * (lo + hi)
    ground = (
        np.asarray(plan.footholds, dtype=float)[:, 2].min() if len(plan.footholds) else lo[2] - 0.54
    )
    target[2] = ground + CAMERA_TARGET_HEIGHT
    span = float(np.linalg.norm(hi[:2] - lo[:2]))
    distance = max(1.8, 0.75 * span + 1.3)
    direction = CAMERA_DIRECTION / np.linalg.norm(CAMERA_DIRECTION)
    meshcat.SetCameraPose(target + distance * direction, target)


def show_plan(meshcat: Meshcat, plan: Plan, scenario: Scenario, with_robot: bool = True) -> dict:
    """Draws the environment and the plan on `meshcat`, animates the point mass (CoM
    sphere and virtual legs, under "robot") and, with `with_robot`, the quadruped (under
    "robot_model") in the same animation, one frame per knot; points the camera at the
    path. Returns the robot motion's figures (`RobotMotion.figures()`: max_foothold_error,
    max_stance_foot_error, min_foot_clearance [m], joint_limit_margin,
    joint_limit_violation [rad], joint_limits_ok, num_unreachable, ik_time_s [s]), or {}
    without the robot."""
    draw_environment(meshcat, scenario)
    draw_plan(meshcat, plan)
    set_camera(meshcat, plan)
    if not with_robot:
        meshcat.Delete(ROBOT_PREFIX)
        animate_point_mass(meshcat, plan, prefix=POINT_MASS_PREFIX, com_radius=0.05)
        return {}
    motion = robot_motion_from_plan(plan, scenario)
    replay = RobotReplay(meshcat, frames_per_second=1.0 / plan.dt)
    # Meshcat holds one animation: the point mass's frames join the robot's recording.
    anim = replay.record(motion.times, motion.q, publish=False)
    animate_point_mass(meshcat, plan, prefix=POINT_MASS_PREFIX, com_radius=COM_RADIUS_WITH_ROBOT, animation=anim)
    replay.visualizer.PublishRecording()
    return motion.figures()


@dataclass(frozen=True)
class PlanOutputs(Mapping):
    """What `write_plan_outputs` wrote. As a Mapping it holds only the files,
    {"figure": plan.png, "replay": replay.html}, so `written.update(outputs)` collects
    paths; the robot motion's figures are the attribute `robot` (see `show_plan`)."""

    # The plan figure (plot_plan) [PNG].
    figure: Path
    # The self-contained Meshcat replay [HTML].
    replay: Path
    # The robot motion's figures (show_plan's return value).
    robot: dict = field(default_factory=dict)

    def __getitem__(self, key: str) -> Path:
        if key not in ("figure", "replay"):
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(("figure", "replay"))

    def __len__(self) -> int:
        return 2


def write_plan_outputs(
    plan: Plan, scenario: Scenario, out_dir: str | Path, meshcat: Meshcat | None = None
) -> PlanOutputs:
    """Writes `out_dir`/plan.png (plot_plan) and `out_dir`/replay.html (show_plan with
    the robot, then the scene's StaticHtml) and returns them with the robot's figures.

    `meshcat` is drawn on (its scene and animation are replaced under show_plan's
    prefixes). None is a fallback only: a private `Meshcat()` is made for the call,
    which opens a local server; callers should pass their own."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    figure = plot_plan(plan, scenario, out_dir / "plan.png")
    if meshcat is None:
        meshcat = Meshcat()
    robot = show_plan(meshcat, plan, scenario, with_robot=True)
    replay = write_static_html(meshcat, out_dir / "replay.html")
    return PlanOutputs(figure=figure, replay=replay, robot=robot)


__all__ = ["PlanOutputs", "set_camera", "show_plan", "write_plan_outputs"]
