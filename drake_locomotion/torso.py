"""The torso box in obstacle avoidance (beyond the paper, which keeps only the CoM point
and the footholds clear, Eq. 16-17): its size read from the robot model, and the rows
and checks that keep it clear of the cylinders.

The torso is a box of half-extents (a, b, h) along the body's forward, lateral and
vertical axes, its centre at the offset o from the CoM c in the body frame, yawed to the
heading ψ and kept level (as the IK poses it). Cut by a cylinder's cross-section plane:

- horizontal cylinder (axis along y, plane x-z): the box's shadow is the rectangle of
  centre (c_x + (R(ψ) o)_x, c_z + o_z) and half-extents (a |cos ψ| + b |sin ψ|, h);
- vertical cylinder (axis along z, plane x-y): the rectangle of centre c_xy + R(ψ) o_xy
  and half-extents (a, b), turned by ψ.

The box clears a cylinder when every point of that rectangle is at least r_obs + r_sec
from the axis. The program holds this at sample points q_i = c + d_i of the rectangle
(d_i constant per knot, since ψ is), each one Eq. (16)'s own quadratic row about the
shifted centre P - d_i, with the radius raised to R' = sqrt(R² + (s/2)²) for the spacing
s between neighbouring points: two points at least R' from P keep the whole segment
between them at least R from P, so the sampled rows imply the exact clearance on the
rectangle's boundary. Interior points are added only when the cylinder's clearance disk
is small enough to fit inside the rectangle (R <= a half-extent); otherwise a clear
boundary means a clear rectangle.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

import numpy as np

from drake_locomotion.obstacles import clearance_radius
from drake_locomotion.point_mass import rotate_xy
from drake_locomotion.scenario import Obstacle

# The robot model the torso's size is read from (the URDF `quadruped.py` loads).
MODEL_FILE = Path(__file__).resolve().parent / "models" / "quadruped.urdf"
# Name of the torso link in that model.
TORSO_LINK = "torso"


@dataclass(frozen=True)
class TorsoBox:
    """The torso box of the robot model and how finely the program samples it."""

    # Half-extents (a, b, h) along the body's forward, lateral and vertical axes [m].
    half_extents: tuple[float, float, float]
    # Centre of the box from the CoM, in the body frame (x forward, z up) [m].
    offset: tuple[float, float, float]
    # Largest distance between neighbouring sample points of the box's cross-section
    # (the rows' radius grows by the sagitta this leaves, see the module docstring) [m].
    sample_spacing: float = 0.1


@lru_cache(maxsize=4)
def _read_torso(model_file: str) -> tuple[tuple, tuple]:
    root = ET.parse(model_file).getroot()
    for link in root.findall("link"):
        if link.get("name") != TORSO_LINK:
            continue
        collision = link.find("collision")
        element = collision if collision is not None else link.find("visual")
        box = element.find("geometry/box")
        size = tuple(0.5 * float(v) for v in box.get("size").split())
        origin = element.find("origin")
        xyz = (
            (0.0, 0.0, 0.0)
            if origin is None
            else tuple(float(v) for v in origin.get("xyz").split())
        )
        return size, xyz
    raise ValueError(f"{model_file}: no link named {TORSO_LINK!r}")


def torso_box_from_model(sample_spacing: float = 0.1, model_file: Path = MODEL_FILE) -> TorsoBox:
    """The torso's collision box (else its visual box) in the robot model: half its size
    and its origin in the torso frame, which the plan places at the CoM (`quadruped.py`:
    the torso at c)."""
    size, xyz = _read_torso(str(model_file))
    return TorsoBox(half_extents=size, offset=xyz, sample_spacing=float(sample_spacing))


class Section(NamedTuple):
    """The torso box's rectangle in a cylinder's cross-section plane."""

    # Centre of the rectangle from the CoM's two plane coordinates (2,) [m].
    centre: np.ndarray
    # Half-extents along the rectangle's own axes (2,) [m].
    half_extents: np.ndarray
    # Rotation of the rectangle's axes from the plane's [rad].
    angle: float


def cross_section(torso: TorsoBox, obstacle: Obstacle, heading: float) -> Section:
    """The box's rectangle in the obstacle's cross-section plane at heading ψ [rad]."""
    a, b, h = torso.half_extents
    o = np.asarray(torso.offset, dtype=float)
    o_xy = rotate_xy(heading, o[:2])
    if obstacle.kind == "vertical":
        return Section(o_xy, np.array([a, b]), float(heading))
    c, s = abs(math.cos(heading)), abs(math.sin(heading))
    return Section(np.array([o_xy[0], o[2]]), np.array([a * c + b * s, h]), 0.0)


class SamplePoints(NamedTuple):
    """The points of a Section the program's rows hold clear, and how far."""

    # Offsets d_i of the points from the CoM in the plane (M, 2) [m].
    offsets: np.ndarray
    # The radius R' = sqrt(R² + (s/2)²) the rows hold them from the axis [m].
    radius: float


