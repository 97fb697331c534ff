"""The robot's whole body against the obstacle cylinders under full physics.

The planner keeps the CoM point and the footholds out of each cylinder grown by its
security radius (Eq. 16-17), and with `obstacle_avoidance.torso` the torso box too. What
a user of the multibody run wants to know is whether the robot itself touched the
cylinder: the signed gap from the cylinder's surface (radius r_obs, no security radius)
to every body of the robot, the torso, hips, thighs, shanks and feet, from their
geometry in the plant.

A cylinder's axis is a line (along z for a vertical one, along y for a horizontal one),
taken as infinite, so the gap of a convex shape is the distance in the cross-section
plane from the axis to the shape's shadow, less r_obs:
- a box: the convex polygon of its 8 projected corners (negative inside: the depth of
  the axis inside the shadow);
- a sphere: its centre, less its radius;
- a cylinder or capsule: the segment between its end centres, less its radius (the
  capsule that holds the cylinder: at most the radius conservative at the ends);
- a mesh: its convex hull's vertices, as a box's corners.
Treating the axis as infinite makes the gap conservative beyond a cylinder's ends.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Mesh, Role, SceneGraph, Sphere
from pydrake.multibody.plant import MultibodyPlant

from drake_locomotion.scenario import Obstacle


@dataclass
class _Shape:
    """One convex piece of a body in its body frame: points whose convex hull, grown
    by `radius`, is the piece."""

    body_name: str
    points_B: np.ndarray  # (n, 3) [m]
    radius: float  # [m]


@dataclass
class BodyClearance:
    """The smallest gap so far between the robot's bodies and the obstacle cylinders."""

    # Smallest signed gap over the run [m]; inf before any check.
    gap: float = math.inf
    # The body it was measured on.
    body: str = ""
    # First time a body's gap was negative [s], or None.
    contact_time: float | None = None
    shapes: list = field(default_factory=list)


def _shape_points(shape) -> tuple[np.ndarray, float] | None:
    """(points in the geometry frame, radius) of a shape, or None for one with no
    convex description here (a half space, an ellipsoid)."""
    if isinstance(shape, Box):
        a, b, c = 0.5 * shape.width(), 0.5 * shape.depth(), 0.5 * shape.height()
        corners = [(x, y, z) for x in (-a, a) for y in (-b, b) for z in (-c, c)]
        return np.array(corners), 0.0
    if isinstance(shape, Sphere):
        return np.zeros((1, 3)), shape.radius()
    if isinstance(shape, Cylinder | Capsule):
        h = 0.5 * shape.length()
        return np.array([[0.0, 0.0, -h], [0.0, 0.0, h]]), shape.radius()
    if isinstance(shape, Mesh | Convex):
        hull = shape.GetConvexHull()
        return np.array([hull.vertex(i) for i in range(hull.num_vertices())]), 0.0
    return None


def robot_shapes(plant: MultibodyPlant, scene_graph: SceneGraph, model) -> list[_Shape]:
    """Every convex piece of the robot model instance `model`'s bodies, from their
    illustration geometry (what the viewer draws, which is the body as a user sees it:
    only the feet have collision geometry)."""
    inspector = scene_graph.model_inspector()
    shapes = []
    for index in plant.GetBodyIndices(model):
        body = plant.get_body(index)
        frame_id = plant.GetBodyFrameIdIfExists(index)
        if frame_id is None:
            continue
        for gid in inspector.GetGeometries(frame_id, Role.kIllustration):
            described = _shape_points(inspector.GetShape(gid))
            if described is None:
                continue
            points_G, radius = described
            X_BG = inspector.GetPoseInFrame(gid)
            points_B = (X_BG.rotation().matrix() @ points_G.T).T + X_BG.translation()
            shapes.append(_Shape(body.name(), points_B, radius))
    return shapes


