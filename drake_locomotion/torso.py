"""The body envelope in obstacle avoidance (beyond the paper, which keeps only the CoM
point and the footholds clear, Eq. 16-17): its size read from the robot model, and the
rows and checks that keep it clear of the cylinders.

The envelope is the smallest box, in the torso frame, that holds the torso link's box
and the four hip links (which stick out of the torso box sideways, 0.05 m in the
built-in model): half-extents (a, b, h) along the body's forward, lateral and vertical
axes, its centre at the offset o from the CoM c in the body frame, yawed to the heading
ψ and kept level (as the IK poses it). It is kept r_obs + m from a cylinder's axis, m
the envelope's own margin (`obstacle_avoidance.torso_margin`), else the cylinder's
security radius r_sec. The legs below the hips are not in it: the footholds (Eq. 17)
and the security radius keep them off a vertical post, and a horizontal bar is above
them. Cut by a cylinder's cross-section plane:

- horizontal cylinder (axis along y, plane x-z): the box's shadow is the rectangle of
  centre (c_x + (R(ψ) o)_x, c_z + o_z) and half-extents (a |cos ψ| + b |sin ψ|, h);
- vertical cylinder (axis along z, plane x-y): the rectangle of centre c_xy + R(ψ) o_xy
  and half-extents (a, b), turned by ψ.

The box clears a cylinder when every point of that rectangle is at least R = r_obs + m
from the axis. The program holds this at sample points q_i = c + d_i of the rectangle
(d_i constant per knot, since ψ is), each one Eq. (16)'s own quadratic row about the
shifted centre P - d_i, with the radius raised to R' = sqrt(R² + (s/2)²) for the spacing
s between neighbouring points: two points at least R' from P keep the whole segment
between them at least R from P, so the sampled rows imply the exact clearance on the
rectangle's boundary. Interior points are added only when the cylinder's clearance disk
is small enough to fit inside the rectangle (R <= m, the short half-extent); otherwise
a clear boundary means a clear rectangle. For m / 2 < R <= m the points of the long
axis' centre line are enough: an axis inside the rectangle is then within
sqrt((m/2)² + (s/2)²) < R' of a point of the centre line or of a long side
(obstacle_dead_ahead, R = m = 0.2 m: 31 points instead of the grid's 45); for
R <= m / 2, the whole grid.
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
# The links fixed to the torso's shape in the body envelope: the hips, which stick out
# of the torso box sideways and turn only about their own axis (hip_aa about x, the
# cylinder's axis), so that their shape in the torso frame does not depend on the joint.
HIP_SUFFIX = "_hip"


@dataclass(frozen=True)
class TorsoBox:
    """The body envelope of the robot model (the torso box grown to hold the hips) and
    how finely the program samples it, and how far it is kept from the cylinders."""

    # Half-extents (a, b, h) along the body's forward, lateral and vertical axes [m].
    half_extents: tuple[float, float, float]
    # Centre of the box from the CoM, in the body frame (x forward, z up) [m].
    offset: tuple[float, float, float]
    # Largest distance between neighbouring sample points of the box's cross-section
    # (the rows' radius grows by the sagitta this leaves, see the module docstring) [m].
    sample_spacing: float = 0.1
    # Margin from each cylinder's surface r_obs the box keeps [m]; None: the cylinder's
    # security radius r_sec (the CoM point's margin, Eq. 16).
    margin: float | None = None
    # Kept this much farther from a vertical cylinder on top of that (the long-term
    # plan's: obstacle_avoidance.torso_plan_margin) [m].
    post_margin: float = 0.0
    # The MPC's tube round a vertical cylinder: the rows of the knot at prediction time
    # t (from the horizon's first knot) keep the box min(tube_rate t, tube_max) farther
    # than `torso_radius` (obstacle_avoidance.torso_tube_rate, torso_tube_max) [m/s], [m].
    tube_rate: float = 0.0
    tube_max: float = 0.0


def has_tube(torso: TorsoBox | None) -> bool:
    """Whether the box keeps the MPC's tube (both its rate and its cap positive)."""
    return torso is not None and torso.tube_rate > 0.0 and torso.tube_max > 0.0


