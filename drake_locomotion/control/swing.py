"""A swing foot's way around the vertical cylinder obstacles (step 6 of
`QuadrupedController`): the straight swing between two footholds outside a pillar can
cross it, so the horizontal path is bent sideways by D sin(π s)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

# The detour's phase grid s (open interval), the quintic smoothstep σ(s) of
# `quadruped.swing_point` on it and sin(π s) [-].
DETOUR_PHASES = np.linspace(0.0, 1.0, 33)[1:-1]
DETOUR_SIGMA = DETOUR_PHASES**3 * (10.0 - 15.0 * DETOUR_PHASES + 6.0 * DETOUR_PHASES**2)
DETOUR_SIN = np.sin(np.pi * DETOUR_PHASES)


class Pillar(NamedTuple):
    """A vertical cylinder a swing foot's centre keeps out of: axis at (x, y), radius
    r_obs grown by the foot radius and the controller's margin [m]."""

    x: float
    y: float
    radius: float


def obstacle_detour(
    p0: np.ndarray, p1: np.ndarray, pillars: list[Pillar], max_detour: float
) -> tuple[float, np.ndarray]:
    """The sideways detour D [m] and its direction n (unit, horizontal) that keep a
    swing foot's horizontal path p0 + σ(s) (p1 - p0) + D sin(π s) n outside every pillar.
    n is perpendicular to the chord, away from the pillar; D is the smallest value that
    clears the pillar on the grid DETOUR_PHASES, at most `max_detour` [m]. (0, n) when
    the chord clears every pillar."""
    a = p0[:2]
    d = p1[:2] - a
    length = float(np.hypot(d[0], d[1]))
    best, direction = 0.0, np.zeros(2)
    if length < 1e-6:
        return best, direction
    u = d / length
    n0 = np.array([-u[1], u[0]])
    for px, py, radius in pillars:
        w = np.array([px - a[0], py - a[1]])
        along_p = float(w @ u)
        perp = float(w @ n0)
        if abs(perp) >= radius or along_p < -radius or along_p > length + radius:
            continue
        along = DETOUR_SIGMA * length - along_p
        inside = along * along < radius * radius
        if not inside.any():
            continue
        need = (np.sqrt(radius * radius - along[inside] ** 2) - abs(perp)) / DETOUR_SIN[inside]
        bump = min(float(need.max()), max_detour)
        if bump > best:
            best = bump
            direction = -n0 if perp > 0.0 else n0
    return best, direction


# Bisection steps of `edge_clearance_progress` (the held point is found to 2⁻⁸ of the
# swing's horizontal progress).
EDGE_BISECTIONS = 8
# Ground within this much above the foot's bottom does not hold it (the terrain's own
# rise along a slope, or the foothold's level at lift-off and touchdown) [m].
EDGE_TOLERANCE = 0.01


def edge_clearance_progress(
    x0: float,
    y0: float,
    x1: float,
    y1: float,
    sigma: float,
    bottom: float,
    clearance: float,
    window: float,
    height,
) -> float:
    """The horizontal progress σ' <= σ [-] of a swing foot from (x0, y0) to (x1, y1)
    whose sphere's bottom is at height `bottom` [m]: σ itself when the ground within
    `window` [m] of the point x0 + σ (x1 - x0) along the chord (`height(x, y)`, the
    terrain) lies `clearance` [m] (less EDGE_TOLERANCE) below the bottom, else the
    largest progress before the foot comes that near the higher ground (0 when even
    the lift-off point is that near it). A foot swinging up a step's edge is so held
    off the riser until it has risen above the top, instead of crossing at the arc's
    height: under full physics in step_transition the flight's swing foot, lifted off
    8 cm before the edge toward a foothold 63 cm ahead, reached the riser 1 cm under
    the top and struck the corner (a 60 ms impact of up to 150 N that rolled the
    torso 20° before the landing)."""
    dx, dy = x1 - x0, y1 - y0
    length = math.hypot(dx, dy)
    if length < 1e-6:
        return sigma
    ux, uy = window * dx / length, window * dy / length
    limit = bottom - clearance + EDGE_TOLERANCE

    def clear(s: float) -> bool:
        x, y = x0 + s * dx, y0 + s * dy
        return max(height(x - ux, y - uy), height(x, y), height(x + ux, y + uy)) <= limit

    if clear(sigma):
        return sigma
    if not clear(0.0):
        return 0.0
    lo, hi = 0.0, sigma
    for _ in range(EDGE_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if clear(mid):
            lo = mid
        else:
            hi = mid
    return lo