def _grid(n: int, half: float) -> np.ndarray:
    return np.linspace(-half, half, n) if n > 1 else np.zeros(1)


def sample_offsets(torso: TorsoBox, obstacle: Obstacle, heading: float) -> SamplePoints:
    """The sample points of the box's Section at heading ψ [rad] and the radius the rows
    hold them from the axis (see the module docstring)."""
    centre, half, angle = cross_section(torso, obstacle, heading)
    R = clearance_radius(obstacle)
    s_max = float(torso.sample_spacing)
    nx = max(2, math.ceil(2 * half[0] / s_max) + 1)
    ny = max(2, math.ceil(2 * half[1] / s_max) + 1)
    gx, gy = _grid(nx, half[0]), _grid(ny, half[1])
    spacing = max(2 * half[0] / (nx - 1), 2 * half[1] / (ny - 1))
    interior = R <= min(half)
    points = [
        (x, y)
        for i, x in enumerate(gx)
        for j, y in enumerate(gy)
        if interior or i in (0, nx - 1) or j in (0, ny - 1)
    ]
    local = np.array(points, dtype=float)
    c, s = math.cos(angle), math.sin(angle)
    rotated = local @ np.array([[c, s], [-s, c]])
    return SamplePoints(centre + rotated, math.sqrt(R * R + 0.25 * spacing * spacing))


def box_clearance(torso: TorsoBox, obstacle: Obstacle, com: np.ndarray, headings) -> np.ndarray:
    """Per CoM position (K, 3) with its heading (K,): the exact distance from the
    cylinder's axis to the box's cross-section rectangle, minus r_obs + r_sec [m];
    >= 0 is clear, negative inside (minus the axis' depth in the rectangle)."""
    com = np.atleast_2d(np.asarray(com, dtype=float))
    headings = np.broadcast_to(np.asarray(headings, dtype=float), (len(com),))
    axes = [0, 1] if obstacle.kind == "vertical" else [0, 2]
    P = np.asarray(obstacle.center, dtype=float)
    out = np.empty(len(com))
    for k, (c, psi) in enumerate(zip(com, headings)):
        centre, half, angle = cross_section(torso, obstacle, float(psi))
        rel = P - (c[axes] + centre)
        ca, sa = math.cos(angle), math.sin(angle)
        q = np.abs(np.array([ca * rel[0] + sa * rel[1], -sa * rel[0] + ca * rel[1]]))
        outside = np.maximum(q - half, 0.0)
        depth = min(float(np.max(q - half)), 0.0)
        out[k] = float(np.linalg.norm(outside)) + depth
    return out - clearance_radius(obstacle)


def duck_below(torso: TorsoBox, obstacle: Obstacle, com: np.ndarray, heading: float, margin=0.02):
    """The highest CoM height at which the box passes under a horizontal cylinder with
    `margin` to spare, the CoM's x as in `com` [m]; None for a vertical cylinder or when
    the box's x-range misses the clearance disk (for initial guesses)."""
    if obstacle.kind == "vertical":
        return None
    centre, half, _ = cross_section(torso, obstacle, heading)
    R = clearance_radius(obstacle) + margin
    Px, Pz = obstacle.center
    x = float(com[0]) + centre[0]
    dx = max(abs(Px - x) - half[0], 0.0)
    if dx >= R:
        return None
    return Pz - math.sqrt(R * R - dx * dx) - half[1] - centre[1]
