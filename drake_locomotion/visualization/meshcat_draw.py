"""Meshcat scenes of the environment, of a plan and of the animated point mass.

Every function takes a `pydrake.geometry.Meshcat` that the caller made; none starts one.
Paths are relative (Meshcat puts them under "/drake/"); each function draws under its
own `prefix`, so that calling it again replaces what it drew.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Cylinder, Meshcat, MeshcatAnimation, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.perception import PointCloud

from drake_locomotion.obstacles import clearance_radius
from drake_locomotion.planning.plan import Plan
from drake_locomotion.scenario import Obstacle, Scenario
from drake_locomotion.terrain import TerrainModel

# Colours of the paper's figures (Fig. 7): orange translucent ground, red CoM, blue
# legs, green footholds, magenta CoP; obstacles grey, unknown ones orange.
TERRAIN_RGBA = Rgba(0.95, 0.7, 0.4, 0.6)
OBSTACLE_RGBA = Rgba(0.5, 0.5, 0.5, 1.0)
UNKNOWN_OBSTACLE_RGBA = Rgba(1.0, 0.5, 0.0, 1.0)
COM_RGBA = Rgba(0.9, 0.0, 0.0, 1.0)
LEG_RGBA = Rgba(0.1, 0.3, 0.9, 1.0)
FOOTHOLD_RGBA = Rgba(0.1, 0.8, 0.1, 1.0)
COP_RGBA = Rgba(0.9, 0.0, 0.9, 1.0)
# Security-radius cylinders are drawn with this opacity [-].
SECURITY_ALPHA = 0.2
# Thickness of the terrain boxes [m].
TERRAIN_THICKNESS = 0.02
# Height of a vertical cylinder [m].
VERTICAL_CYLINDER_HEIGHT = 1.0

Extent = tuple[float, float, float, float]


# ----------------------------------------------------------------------------------
# Environment.


def default_extent(scenario: Scenario, margin: float = 1.0) -> Extent:
    """(x_min, x_max, y_min, y_max) [m] around start, target, obstacles and height map."""
    xs = [scenario.task.start[0], scenario.task.target[0]]
    ys = [scenario.task.start[1], scenario.task.target[1]]
    for ob in scenario.obstacles:
        xs.append(ob.center[0])
        if ob.kind == "vertical":
            ys.append(ob.center[1])
    t = scenario.terrain
    if t.kind == "height_map" and t.map_heights:
        xs += [t.map_origin[0], t.map_origin[0] + (len(t.map_heights) - 1) * t.map_spacing]
        ys += [t.map_origin[1], t.map_origin[1] + (len(t.map_heights[0]) - 1) * t.map_spacing]
    return (min(xs) - margin, max(xs) + margin, min(ys) - margin, max(ys) + margin)


def draw_environment(
    meshcat: Meshcat, scenario: Scenario, extent: Extent | None = None, prefix: str = "environment"
) -> None:
    """Draws the terrain over `extent` (x_min, x_max, y_min, y_max) [m] under
    `prefix`/terrain and every obstacle under `prefix`/obstacles/<i>: a vertical
    cylinder 1 m tall, a horizontal cylinder (axis along y) across the extent, each with
    a translucent cylinder of radius + security radius; grey when known to the planner,
    orange when not."""
    extent = extent or default_extent(scenario)
    meshcat.Delete(prefix)
    terrain = TerrainModel(scenario.terrain)
    draw_terrain(meshcat, terrain, extent, f"{prefix}/terrain")
    for i, ob in enumerate(scenario.obstacles):
        draw_obstacle(meshcat, ob, terrain, extent, f"{prefix}/obstacles/{i}")


def draw_terrain(meshcat: Meshcat, model: TerrainModel, extent: Extent, path: str) -> None:
    """Flat: one box; slope: one tilted box; step: two boxes; height map: a triangle
    mesh sampled from `TerrainModel.height`. The top surface is f_terr."""
    x0, x1, y0, y1 = extent
    terrain = model.config
    t = TERRAIN_THICKNESS
    if terrain.kind == "flat":
        _set_box(meshcat, f"{path}/ground", (x0, x1, y0, y1), terrain.height - t, terrain.height)
    elif terrain.kind == "slope":
        _draw_slope(meshcat, model, extent, f"{path}/ground")
    elif terrain.kind == "step":
        xs = min(max(terrain.step_x, x0), x1)
        top = terrain.height + terrain.step_height
        _set_box(meshcat, f"{path}/low", (x0, xs, y0, y1), terrain.height - t, terrain.height)
        _set_box(meshcat, f"{path}/high", (xs, x1, y0, y1), terrain.height - t, top)
    else:
        _draw_height_map(meshcat, model, extent, f"{path}/ground")


def _set_box(meshcat: Meshcat, path: str, xy: Extent, z_bottom: float, z_top: float) -> None:
    x0, x1, y0, y1 = xy
    size = (max(x1 - x0, 1e-3), max(y1 - y0, 1e-3), max(z_top - z_bottom, 1e-3))
    meshcat.SetObject(path, Box(*size), TERRAIN_RGBA)
    center = [0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z_bottom + z_top)]
    meshcat.SetTransform(path, RigidTransform(center))


def slope_box(model: TerrainModel, extent: Extent) -> tuple[Box, RigidTransform]:
    """The tilted box whose top face is the plane z = f_terr over `extent`, and its pose
    X_WB: B's x axis points uphill (slope_direction_deg), its z axis along the normal."""
    x0, x1, y0, y1 = extent
    terrain = model.config
    theta = math.radians(terrain.slope_angle_deg)
    psi = math.radians(terrain.slope_direction_deg)
    R_WB = RotationMatrix.MakeZRotation(psi).multiply(RotationMatrix.MakeYRotation(-theta))
    # The extent's bounding box in the heading frame of the slope, stretched uphill.
    lx, ly = x1 - x0, y1 - y0
    along = (abs(lx * math.cos(psi)) + abs(ly * math.sin(psi))) / max(math.cos(theta), 1e-3)
    across = abs(lx * math.sin(psi)) + abs(ly * math.cos(psi))
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    p_top = np.array([cx, cy, float(model.height(cx, cy))])
    p_WB = p_top - 0.5 * TERRAIN_THICKNESS * R_WB.matrix()[:, 2]
    return Box(along, across, TERRAIN_THICKNESS), RigidTransform(R_WB, p_WB)


