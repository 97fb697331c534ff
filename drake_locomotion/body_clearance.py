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
from functools import lru_cache

import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Mesh, Role, SceneGraph, Sphere
from pydrake.multibody.plant import MultibodyPlant

from drake_locomotion.scenario import Obstacle

# Fastest any point of the robot moves [m/s], for skipping checks that cannot find a
# smaller gap (a swing foot peaks near 5 m/s, the torso near 1 m/s).
MAX_BODY_SPEED = 10.0


@dataclass
class _Shape:
    """One convex piece of a body in its body frame: points whose convex hull, grown
    by `radius`, is the piece, and the circle about its centre that holds it."""

    body_name: str
    points_B: np.ndarray  # (n, 3) [m]
    radius: float  # [m]
    centre_B: np.ndarray = field(init=False)  # (3,) [m]
    spread: float = field(init=False)  # [m]

    def __post_init__(self) -> None:
        self.centre_B = self.points_B.mean(axis=0)
        self.spread = float(np.linalg.norm(self.points_B - self.centre_B, axis=1).max())
        self.spread += self.radius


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
    (minus the distance to the hull's boundary) [m].

    Outside, the nearest point of the hull is on an edge, and every segment between two
    of the points lies in the hull, so the distance is the least over all such
    segments (no hull needed); `q` is inside when the points' directions from it leave
    no angular gap of π or more."""
    d = np.asarray(points, dtype=float) - q
    n = len(d)
    if n == 1:
        return float(math.hypot(d[0, 0], d[0, 1]))
    i, j = _pairs(n)
    a, ab = d[i], d[j] - d[i]
    denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    s = np.clip(-np.einsum("ij,ij->i", a, ab) / denom, 0.0, 1.0)
    closest = a + s[:, None] * ab
    distance = float(np.sqrt(np.einsum("ij,ij->i", closest, closest).min()))
    angles = np.sort(np.arctan2(d[:, 1], d[:, 0]))
    widest = max(float(np.diff(angles).max(initial=0.0)), angles[0] + 2 * math.pi - angles[-1])
    if n < 3 or widest >= math.pi or distance == 0.0:
        return distance
    hull = _hull_2d(d)
    edges = [(hull[k], hull[(k + 1) % len(hull)]) for k in range(len(hull))]
    return -min(_segment_distance(np.zeros(2), e0, e1) for e0, e1 in edges)


@lru_cache(maxsize=16)
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.triu_indices(n, k=1)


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
        self._next_time = -math.inf

    def update(self, context, t: float) -> None:
        """Updates the smallest gap from the plant's state in `context` at time `t`.

        Skips the steps in which no body can have come nearer than the smallest gap so
        far: no point of the robot moves faster than `MAX_BODY_SPEED`, so after a check
        whose bounding circles stand `d` above that gap the next one is due `d` /
        MAX_BODY_SPEED later."""
        if t < self._next_time:
            return
        p_base = self.plant.EvalBodyPoseInWorld(context, self.base).translation()
        near = []
        for ob in self.obstacles:
            i, j = (0, 1) if ob.kind == "vertical" else (0, 2)
            a, b = float(ob.center[0]), float(ob.center[1])
            distance = math.hypot(p_base[i] - a, p_base[j] - b) - self.reach - ob.radius
            if distance < 0.0:
                near.append((ob, i, j, a, b))
        if not near:
            return
        result = self.result
        slack = math.inf
        for shape in self.shapes:
            M = self.plant.EvalBodyPoseInWorld(
                context, self.bodies[shape.body_name]
            ).GetAsMatrix34()
            R, p = M[:, :3], M[:, 3]
            centre = R @ shape.centre_B + p
            points_W = None
            for ob, i, j, a, b in near:
                lower = math.hypot(centre[i] - a, centre[j] - b) - shape.spread - ob.radius
                # The shape's bounding circle is no nearer: it cannot lower the minimum.
                if lower >= result.gap:
                    slack = min(slack, lower - result.gap)
                    continue
                if points_W is None:
                    points_W = shape.points_B @ R.T + p
                gap = cylinder_gap(ob, points_W, shape.radius)
                if gap < result.gap:
                    result.gap, result.body = gap, shape.body_name
                if gap < 0.0 and result.contact_time is None:
                    result.contact_time = t
                slack = min(slack, gap - result.gap)
        if math.isfinite(slack):
            self._next_time = t + slack / MAX_BODY_SPEED