def tube_margins(torso: TorsoBox, obstacle: Obstacle, times) -> np.ndarray:
    """The tube's extra margin at the knots of `times` (knot 1 first, [s]): from 0 at
    the first, growing at `tube_rate` up to `tube_max`; zeros for a horizontal
    cylinder [m]. A robot that drifts from the prediction by less than tube_rate times
    a period meets, one period later, rows no tighter than those it was planned
    against: the prediction's knot at t becomes the next horizon's knot at t - dt."""
    t = np.asarray(times, dtype=float)
    if t.size == 0 or obstacle.kind != "vertical" or not has_tube(torso):
        return np.zeros(t.shape)
    return np.minimum(float(torso.tube_rate) * (t - t.flat[0]), float(torso.tube_max))


def torso_radius(torso: TorsoBox, obstacle: Obstacle) -> float:
    """The radius about the cylinder's axis the box stays out of: r_obs + the box's
    margin (r_sec when it has none), + `post_margin` for a vertical cylinder [m]."""
    extra = float(torso.post_margin) if obstacle.kind == "vertical" else 0.0
    if torso.margin is None:
        return clearance_radius(obstacle) + extra
    return obstacle.radius + float(torso.margin) + extra


def _rpy_matrix(rpy) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))  # fmt: skip
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _floats(element, name: str, default: str) -> np.ndarray:
    text = default if element is None else element.get(name, default)
    return np.array([float(v) for v in text.split()])


def _aabb(link, at: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(lower, upper) corners of the axis-aligned box holding a link's collision (else
    visual) box, cylinder or sphere, its link frame at `at` in the torso frame."""
    element = link.find("collision")
    if element is None or element.find("geometry/box") is None:
        element = link.find("visual")
    if element is None:
        return None
    origin = element.find("origin")
    centre = at + _floats(origin, "xyz", "0 0 0")
    R = _rpy_matrix(_floats(origin, "rpy", "0 0 0"))
    geometry = element.find("geometry")
    if geometry.find("box") is not None:
        half = 0.5 * _floats(geometry.find("box"), "size", "0 0 0")
        extent = np.abs(R) @ half
    elif geometry.find("cylinder") is not None:
        cyl = geometry.find("cylinder")
        r, length = float(cyl.get("radius")), float(cyl.get("length"))
        u = np.abs(R[:, 2])
        extent = 0.5 * length * u + r * np.sqrt(np.maximum(1.0 - u * u, 0.0))
    elif geometry.find("sphere") is not None:
        extent = np.full(3, float(geometry.find("sphere").get("radius")))
    else:
        return None
    return centre - extent, centre + extent


@lru_cache(maxsize=4)
def _read_torso(model_file: str) -> tuple[tuple, tuple]:
    """(half-extents, centre) in the torso frame of the box that holds the torso link's
    shape and those of the hip links at their joints' origins."""
    root = ET.parse(model_file).getroot()
    links = {link.get("name"): link for link in root.findall("link")}
    if TORSO_LINK not in links:
        raise ValueError(f"{model_file}: no link named {TORSO_LINK!r}")
    boxes = [_aabb(links[TORSO_LINK], np.zeros(3))]
    for joint in root.findall("joint"):
        child = joint.find("child").get("link")
        if joint.find("parent").get("link") == TORSO_LINK and child.endswith(HIP_SUFFIX):
            boxes.append(_aabb(links[child], _floats(joint.find("origin"), "xyz", "0 0 0")))
    boxes = [b for b in boxes if b is not None]
    lower = np.min([b[0] for b in boxes], axis=0)
    upper = np.max([b[1] for b in boxes], axis=0)
    half = tuple(float(v) for v in np.round(0.5 * (upper - lower), 12))
    centre = tuple(float(v) for v in np.round(0.5 * (upper + lower), 12))
    return half, centre