def _draw_slope(meshcat: Meshcat, model: TerrainModel, extent: Extent, path: str) -> None:
    box, X_WB = slope_box(model, extent)
    meshcat.SetObject(path, box, TERRAIN_RGBA)
    meshcat.SetTransform(path, X_WB)


def _draw_height_map(meshcat: Meshcat, model: TerrainModel, extent: Extent, path: str) -> None:
    """The height map as a triangle mesh on a grid of half the map spacing (<= 5 cm)."""
    x0, x1, y0, y1 = extent
    h = min(0.5 * model.config.map_spacing, 0.05)
    xs = np.linspace(x0, x1, max(int(round((x1 - x0) / h)) + 1, 2))
    ys = np.linspace(y0, y1, max(int(round((y1 - y0) / h)) + 1, 2))
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    Z = np.asarray(model.height(X, Y), dtype=float)
    vertices = np.stack([X.ravel(), Y.ravel(), Z.ravel()])
    nx, ny = X.shape
    idx = np.arange(nx * ny).reshape(nx, ny)
    a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    faces = np.concatenate(
        [np.stack([a, b, c]).reshape(3, -1), np.stack([a, c, d]).reshape(3, -1)], axis=1
    ).astype(np.int32)
    meshcat.SetTriangleMesh(path, vertices, faces, TERRAIN_RGBA)


def draw_obstacle(
    meshcat: Meshcat, obstacle: Obstacle, terrain: TerrainModel, extent: Extent, path: str
) -> None:
    """One cylinder at `path`/body and its security radius at `path`/security.

    Vertical: axis z through center (x, y), standing 1 m tall on the terrain.
    Horizontal: axis y through center (x, z), spanning the extent's y range."""
    rgba = OBSTACLE_RGBA if obstacle.known_to_planner else UNKNOWN_OBSTACLE_RGBA
    halo = Rgba(rgba.r(), rgba.g(), rgba.b(), SECURITY_ALPHA)
    cx, cq = obstacle.center
    if obstacle.kind == "vertical":
        length = VERTICAL_CYLINDER_HEIGHT
        X = RigidTransform([cx, cq, float(terrain.height(cx, cq)) + 0.5 * length])
    else:
        _, _, y0, y1 = extent
        length = y1 - y0
        X = RigidTransform(RotationMatrix.MakeXRotation(0.5 * math.pi), [cx, 0.5 * (y0 + y1), cq])
    meshcat.SetObject(f"{path}/body", Cylinder(obstacle.radius, length), rgba)
    meshcat.SetObject(f"{path}/security", Cylinder(clearance_radius(obstacle), length), halo)
    meshcat.SetTransform(path, X)


# ----------------------------------------------------------------------------------
# Plan.


def _dense_path(plan: Plan, per_interval: int = 8) -> np.ndarray:
    """The exact piecewise-quadratic CoM path, shape (per_interval N + 1, 3) [m]."""
    tau = plan.fractions_of_samples(per_interval)
    c, v = plan.com_position[:-1, None, :], plan.com_velocity[:-1, None, :]
    a = plan.com_acceleration[:, None, :]
    return np.vstack([(c + v * tau + 0.5 * a * tau**2).reshape(-1, 3), plan.com_position[-1:]])


