"""What the stance tracks while the MPC's period failed (`ControllerGains.
failed_period_lip`, opt-in): a braking linear inverted pendulum from the measured state
instead of the last accepted horizon, whose samples were planned from a state the robot
has left (under a 3x lateral push their stance ends in free fall, c̈_z -7.7 to -9.8
m/s²: docs/notes/full_physics.md, round 16, helper push3x).

Beyond the paper. The point mass's stance force acts from its CoP p, inside the support
of the stance feet (Eq. 12's box, here the feet's convex hull: a point, a segment or a
polygon); at constant height h the CoM obeys c̈_xy = ω² (c - p)_xy, ω = √(g / h), and the
capture point ξ = c + ċ/ω moves as ξ̇ = ω (ξ - p). The CoP nearest ξ is the one that
slows ξ the most (with ξ inside the support, p = ξ holds it still and c̈ = -ω ċ brakes
the CoM to rest over it). With c_z held (c̈_z = 0) the force m (c̈ - g) = m ω² (c - p)
points from p through the CoM: on two feet it lies in the plane of their line and the
CoM, Eq. (13)'s plane.
"""

from __future__ import annotations

import numpy as np

from drake_locomotion.body_clearance import convex_hull_2d
from drake_locomotion.point_mass import GRAVITY


def nearest_support_point(point_xy, feet_xy) -> np.ndarray:
    """The point of the convex hull of `feet_xy` (k x 2, k >= 1) nearest `point_xy`."""
    q = np.asarray(point_xy, dtype=float)
    feet = np.asarray(feet_xy, dtype=float).reshape(-1, 2)
    if len(feet) == 1:
        return feet[0].copy()
    if len(feet) >= 3:
        hull = convex_hull_2d(feet)
        if len(hull) >= 3 and _inside(q, hull):
            return q.copy()
        edges = [(hull[i], hull[(i + 1) % len(hull)]) for i in range(len(hull))]
    else:
        edges = [(feet[0], feet[1])]
    best, best_d = None, np.inf
    for a, b in edges:
        p = _nearest_on_segment(q, a, b)
        d = float(np.hypot(*(p - q)))
        if d < best_d:
            best, best_d = p, d
    return best


def _nearest_on_segment(q, a, b) -> np.ndarray:
    ab = b - a
    den = float(ab @ ab)
    s = 0.0 if den <= 0.0 else float(np.clip((q - a) @ ab / den, 0.0, 1.0))
    return a + s * ab


def _inside(q, hull) -> bool:
    n = len(hull)
    for i in range(n):
        a, b = hull[i], hull[(i + 1) % n]
        if (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) < 0.0:
            return False
    return True


def lip_braking_eq12(com, com_velocity, feet, height: float):
    """The braking pendulum's reference (c_d, ċ_d, c̈_d) from the measured CoM `com` and
    `com_velocity` (point-mass CoM, 3) over the stance contact points `feet` (k x 3):
    horizontally c_d, ċ_d the measured ones (no tracking error) and c̈_d = ω² (c - p)
    with p the support point (Eq. 12's CoP, in the feet's hull) nearest the capture
    point ξ = c + ċ/ω, ω = √(g / (c_z - mean foot height)); vertically c_d at `height`
    over the feet, ċ_d = 0, c̈_d = 0 (no free fall: the stance carries the weight)."""
    c = np.asarray(com, dtype=float)
    v = np.asarray(com_velocity, dtype=float)
    feet = np.asarray(feet, dtype=float).reshape(-1, 3)
    g = float(-GRAVITY[2])
    ground = float(np.mean(feet[:, 2]))
    h = max(float(c[2] - ground), 0.2 * height, 1e-3)
    omega = np.sqrt(g / h)
    xi = c[:2] + v[:2] / omega
    p = nearest_support_point(xi, feet[:, :2])
    c_d = np.array([c[0], c[1], ground + height])
    v_d = np.array([v[0], v[1], 0.0])
    a_d = np.zeros(3)
    a_d[:2] = omega**2 * (c[:2] - p)
    return c_d, v_d, a_d
