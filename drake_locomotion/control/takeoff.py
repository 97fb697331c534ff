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
# The arc stroke (`arc_stroke`) acts in this last part of a stance a flight follows
# (from the straddle's low, 0.25 s before step_transition's take-off) [s] ...
ARC_WINDOW = 0.25
# ... on a take-off the legs' reach falls this much short of (the plan's take-off
# height above the reach height; on level ground the reach is the take-off's) [m].
ARC_MIN_SHORTFALL = 0.03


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


def stroke_time(rise: float, v_z: float, v_target: float) -> float:
    """T_s = 2 h / (v_z + v_target): the time a constant-acceleration stroke from v_z
    (at least 0) to v_target takes over the rise h, its mean speed (v_z + v_target)/2
    [s] (+inf when neither moves up)."""
    speed = max(v_z, 0.0) + max(v_target, 0.0)
    return 2.0 * max(rise, 0.0) / speed if speed > 0.0 else np.inf


def timed_push_starts(time_left: float, rise: float, v_z: float, v_target: float) -> bool:
    """Whether a push held at its stance's low starts now: T <= 2 h / (v_z + v_target),
    the time T left to the plan's take-off no more than the stroke over the rise h
    left to the legs' reach needs (`stroke_time`), so that it leaves at the plan's
    time with v_target (at once with no rise left, h <= MIN_RISE)."""
    return rise <= MIN_RISE or time_left <= stroke_time(rise, v_z, v_target)


def plan_arc_point(
    z_to: float, v_to: float, t_to: float, z: float, g: float
) -> tuple[float, float]:
    """The point of the plan's ballistic flight arc

        z_p(t) = z_to + v_to (t - t_to) - g (t - t_to)² / 2

    at height z on its rising branch: (t, v) with v = sqrt(v_to² + 2 g (z_to - z)) (the
    plan's flight energy at z) and t = t_to + (v_to - v) / g (before the plan's take-off
    for z < z_to, after it above); above the apex z_to + v_to²/2g, the apex (t_to +
    v_to/g, 0). A robot that leaves the ground there, so, flies the plan's arc: its
    apex, and its landing's time and height."""
    v2 = v_to * v_to + 2.0 * g * (z_to - z)
    v = float(np.sqrt(v2)) if v2 > 0.0 else 0.0
    return float(t_to + (v_to - v) / g), v


def arc_stroke(
    t: float,
    z: float,
    v_z: float,
    z_reach: float,
    arc: tuple[float, float, float],
    a_leg: float,
    g: float,
) -> tuple[tuple[float, float, float], float, float, float]:
    """The take-off stroke aimed at the legs' reach on the plan's flight arc: the
    stroke ends where the legs run out of reach, z_reach, at the point (t*, v*) of the
    plan's arc `arc` = (z_to, v_to, t_to) at that height (`plan_arc_point`); a flight
    leaving there has the plan's apex and lands when the plan's does. Backward from it
    at the legs' acceleration a_leg, the stroke's reference at s = t* - t is

        z_ref = z_reach - v* s + a_leg s² / 2,  v_ref = v* - a_leg s,  a_ref = a_leg

    for s <= v*/a_leg, and before that the stroke's low z_reach - v*²/(2 a_leg) held
    (v_ref = a_ref = 0, no push): the push starts v*/a_leg before t*, from the low. In
    the stroke the push-off acceleration is `pushoff_acceleration` toward v* by t*,

        a = max((v*² - v_z²) / (2 h), (v* - v_z) / s),   h = z_reach - z

    (0 at v_z <= 0 or v_z >= v*). Returns ((z_ref, v_ref, a_ref), a, t*, v*)."""
    z_to, v_to, t_to = arc
    t_star, v_star = plan_arc_point(z_to, v_to, t_to, z_reach, g)
    s = t_star - t
    t_stroke = v_star / a_leg
    if s > t_stroke:
        return (z_reach - v_star * v_star / (2.0 * a_leg), 0.0, 0.0), 0.0, t_star, v_star
    sc = max(s, 0.0)
    ref = (z_reach - v_star * sc + 0.5 * a_leg * sc * sc, v_star - a_leg * sc, a_leg)
    return ref, pushoff_acceleration(v_z, v_star, z_reach - z, max(s, 0.0)), t_star, v_star


