"""The push-off of a stance a flight follows (pure numpy): how far the robot's legs
still let the CoM rise, and the vertical acceleration that leaves the ground with the
plan's flight energy from there.

The point-mass plan takes off at height z_to with vertical velocity v_to. A robot whose
legs run out of reach below z_to cannot follow the plan's c(t) to its take-off; it can
still fly the plan's ballistic arc (same apex z_to + v_to²/2g) if it leaves at the
height z_max its legs reach with the energy-equivalent velocity

    v_req = sqrt(v_to² + 2 g (z_to - z_max))            (z_max < z_to; else v_to)

and it gets there, from (z, v_z) with the rise h = z_max - z left, by the constant
acceleration

    a_z = (v_req² - v_z²) / (2 h),

or, when the plan's take-off time comes first (T left to it), by
a_z = (v_req - v_z) / T; the push-off takes the larger of the two. Within time, the
robot rises about h_T = (v_z + v_to) T / 2 until the plan's take-off, so z_max is
z + min(h, h_T).
"""

from __future__ import annotations

import numpy as np

# Smallest rise the acceleration divides by [m].
MIN_RISE = 0.005
# Smallest time left the acceleration divides by [s].
MIN_TIME = 0.005


def reach_rise(hip: np.ndarray, foot: np.ndarray, reach: float) -> float:
    """How far `hip` can move straight up before |hip - foot| = `reach` [m]: the
    largest Δ >= 0 with |d + Δ ẑ| = reach, d = hip - foot (0 when already past it).

    |d + Δ ẑ|² = |d|² + 2 Δ d_z + Δ² = reach²  =>  Δ = -d_z + sqrt(d_z² - |d|² + reach²)."""
    d = np.asarray(hip, dtype=float) - np.asarray(foot, dtype=float)
    disc = d[2] * d[2] - float(d @ d) + reach * reach
    if disc <= 0.0:
        return 0.0
    return max(0.0, -d[2] + float(np.sqrt(disc)))


def energy_takeoff_velocity(z_to: float, v_to: float, z_max: float, g: float) -> float:
    """v_req = sqrt(v_to² + 2 g (z_to - z_max)) for z_max < z_to, else v_to [m/s]: the
    vertical velocity at z_max whose ballistic apex is the plan's."""
    if z_max >= z_to or v_to <= 0.0:
        return float(v_to)
    return float(np.sqrt(v_to * v_to + 2.0 * g * (z_to - z_max)))


def pushoff_acceleration(
    v_z: float, v_req: float, rise: float, time_left: float | None = None
) -> float:
    """max((v_req² - v_z²) / (2 h), (v_req - v_z) / T): the constant vertical
    acceleration from v_z to v_req within the rise h [m] and, if given, the time T
    left [s] [m/s²] (0 when v_z <= 0 or v_z >= v_req: no push-off law)."""
    if v_z <= 0.0 or v_z >= v_req:
        return 0.0
    a = (v_req * v_req - v_z * v_z) / (2.0 * max(rise, MIN_RISE))
    if time_left is not None:
        a = max(a, (v_req - v_z) / max(time_left, MIN_TIME))
    return a


def rise_before(v_z: float, v_to: float, time_left: float) -> float:
    """h_T = (v_z + v_to) T / 2: about how far the CoM rises in the time T left to the
    plan's take-off, going from v_z to v_to [m]."""
    return max(0.0, 0.5 * (v_z + v_to) * time_left)


def landing_posture(hip: np.ndarray, target: np.ndarray, reach: float) -> tuple[np.ndarray, bool]:
    """A flying foot's target held within `reach` of its hip: `target` itself when
    |target - hip| <= reach, else hip + reach (target - hip) / |target - hip| (the leg
    bent to the landing length along the same direction); and whether it was clamped.
    A leg that lands straight has no stroke left to absorb the impact, and a foot
    reaching for the ground below the flight's arc lands early."""
    hip = np.asarray(hip, dtype=float)
    d = np.asarray(target, dtype=float) - hip
    n = float(np.sqrt(d @ d))
    if n <= reach or n < 1e-9:
        return np.asarray(target, dtype=float), False
    return hip + (reach / n) * d, True