def _hull_2d(points: np.ndarray) -> np.ndarray:
    """The convex hull of 2-D points, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(set(map(tuple, np.round(points, 12))))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _segment_distance(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    denom = float(ab @ ab)
    s = 0.0 if denom <= 0.0 else min(max(float((q - a) @ ab) / denom, 0.0), 1.0)
    return float(np.linalg.norm(q - (a + s * ab)))


def signed_distance_to_hull_2d(q: np.ndarray, points: np.ndarray) -> float:
    """Distance from the 2-D point `q` to the convex hull of `points`, negative inside
    (minus the distance to the hull's boundary) [m]."""
    hull = _hull_2d(points)
    if len(hull) == 1:
        return float(np.linalg.norm(q - hull[0]))
    if len(hull) == 2:
        return _segment_distance(q, hull[0], hull[1])
    edges = [(hull[i], hull[(i + 1) % len(hull)]) for i in range(len(hull))]
    distance = min(_segment_distance(q, a, b) for a, b in edges)
    inside = all(
        (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) >= 0.0 for a, b in edges
    )
    return -distance if inside else distance


def cylinder_gap(obstacle: Obstacle, points_W: np.ndarray, radius: float) -> float:
    """The signed gap between the obstacle's surface (r_obs, no security radius) and
    the convex hull of `points_W` grown by `radius` [m]; negative is a penetration."""
    axes = [0, 1] if obstacle.kind == "vertical" else [0, 2]
    q = np.asarray(obstacle.center, dtype=float)
    return signed_distance_to_hull_2d(q, points_W[:, axes]) - radius - obstacle.radius


class BodyClearanceMonitor:
    """Measures the robot's bodies against the scenario's cylinders in a plant context
    (`update` once per plant step); skips a cylinder whose axis is farther from the
    robot's base than the robot's reach."""

    def __init__(self, plant, scene_graph, model, base_body, obstacles) -> None:
        self.plant = plant
        self.obstacles = list(obstacles)
        self.shapes = robot_shapes(plant, scene_graph, model)
        self.bodies = {s.body_name: plant.GetBodyByName(s.body_name, model) for s in self.shapes}
        self.base = base_body
        # Farthest any piece reaches from the base's origin, plus margin [m].
        base_points = [
            np.linalg.norm(s.points_B, axis=1).max() + s.radius
            for s in self.shapes
            if s.body_name == base_body.name()
        ]
        self.reach = max(base_points, default=0.0) + 1.0
        self.result = BodyClearance()

    def update(self, context, t: float) -> None:
        """Updates the smallest gap from the plant's state in `context` at time `t`."""
        p_base = self.plant.EvalBodyPoseInWorld(context, self.base).translation()
        near = []
        for ob in self.obstacles:
            axes = [0, 1] if ob.kind == "vertical" else [0, 2]
            offset = p_base[axes] - np.asarray(ob.center, dtype=float)
            if float(np.linalg.norm(offset)) < self.reach + ob.radius:
                near.append(ob)
        if not near:
            return
        poses = {
            name: self.plant.EvalBodyPoseInWorld(context, body)
            for name, body in self.bodies.items()
        }
        result = self.result
        for shape in self.shapes:
            X = poses[shape.body_name]
            points_W = (X.rotation().matrix() @ shape.points_B.T).T + X.translation()
            centre = points_W.mean(axis=0)
            spread = float(np.linalg.norm(points_W - centre, axis=1).max()) + shape.radius
            for ob in near:
                axes = [0, 1] if ob.kind == "vertical" else [0, 2]
                offset = centre[axes] - np.asarray(ob.center, dtype=float)
                # The shape's bounding circle is no nearer: it cannot lower the minimum.
                if float(np.linalg.norm(offset)) - spread - ob.radius >= result.gap:
                    continue
                gap = cylinder_gap(ob, points_W, shape.radius)
                if gap < result.gap:
                    result.gap, result.body = gap, shape.body_name
                if gap < 0.0 and result.contact_time is None:
                    result.contact_time = t
