"""Cylinder obstacles of Eq. (16-17): clearance functions shared by the planner, the
check and the viewers.

A vertical cylinder stands on the ground with its axis along z through (P^x, P^y); the
CoM (Eq. 16, first row) and the footholds (Eq. 17) stay out of it in x-y. A horizontal
cylinder lies with its axis along y through (P^x, P^z); the CoM stays out of it in x-z
(Eq. 16, second row), so the robot ducks under it or goes over it.
"""

from __future__ import annotations

import numpy as np

from drake_locomotion.scenario import Obstacle


def clearance_radius(obstacle: Obstacle) -> float:
    """r_obs + r_sec [m]."""
    return obstacle.radius + obstacle.security_radius


def planar_coordinates(obstacle: Obstacle, points: np.ndarray) -> np.ndarray:
    """The two coordinates of 3D `points` in the obstacle's cross-section plane."""
    points = np.asarray(points)
    if obstacle.kind == "vertical":
        return points[..., [0, 1]]
    return points[..., [0, 2]]


def clearance_eq16(obstacle: Obstacle, points: np.ndarray) -> np.ndarray:
    """Eq. (16)/(17) as a signed margin: |q - P| - (r_obs + r_sec) [m], q the point's
    cross-section coordinates; >= 0 is clear."""
    q = planar_coordinates(obstacle, points)
    d = np.linalg.norm(q - np.asarray(obstacle.center, dtype=float), axis=-1)
    return d - clearance_radius(obstacle)


def pair_clearance_eq17(obstacles, foothold, line) -> float:
    """Eq. (17) as the smallest signed margin [m] of a foothold p and its pair's feet
    p ± line / 2 (x-y) over the vertical cylinders; inf with none."""
    p, half = np.asarray(foothold, dtype=float)[:2], 0.5 * np.asarray(line, dtype=float)[:2]
    points = np.array([p, p + half, p - half])
    margins = [float(clearance_eq16(ob, points).min()) for ob in obstacles if ob.kind == "vertical"]
    return min(margins, default=float("inf"))


def push_out_of_obstacles(points: np.ndarray, obstacles, margin: float = 0.05) -> np.ndarray:
    """Moves 3D points radially out of every obstacle's clearance radius plus `margin`
    (for initial guesses)."""
    out = np.array(points, dtype=float)
    for ob in obstacles:
        axes = [0, 1] if ob.kind == "vertical" else [0, 2]
        q = out[..., axes]
        delta = q - np.asarray(ob.center, dtype=float)
        d = np.linalg.norm(delta, axis=-1)
        R = clearance_radius(ob) + margin
        inside = d < R
        if ob.kind == "vertical":
            default = np.array([0.0, 1.0])
        else:
            default = np.array([0.0, -1.0])  # duck under a horizontal cylinder
        safe = np.where(d[..., None] > 1e-9, delta / np.maximum(d, 1e-9)[..., None], default)
        q_new = np.asarray(ob.center) + safe * R
        out[..., axes] = np.where(inside[..., None], q_new, q)
    return out