def torso_box_from_model(
    sample_spacing: float = 0.1, model_file: Path = MODEL_FILE, margin: float | None = None
) -> TorsoBox:
    """The body envelope of the robot model: the box that holds the torso's collision
    box (else its visual box) and the hips (the links `HIP_SUFFIX`), in the torso frame,
    which the plan places at the CoM (`quadruped.py`: the torso at c)."""
    size, xyz = _read_torso(str(model_file))
    return TorsoBox(
        half_extents=size, offset=xyz, sample_spacing=float(sample_spacing), margin=margin
    )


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
    R = torso_radius(torso, obstacle)
    s_max = float(torso.sample_spacing)
    nx = max(2, math.ceil(2 * half[0] / s_max) + 1)
    ny = max(2, math.ceil(2 * half[1] / s_max) + 1)
    gx, gy = _grid(nx, half[0]), _grid(ny, half[1])
    spacing = max(2 * half[0] / (nx - 1), 2 * half[1] / (ny - 1))
    # Interior points: none when the clearance disk cannot fit inside (R > the short
    # half-extent m); the long axis' centre line when R > m / 2; else the whole grid.
    short = min(half)
    interior = R <= 0.5 * short
    points = [
        (x, y)
        for i, x in enumerate(gx)
        for j, y in enumerate(gy)
        if interior or i in (0, nx - 1) or j in (0, ny - 1)
    ]
    if 0.5 * short < R <= short:
        line = [(x, 0.0) for x in gx[1:-1]] if half[0] >= half[1] else [(0.0, y) for y in gy[1:-1]]
        points += [q for q in line if q not in points]
    local = np.array(points, dtype=float)
    c, s = math.cos(angle), math.sin(angle)
    rotated = local @ np.array([[c, s], [-s, c]])
    return SamplePoints(centre + rotated, math.sqrt(R * R + 0.25 * spacing * spacing))


def box_clearance(torso: TorsoBox, obstacle: Obstacle, com: np.ndarray, headings) -> np.ndarray:
    """Per CoM position (K, 3) with its heading (K,): the exact distance from the
    cylinder's axis to the box's cross-section rectangle, minus `torso_radius` [m];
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
    return out - torso_radius(torso, obstacle)


def duck_below(torso: TorsoBox, obstacle: Obstacle, com: np.ndarray, heading: float, margin=0.02):
    """The highest CoM height at which the box passes under a horizontal cylinder with
    `margin` to spare, the CoM's x as in `com` [m]; None for a vertical cylinder or when
    the box's x-range misses the clearance disk (for initial guesses)."""
    if obstacle.kind == "vertical":
        return None
    centre, half, _ = cross_section(torso, obstacle, heading)
    R = torso_radius(torso, obstacle) + margin
    Px, Pz = obstacle.center
    x = float(com[0]) + centre[0]
    dx = max(abs(Px - x) - half[0], 0.0)
    if dx >= R:
        return None
    return Pz - math.sqrt(R * R - dx * dx) - half[1] - centre[1]


def row_clearance(torso: TorsoBox, obstacle: Obstacle, com: np.ndarray, heading: float) -> float:
    """How far the CoM position `com` (x, y[, z]) at heading ψ [rad] meets the
    program's own rows of the box round `obstacle` (`obstacle_rows.add_torso_clearance_eq16`,
    no tube): the smallest distance of a sample point c + d_i from the cylinder's axis
    minus the rows' radius R' [m]; >= 0 where every row holds, and then the whole box
    is clear (`box_clearance` >= 0, the module docstring)."""
    offsets, radius = sample_offsets(torso, obstacle, heading)
    axes = [0, 1] if obstacle.kind == "vertical" else [0, 2]
    point = np.asarray(com, dtype=float)[axes]
    P = np.asarray(obstacle.center, dtype=float)
    return float(np.min(np.linalg.norm(P - offsets - point, axis=1)) - radius)
