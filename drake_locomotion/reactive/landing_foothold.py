"""The landing foothold of a flight from the point-foot stance that follows it (pure
numpy).

Two point feet p₁, p₂ push only through their line: the ground's force on the CoM has no
moment about the line û = (p₂ - p₁)/|p₂ - p₁|, at every instant of the stance,

    ((c - p₁) × (c̈ + g ẑ)) · û = (c̈ + g ẑ) · (û × (c - p₁)) = 0,          (line moment)

which on a level line and with the CoM h above it is the inverted pendulum across the
line, d̈ = (c̈_z + g) d / h (d the CoM's horizontal distance from the line). The MPC's
Eq. (13) strip lets its CoP sit off that line; the feet cannot, so once they land the
stance's velocity across the line at take-off is decided by where the line lies, to
about a centimetre.

`landing_line_offset` picks the line's offset e across itself (both feet moved e n̂, n̂
the line's horizontal normal) so that the stance integrated from the predicted
ballistic touchdown state, with the plan's acceleration along the line and vertically
and the line moment exactly zero at every integration step, leaves with the plan's
velocity across the line. The take-off velocity across the line is affine in e up to
the height change of the shifted feet, so the secant iteration converges in a few
steps; the solve is warm-started at the MPC's footholds (e = 0).

`raibert_line_offset` is the classic cheaper comparison: the line moved by
k (v - v_plan)·n̂ T/2 from the velocity error at touchdown.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

# Integration step of the stance [s].
STANCE_STEP = 0.004
# The secant iteration stops when the take-off velocity across the line is this close
# to the target [m/s] ...
VELOCITY_TOLERANCE = 1e-4
# ... or after this many integrations [-].
MAX_ITERATIONS = 8
# The second point of the secant iteration [m].
FIRST_PROBE = 0.01


class LandingSolve(NamedTuple):
    """The result of `landing_line_offset`."""

    # The shifted feet, the MPC's moved by e n̂ (2, 3; z from the terrain when given) [m].
    feet: np.ndarray
    # e [m] and the line's horizontal unit normal n̂ (3) [-].
    offset: float
    normal: np.ndarray
    # The take-off velocity of the point-foot stance with the shifted feet (3) [m/s].
    takeoff_velocity: np.ndarray
    # Whether the take-off velocity across the line reached the target (False: e at
    # its bound, or the iteration did not converge) [-].
    converged: bool
    # Integrations used [-].
    iterations: int


def ballistic_state(
    c: np.ndarray, c_dot: np.ndarray, duration: float, g: float
) -> tuple[np.ndarray, np.ndarray]:
    """The CoM's position and velocity `duration` [s] after (c, ċ) in a flight: the whole
    robot's CoM falls with c̈ = -g ẑ whatever its legs do [m, m/s]."""
    c = np.asarray(c, dtype=float)
    v = np.asarray(c_dot, dtype=float)
    fall = np.array([0.0, 0.0, -g])
    return c + v * duration + 0.5 * duration * duration * fall, v + fall * duration


