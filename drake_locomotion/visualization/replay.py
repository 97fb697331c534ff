"""A plan's full replay: environment, plan, point mass and quadruped in one Meshcat
animation, and the files apps/plan.py writes (PNG figure, self-contained HTML replay).

Both draw on the caller's `meshcat`; nothing here starts a Meshcat server.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.geometry import Meshcat

from drake_locomotion.planning.plan import Plan
from drake_locomotion.robots.description import load_description
from drake_locomotion.scenario import Scenario
from drake_locomotion.visualization.figures import plot_plan
from drake_locomotion.visualization.live import ROBOT_MODEL_PREFIX
from drake_locomotion.visualization.meshcat_draw import (
    animate_point_mass,
    draw_environment,
    draw_plan,
    set_camera,
    write_static_html,
)
from drake_locomotion.visualization.robot_replay import RobotReplay, robot_motion_from_plan

# Prefix of the point-mass animation (CoM sphere and virtual legs).
POINT_MASS_PREFIX = "robot"
# Radius of the CoM sphere [m]: with the robot it pokes out of the 0.15 m thick torso.
COM_RADIUS_WITH_ROBOT = 0.09
# The same radius as a fraction of the nominal CoM height (0.09 m of the built-in
# model's 0.54 m), for robots of other sizes [-].
COM_RADIUS_RATIO = COM_RADIUS_WITH_ROBOT / 0.54


def show_plan(meshcat: Meshcat, plan: Plan, scenario: Scenario, with_robot: bool = True) -> dict:
    """Draws the environment and the plan on `meshcat`, animates the point mass (CoM
    sphere and virtual legs, under "robot") and, with `with_robot`, the quadruped (under
    `ROBOT_MODEL_PREFIX`) in the same animation, one frame per knot; points the camera at the
    path. Returns the robot motion's figures (`RobotMotion.figures()`: max_foothold_error,
    max_stance_foot_error, min_foot_clearance [m], joint_limit_margin,
    joint_limit_violation [rad], joint_limits_ok, num_unreachable, ik_time_s [s]), or {}
    without the robot."""
    draw_environment(meshcat, scenario)
    draw_plan(meshcat, plan)
    set_camera(meshcat, plan)
    if not with_robot:
        meshcat.Delete(ROBOT_MODEL_PREFIX)
        animate_point_mass(meshcat, plan, prefix=POINT_MASS_PREFIX, com_radius=0.05)
        return {}
    motion = robot_motion_from_plan(plan, scenario)
    replay = RobotReplay(
        meshcat,
        frames_per_second=1.0 / plan.dt,
        description=load_description(scenario.robot.model),
    )
    # Meshcat holds one animation: the point mass's frames join the robot's recording.
    anim = replay.record(motion.times, motion.q, publish=False)
    animate_point_mass(
        meshcat,
        plan,
        prefix=POINT_MASS_PREFIX,
        com_radius=COM_RADIUS_RATIO * scenario.robot.nominal_com_height,
        animation=anim,
    )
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
    plan: Plan, scenario: Scenario, out_dir: str | Path, meshcat: Meshcat
) -> PlanOutputs:
    """Writes `out_dir`/plan.png (plot_plan) and `out_dir`/replay.html (show_plan with
    the robot, then the scene's StaticHtml) and returns them with the robot's figures.

    `meshcat` (the caller's) is drawn on: its scene and animation are replaced under
    show_plan's prefixes."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    figure = plot_plan(plan, scenario, out_dir / "plan.png")
    robot = show_plan(meshcat, plan, scenario, with_robot=True)
    replay = write_static_html(meshcat, out_dir / "replay.html")
    return PlanOutputs(figure=figure, replay=replay, robot=robot)


__all__ = ["PlanOutputs", "show_plan", "write_plan_outputs"]