def draw_plan(
    meshcat: Meshcat,
    plan: Plan,
    prefix: str = "plan",
    color: Rgba = COM_RGBA,
    sphere_radius: float = 0.015,
) -> None:
    """Draws under `prefix`: the CoM path (`com_path`, a line in `color`) with its knots
    (`com_samples`, points), virtual legs from foothold to CoM at each stance interval
    (`legs`, blue segments), footholds (`footholds/<j>`, green spheres) and CoP
    (`cop/<k>`, small magenta spheres)."""
    meshcat.Delete(prefix)
    meshcat.SetLine(f"{prefix}/com_path", np.asfortranarray(_dense_path(plan).T), 3.0, color)
    cloud = PointCloud(len(plan.com_position))
    cloud.mutable_xyzs()[:] = plan.com_position.T
    meshcat.SetObject(f"{prefix}/com_samples", cloud, 0.02, color)
    stance = plan.stance
    if stance.any():
        feet = plan.foothold_of_sample()[stance].T
        meshcat.SetLineSegments(
            f"{prefix}/legs",
            np.asfortranarray(feet),
            np.asfortranarray(plan.com_position[:-1][stance].T),
            1.0,
            LEG_RGBA,
        )
    _set_spheres(meshcat, f"{prefix}/footholds", plan.footholds, 1.5 * sphere_radius, FOOTHOLD_RGBA)
    _set_spheres(meshcat, f"{prefix}/cop", plan.cop()[stance], 0.6 * sphere_radius, COP_RGBA)


def _set_spheres(
    meshcat: Meshcat, path: str, points: np.ndarray, radius: float, rgba: Rgba
) -> None:
    for n, p in enumerate(np.asarray(points, dtype=float).reshape(-1, 3)):
        if np.all(np.isfinite(p)):
            meshcat.SetObject(f"{path}/{n}", Sphere(radius), rgba)
            meshcat.SetTransform(f"{path}/{n}", RigidTransform(p))


# ----------------------------------------------------------------------------------
# Animation.


def _leg_of_frame(plan: Plan, k: int) -> np.ndarray | None:
    """The foothold supporting knot k (that of interval min(k, N-1)), None when aerial."""
    step = int(plan.step_of_sample[min(k, plan.num_samples - 1)])
    return None if step < 0 else plan.footholds[step]


def animate_point_mass(
    meshcat: Meshcat,
    plan: Plan,
    prefix: str = "robot",
    com_radius: float = 0.05,
    animation: MeshcatAnimation | None = None,
) -> MeshcatAnimation:
    """Animates the point mass at one frame per knot (frames at plan.dt): a red sphere
    at the CoM (`prefix`/com) and the current leg from the foothold to the CoM (one line
    per knot at `prefix`/legs/<k>, visible only at its own frame; none when aerial).
    Sets a new animation on `meshcat` and returns it; or, given `animation` (running at
    1 / plan.dt frames per second, e.g. a robot recording), adds the frames to it and
    leaves publishing to the caller."""
    meshcat.Delete(prefix)
    anim = animation if animation is not None else MeshcatAnimation(frames_per_second=1.0 / plan.dt)
    com_path = f"{prefix}/com"
    meshcat.SetObject(com_path, Sphere(com_radius), COM_RGBA)
    meshcat.SetTransform(com_path, RigidTransform(plan.com_position[0]))
    # Knot k's frame: k, or with free timing the frame of its time at 1 / plan.dt.
    frame = (
        np.arange(len(plan.com_position))
        if plan.is_uniform
        else np.round((plan.times - plan.times[0]) / plan.dt).astype(int)
    )
    for k, c in enumerate(plan.com_position):
        anim.SetTransform(int(frame[k]), com_path, RigidTransform(c))
        foot = _leg_of_frame(plan, k)
        if foot is None:
            continue
        leg_path = f"{prefix}/legs/{k}"
        meshcat.SetLine(leg_path, np.asfortranarray(np.stack([foot, c], axis=1)), 3.0, LEG_RGBA)
        meshcat.SetProperty(leg_path, "visible", k == 0)
        if k > 0:
            anim.SetProperty(0, leg_path, "visible", False)
        anim.SetProperty(int(frame[k]), leg_path, "visible", True)
        if k + 1 < len(plan.com_position):
            anim.SetProperty(int(frame[k + 1]), leg_path, "visible", False)
    if animation is None:
        meshcat.SetAnimation(anim)
    return anim


# ----------------------------------------------------------------------------------
# Export.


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


def write_static_html(meshcat: Meshcat, path: str | Path) -> Path:
    """Writes `meshcat.StaticHtml()` (the whole scene and its animation, viewable
    offline) to `path` through a temporary file in the same directory; returns `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    html = meshcat.StaticHtml()
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(html)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