def landing_place_acceleration(
    c_xy: np.ndarray, v_xy: np.ndarray, stroke_left: float, flight_time: float, land_xy: np.ndarray
) -> np.ndarray:
    """The horizontal acceleration of a take-off stroke that lands its flight at the
    plan's landing place: constant over the stroke's time left s, from (c, v) it leaves
    at c + (v + v*) s / 2 with v*, and flies v* for the flight's time T_f, so

        v* = (p_land - c - v s / 2) / (T_f + s / 2),   a = (v* - v) / s

    (`land_xy` p_land, the plan's CoM where it lands) [m/s²] (s at least MIN_TIME)."""
    c = np.asarray(c_xy, dtype=float)
    v = np.asarray(v_xy, dtype=float)
    s = max(stroke_left, MIN_TIME)
    v_star = (np.asarray(land_xy, dtype=float) - c - 0.5 * s * v) / (
        max(flight_time, 0.0) + 0.5 * s
    )
    return (v_star - v) / s


def landing_posture(hip: np.ndarray, target: np.ndarray, reach: float) -> tuple[np.ndarray, bool]:
    """A flying foot's target held within `reach` of its hip: `target` itself when
    |target - hip| <= reach, else the target raised onto the reach sphere straight
    above it, z = hip_z - sqrt(reach² - |Δxy|²) (the foot still lands on its
    foothold's vertical; scaled toward the hip when Δxy alone exceeds the reach); and
    whether it was moved. A leg that lands straight has no stroke left to absorb the
    impact, and a foot reaching for the ground below the flight's arc lands early."""
    hip = np.asarray(hip, dtype=float)
    target = np.asarray(target, dtype=float)
    d = target - hip
    n = float(np.sqrt(d @ d))
    if n <= reach or n < 1e-9:
        return target, False
    disc = reach * reach - float(d[:2] @ d[:2])
    if disc > 0.0:
        return np.array([target[0], target[1], hip[2] - np.sqrt(disc)]), True
    return hip + (reach / n) * d, True


def lowest_reach_gap(hip: np.ndarray, foot_xy: np.ndarray, ground: float, reach: float) -> float:
    """How far above `ground` the lowest point within `reach` of `hip` straight above
    `foot_xy` lies: hip_z - sqrt(reach² - |hip_xy - foot_xy|²) - ground [m] (+inf when
    `foot_xy` is out of reach sideways)."""
    d = np.asarray(hip[:2], dtype=float) - np.asarray(foot_xy, dtype=float)
    disc = reach * reach - float(d @ d)
    if disc <= 0.0:
        return np.inf
    return float(hip[2]) - float(np.sqrt(disc)) - float(ground)


def common_landing_gap(gaps: np.ndarray) -> float:
    """The gap above the ground every foot of a landing can hold: the largest of the
    feet's lowest reachable gaps (`lowest_reach_gap`), at least 0 [m]. Holding each
    landing foot this far above its own ground makes them touch down together, on
    ground of different heights too (a step's edge between a pair)."""
    gaps = np.asarray(gaps, dtype=float)
    finite = gaps[np.isfinite(gaps)]
    return max(0.0, float(finite.max())) if finite.size else 0.0


def single_foot_force(f: np.ndarray, contact: np.ndarray, com: np.ndarray) -> np.ndarray:
    """The force one stance foot at `contact` may push with: `f` projected on the line
    from the foot to the CoM `com`, u = (c - p)/|c - p|, f' = max(0, f·u) u, the one
    force of a point foot with no moment about the CoM (a foot that lands alone would
    otherwise spin the torso before the others land) [N]."""
    u = np.asarray(com, dtype=float) - np.asarray(contact, dtype=float)
    u /= max(float(np.linalg.norm(u)), 1e-9)
    return max(0.0, float(np.asarray(f) @ u)) * u


