"""The quadruped: its model, the layout of a step's supporting pair, swing arcs, and
whole-body inverse kinematics (the feet along a plan are `foot_placement`'s).

The robot is any `robots.description.RobotDescription` (`robot.model`: the built-in
model or a real one of example-robot-data); `add_quadruped`, `robot_in_plant` and `LegIk`
(defined in `robots.kinematics`, re-exported here) take one, by default the built-in
model or the robot the plant holds. The built-in model
(drake_locomotion/models/quadruped.urdf, package `drake_locomotion_models`) is a
40 kg robot of the paper's size: hips at (±0.30, ±0.15, 0) in the torso frame B, three
revolute joints per leg (hip ab/adduction about x, hip flexion about y, knee about y, knee
bent backward), 0.30 m upper and lower legs, a foot sphere of radius 0.025 m centred on
the frame `<leg>_foot`.

A point-mass foothold p^f_j is the midpoint of the pair of feet supporting step j. The feet
are placed at p^f_j ± R_z(ψ_j) d, with d the body-frame half offset of the pair:

    diagonal pair 0 (front-right, hind-left):  d = ( L, -W)
    diagonal pair 1 (front-left, hind-right):  d = ( L,  W)
    same-side pair 0 (front-left, hind-left):  d = ( L,  0)
    same-side pair 1 (front-right, hind-right): d = ( L,  0)

(L, W = Robot.hip_half_length, hip_half_width; the front foot takes the + sign.) With the
torso at the CoM c and yawed to ψ_j, each diagonal stance foot then lies at c - r below its
hip (r = c - p^f, the planner's leg vector), so ||r|| is the hip-to-foot distance.

Foot positions here are CONTACT points p_WC (on the ground in stance). The foot frame's
origin, the sphere's centre, is held `contact_offset` (the sphere radius) above p_WC, so a
foot placed on flat ground touches it without penetrating.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from drake_locomotion.gait import DIAGONAL, POINT, SAME_SIDE
from drake_locomotion.point_mass import rotate_xy
from drake_locomotion.robots.description import (
    BUILTIN_PACKAGE,
    BUILTIN_URL,
    LEG_NAMES,
    builtin_leg_geometry,
    builtin_models_dir,
    planar_leg_angles,
)
from drake_locomotion.robots.kinematics import (
    FootTrajectories,
    LegIk,
    RobotInPlant,
    add_quadruped,
    robot_in_plant,
)
from drake_locomotion.scenario import Robot

# Name of the ROS package that holds the built-in robot model.
PACKAGE_NAME = BUILTIN_PACKAGE
# URL of the built-in quadruped model.
MODEL_URL = BUILTIN_URL
# Name of the built-in model's instance (the URDF's robot name).
MODEL_NAME = "quadruped"
# Joints of a built-in leg, in their order along the leg; joint names are f"{leg}_{joint}".
LEG_JOINTS = ("hip_aa", "hip_fe", "knee")
FRONT_LEFT, FRONT_RIGHT, HIND_LEFT, HIND_RIGHT = range(4)


def models_dir() -> Path:
    """The folder holding package.xml and quadruped.urdf: the package data folder
    `drake_locomotion/models`, in a checkout and in an installed package alike."""
    return builtin_models_dir()


# Hip positions p_BH in the torso frame B, shape (4, 3), rows in LEG_NAMES order [m];
# upper and lower leg lengths, foot radius of the built-in model [m].
HIP_OFFSETS, UPPER_LEG_LENGTH, LOWER_LEG_LENGTH, FOOT_RADIUS = builtin_leg_geometry()
HIP_OFFSETS.setflags(write=False)


def standing_joint_angles(hip_height: float) -> tuple[float, float]:
    """(hip_fe, knee) [rad] that put a built-in foot's contact point straight below its
    hip at `hip_height` [m] (hip_aa = 0), on the knee-backward branch (knee < 0)."""
    return planar_leg_angles(hip_height - FOOT_RADIUS, UPPER_LEG_LENGTH, LOWER_LEG_LENGTH)


class StepLayout(NamedTuple):
    """The supporting pair of a step: its front and hind legs (indices into LEG_NAMES)
    and the body-frame half offset d between them (front foot at p^f + R_z(ψ) d, hind
    foot at p^f - R_z(ψ) d) [m]."""

    front: int
    hind: int
    offset: np.ndarray

    def feet_xy(self, foothold_xy, heading: float) -> tuple[np.ndarray, np.ndarray]:
        """(front, hind) foot positions in x-y around the pair's midpoint `foothold_xy`
        at the heading ψ [rad] [m]."""
        d = rotate_xy(heading, self.offset)
        p = np.asarray(foothold_xy, dtype=float)[:2]
        return p + d, p - d


def step_layout(support: str, parity: int, robot: Robot) -> StepLayout:
    """The StepLayout of a step with support kind `support` and pair parity `parity`
    (see the module docstring). A point support (biped) is given the diagonal pairs."""
    L, W = robot.hip_half_length, robot.hip_half_width
    if support == SAME_SIDE:
        legs = (FRONT_LEFT, HIND_LEFT) if parity == 0 else (FRONT_RIGHT, HIND_RIGHT)
        return StepLayout(*legs, np.array([L, 0.0]))
    if support not in (DIAGONAL, POINT):
        raise ValueError(f"unknown support kind '{support}'")
    if parity == 0:
        return StepLayout(FRONT_RIGHT, HIND_LEFT, np.array([L, -W]))
    return StepLayout(FRONT_LEFT, HIND_RIGHT, np.array([L, W]))


def hip_xy(robot: Robot) -> np.ndarray:
    """Body-frame hip positions (x, y) of Robot's parameters, shape (4, 2), rows in
    LEG_NAMES order [m]."""
    L, W = robot.hip_half_length, robot.hip_half_width
    return np.array([[L, W], [L, -W], [-L, W], [-L, -W]])


def _smoothstep(s: float) -> float:
    """Quintic 10s³ - 15s⁴ + 6s⁵: zero velocity and acceleration at both ends."""
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def swing_point(
    p_start: np.ndarray,
    p_end: np.ndarray,
    s: float,
    swing_height: float,
    terrain_height_fn: Callable,
) -> np.ndarray:
    """Swing foot at phase s ∈ [0, 1] from contact point p_start to p_end [m].

    Horizontal: p_start + σ(s) (p_end - p_start), σ the quintic smoothstep. Vertical:
    z = z_0 + (z_top - z_0) sin(π s) for s ≤ 1/2 and z_1 + (z_top - z_1) sin(π s) after,
    z_top = max(z_0, z_1) + swing_height (C¹ at the apex), then lifted to at least
    f_terr(x, y) + swing_height sin(π s) so that the arc clears the terrain beneath it.
    """
    xy = p_start[:2] + _smoothstep(s) * (p_end[:2] - p_start[:2])
    z_top = max(p_start[2], p_end[2]) + swing_height
    z_from = p_start[2] if s <= 0.5 else p_end[2]
    lift = np.sin(np.pi * s)
    z = z_from + (z_top - z_from) * lift
    z = max(z, float(terrain_height_fn(xy[0], xy[1])) + swing_height * lift)
    return np.array([xy[0], xy[1], z])


__all__ = [
    "FOOT_RADIUS",
    "HIP_OFFSETS",
    "LEG_JOINTS",
    "LEG_NAMES",
    "LOWER_LEG_LENGTH",
    "MODEL_NAME",
    "MODEL_URL",
    "PACKAGE_NAME",
    "UPPER_LEG_LENGTH",
    "FootTrajectories",
    "LegIk",
    "RobotInPlant",
    "robot_in_plant",
    "add_quadruped",
    "models_dir",
    "StepLayout",
    "hip_xy",
    "step_layout",
    "standing_joint_angles",
    "swing_point",
]