def line_frame(feet: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(û, n̂) of two feet (2, 3): û the unit vector from the second foot to the first,
    n̂ the horizontal unit normal of the line's horizontal projection (ẑ × û's
    horizontal part, to the left of û) [-]."""
    feet = np.asarray(feet, dtype=float)
    d = feet[0] - feet[1]
    u = d / max(float(np.linalg.norm(d)), 1e-12)
    h = float(np.hypot(d[0], d[1]))
    n = np.array([-d[1], d[0], 0.0]) / max(h, 1e-12)
    return u, n


def line_moment(c: np.ndarray, a: np.ndarray, feet: np.ndarray, g: float) -> float:
    """The moment per unit mass about the line of two point feet (2, 3) of the force that
    gives the CoM at c the acceleration a under gravity g:
    ((c - p₁) × (a + g ẑ)) · û [m²/s²] (zero for any force two point feet exert)."""
    u, _ = line_frame(feet)
    w = np.asarray(a, dtype=float) + (0.0, 0.0, g)
    return float(np.cross(np.asarray(c, dtype=float) - feet[1], w) @ u)


def point_foot_stance(
    c0: np.ndarray,
    v0: np.ndarray,
    feet: np.ndarray,
    accelerations: np.ndarray,
    dt: float,
    g: float,
    step: float = STANCE_STEP,
    skip: float = 0.0,
    foot_radius: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The CoM of a stance on two feet `feet` (2, 3, contact points) from (c0, v0) [m,
    m/s]: in sample i (of length `dt` [s]) the acceleration is the plan's
    `accelerations[i]` along the line's horizontal direction and vertically, and across
    the line n̂ the one that makes the line moment zero (semi-implicit Euler steps of at
    most `step`). The stance starts `skip` [s] into the first sample (a late
    touchdown). Spherical feet of `foot_radius` [m] welded to legs of length ℓ (the
    CoM's height over the line at the start) roll as the legs turn: the contact points
    move with the CoM by (r / ℓ) Δc_xy. Returns the positions (K+1, 3), velocities
    (K+1, 3) and accelerations (K, 3) at the integration steps."""
    feet = np.asarray(feet, dtype=float)
    u, n = line_frame(feet)
    c = np.asarray(c0, dtype=float)
    roll = foot_radius / max(float(c[2] - feet[:, 2].mean()), 1e-3)
    # In floats: numpy's elementwise arithmetic, its cross product and its dot product of
    # 3-vectors (a left-to-right sum) give these numbers to the bit, at a tenth the cost.
    ux, uy, uz = u.tolist()
    nx, ny, nz = n.tolist()
    px0, py0, pz = feet[1].tolist()
    cx, cy, cz = c.tolist()
    cx0, cy0 = cx, cy
    segments = []
    for i, a_plan in enumerate(np.asarray(accelerations, dtype=float).tolist()):
        length = min(dt, (i + 1) * dt - skip)
        if length > 1e-9:
            sub = max(1, int(np.ceil(length / step - 1e-9)))
            # The plan's acceleration less its part across the line.
            along = a_plan[0] * nx + a_plan[1] * ny + a_plan[2] * nz
            a0 = (a_plan[0] - along * nx, a_plan[1] - along * ny, a_plan[2] - along * nz)
            segments.append((a0, length / sub, sub))
    vx, vy, vz = np.asarray(v0, dtype=float).tolist()
    cs = [(cx, cy, cz)]
    vs = [(vx, vy, vz)]
    acc = []
    for (ax0, ay0, az0), h, sub in segments:
        # a0 + g ẑ.
        wx, wy, wz = ax0 + 0.0, ay0 + 0.0, az0 + g
        for _ in range(sub):
            # c - p, p the rolled contact point.
            dx = cx - (px0 + roll * (cx - cx0))
            dy = cy - (py0 + roll * (cy - cy0))
            dz = cz - pz
            # q = û × (c - p).
            qx = uy * dz - uz * dy
            qy = uz * dx - ux * dz
            qz = ux * dy - uy * dx
            qn = nx * qx + ny * qy + nz * qz
            alpha = -(wx * qx + wy * qy + wz * qz) / qn if abs(qn) > 1e-12 else 0.0
            ax, ay, az = ax0 + alpha * nx, ay0 + alpha * ny, az0 + alpha * nz
            vx, vy, vz = vx + h * ax, vy + h * ay, vz + h * az
            cx, cy, cz = cx + h * vx, cy + h * vy, cz + h * vz
            acc.append((ax, ay, az))
            cs.append((cx, cy, cz))
            vs.append((vx, vy, vz))
    return np.array(cs), np.array(vs), np.array(acc).reshape(-1, 3)


def _shifted(feet: np.ndarray, shift: np.ndarray, terrain_height: Callable | None) -> np.ndarray:
    moved = np.asarray(feet, dtype=float) + shift
    if terrain_height is not None:
        for i in range(len(moved)):
            moved[i, 2] = float(terrain_height(moved[i, 0], moved[i, 1]))
    return moved