def landing_line_shift(
    feet: np.ndarray, com: np.ndarray, acceleration: np.ndarray, g: float, max_shift: float
) -> np.ndarray:
    """The horizontal shift [m] of a landing pair's feet `feet` (2, 3) (contact points)
    that puts their support line through the CoP of the planned first stance sample:
    the CoM `com` [m] with acceleration `acceleration` [m/s²] has its force line through

        p_cop = c - (c̈ + g ẑ) (c_z - z̄) / (c̈_z + g)                 (z̄ the feet's mean height)

    and the shift is e n̂, n̂ the horizontal unit normal of the line and
    e = (p_cop - p̄)·n̂ (p̄ the feet's midpoint), |e| at most `max_shift`. Two point
    feet push only through their line: a CoP off it is a force they cannot give."""
    feet = np.asarray(feet, dtype=float)
    com = np.asarray(com, dtype=float)
    a = np.asarray(acceleration, dtype=float)
    out = np.zeros(3)
    lift = float(a[2]) + g
    if lift < 1e-3:
        return out
    z = float(feet[:, 2].mean())
    cop = com[:2] - a[:2] * (com[2] - z) / lift
    d = feet[0, :2] - feet[1, :2]
    norm = float(np.hypot(d[0], d[1]))
    if norm < 1e-9:
        return out
    n = np.array([-d[1], d[0]]) / norm
    e = float((cop - feet[:, :2].mean(axis=0)) @ n)
    out[:2] = float(np.clip(e, -max_shift, max_shift)) * n
    return out


def attitude_error(R_WB: np.ndarray, heading: float, pitch: float = 0.0) -> np.ndarray:
    """e = ½ vee(R_d R_WBᵀ - R_WB R_dᵀ), the rotation (world frame, small-angle) that
    takes the torso's attitude R_WB to R_d = R_z(heading) R_y(pitch) [rad]."""
    cy, sy = np.cos(heading), np.sin(heading)
    R_d = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    if pitch != 0.0:
        cp, sp = np.cos(pitch), np.sin(pitch)
        R_d = R_d @ np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    E = R_d @ np.asarray(R_WB, dtype=float).T
    return 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])


def flight_attitude_torques(
    G: np.ndarray, error: np.ndarray, weights: np.ndarray, regularization: float = 1e-6
) -> np.ndarray:
    """The least change Δu of the joint torques that changes the torso's angular
    acceleration by `error` in flight [N·m]:

        min Δuᵀ W Δu  s.t.  G Δu = e   =>   Δu = W⁻¹ Gᵀ (G W⁻¹ Gᵀ + εI)⁻¹ e

    G (3, n): the torso's angular acceleration per unit joint torque (the rows of M⁻¹ B
    of its angular velocity); W = diag(`weights`) (n): a leg with a large weight (one
    about to land on its foothold) moves little, the others turn the torso. In flight
    the robot's angular momentum about its CoM is conserved, so the torso turns only
    against the legs: the legs not landing next are its attitude actuators."""
    G = np.asarray(G, dtype=float)
    w_inv = 1.0 / np.asarray(weights, dtype=float)
    GW = G * w_inv
    A = GW @ G.T + regularization * np.eye(G.shape[0])
    return GW.T @ np.linalg.solve(A, np.asarray(error, dtype=float))


def slip_damping_force(
    v_foot: np.ndarray, normal: np.ndarray, speed: float, kd: float
) -> np.ndarray:
    """F = -k_d v_t when the foot slides along the ground faster than `speed`, else 0:
    v_t = v - (v·n) n, the foot's velocity `v_foot` [m/s] along the ground of unit
    normal `normal` [N]. The stance forces assume a foot that sticks; on one that slides
    they only accelerate the foot, and the damping stops it."""
    v = np.asarray(v_foot, dtype=float)
    n = np.asarray(normal, dtype=float)
    v_t = v - float(v @ n) * n
    if float(v_t @ v_t) <= speed * speed:
        return np.zeros(3)
    return -kd * v_t


def contact_point_velocity(
    v_centre: np.ndarray, omega: np.ndarray, normal: np.ndarray, radius: float
) -> np.ndarray:
    """v_C = v_F + ω × (-r n): the velocity [m/s] of the material point of a foot sphere
    (centre velocity `v_centre`, angular velocity `omega` [rad/s], `radius` [m]) that
    touches ground of unit normal `normal`. A sphere that rolls moves its centre while
    this point sticks: the centre's velocity is no measure of a slide (a leg extending
    in its push-off turns its shank, and so its foot, at 5-7 rad/s: its centre moves
    0.1-0.14 m/s over a contact point at rest)."""
    w = np.asarray(omega, dtype=float)
    n = np.asarray(normal, dtype=float)
    w_x_n = np.array(
        [w[1] * n[2] - w[2] * n[1], w[2] * n[0] - w[0] * n[2], w[0] * n[1] - w[1] * n[0]]
    )
    return np.asarray(v_centre, dtype=float) - radius * w_x_n