def landing_line_offset(
    c_touchdown: np.ndarray,
    v_touchdown: np.ndarray,
    feet: np.ndarray,
    accelerations: np.ndarray,
    dt: float,
    v_target: np.ndarray,
    max_offset: float,
    g: float,
    terrain_height: Callable | None = None,
    skip: float = 0.0,
    foot_radius: float = 0.0,
    step: float = STANCE_STEP,
) -> LandingSolve:
    """The offset e of the landing pair's line across itself (both feet `feet` (2, 3),
    the MPC's contact points, moved by e n̂) whose point-foot stance
    (`point_foot_stance` from the touchdown state, with the plan's stance
    accelerations (m, 3) in samples of `dt` [s], starting `skip` into the first, on
    feet of `foot_radius`, in integration steps of at most `step` [s]) takes off with
    the target's velocity across the line, (ċ(T) - v_target)·n̂ = 0; |e| <=
    `max_offset` [m]. The shifted feet stand on `terrain_height(x, y)` when given. A
    secant iteration from e = 0 (the MPC's footholds)."""
    feet = np.asarray(feet, dtype=float)
    _, n = line_frame(feet)
    target = float(np.asarray(v_target, dtype=float) @ n)

    def residual(e: float) -> tuple[float, np.ndarray]:
        moved = _shifted(feet, e * n, terrain_height)
        _, vs, _ = point_foot_stance(
            c_touchdown,
            v_touchdown,
            moved,
            accelerations,
            dt,
            g,
            step=step,
            skip=skip,
            foot_radius=foot_radius,
        )
        return float(vs[-1] @ n) - target, vs[-1]

    e0, (r0, v_end) = 0.0, residual(0.0)
    iterations = 1
    best = (abs(r0), e0, v_end)
    e1 = FIRST_PROBE if r0 < 0.0 else -FIRST_PROBE
    converged = abs(r0) <= VELOCITY_TOLERANCE
    while not converged and iterations < MAX_ITERATIONS:
        r1, v1 = residual(e1)
        iterations += 1
        if abs(r1) < best[0]:
            best = (abs(r1), e1, v1)
        if abs(r1) <= VELOCITY_TOLERANCE:
            converged = True
            break
        if r1 == r0:
            break
        e2 = e1 - r1 * (e1 - e0) / (r1 - r0)
        e2 = float(np.clip(e2, -max_offset, max_offset))
        if e2 == e1:  # at the bound, still short of the target
            break
        e0, r0, e1 = e1, r1, e2
    _, e, v_end = best
    moved = _shifted(feet, e * n, terrain_height)
    return LandingSolve(moved, e, n, v_end, converged, iterations)


def impact_velocity_change(
    M: np.ndarray, J_c: np.ndarray, J_com: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """The CoM's velocity change [m/s] in a rigid, sticking impact of the contact points
    whose translational Jacobian is J_c (3k x nv) on a robot with mass matrix M, CoM
    Jacobian J_com (3 x nv) and generalized velocity v before it (passive joints: a
    finite joint torque gives no impulse):

        Δv = -M⁻¹ J_cᵀ (J_c M⁻¹ J_cᵀ)⁻¹ J_c v,   Δċ = J_com Δv.

    The feet's impulse acts at the line, not through the CoM: with the legs' and
    torso's inertia it turns the robot and moves the CoM across the line by more than
    the point mass's force through the CoM would."""
    Minv_JT = np.linalg.solve(M, J_c.T)
    impulse = np.linalg.solve(J_c @ Minv_JT, -(J_c @ v))
    return J_com @ (Minv_JT @ impulse)


def raibert_line_offset(
    feet: np.ndarray,
    v_touchdown: np.ndarray,
    v_plan: np.ndarray,
    stance_time: float,
    gain: float,
    max_offset: float,
) -> tuple[float, np.ndarray]:
    """The capture-point (Raibert) correction of a landing line: e = k (v - v_plan)·n̂ T/2
    across the line of `feet` (2, 3), v the predicted touchdown velocity, v_plan the
    velocity the stance is to leave with (the plan's take-off), T the stance's duration
    [s]; |e| <= `max_offset`. Returns (e [m], n̂)."""
    _, n = line_frame(feet)
    dv = float((np.asarray(v_touchdown, dtype=float) - np.asarray(v_plan, dtype=float)) @ n)
    e = float(np.clip(gain * dv * 0.5 * stance_time, -max_offset, max_offset))
    return e, n
