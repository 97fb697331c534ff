"""The split of the MPC's net ground reaction force f over the stance feet of the
quadruped (steps 3-4 of `QuadrupedController`): the support-line projection on two
feet, the CoP where f's line of action meets the ground, the weights that put the
resultant there, a zero-sum force difference that carries the attitude moment, and the
friction cone. Points p are contact points (n, 3) [m], c the robot's true CoM [m].
"""

from __future__ import annotations

import numpy as np


def onto_support_line_plane_eq13(f: np.ndarray, p: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Eq. (13) for the true CoM: f without its component normal to the plane through
    the support line p_0 p_1 and c, f - (f·n / n·n) n with n = (p_0 - p_1) × (c - p_1).
    Forces at points of the line then have no moment about the line around c, the one
    moment two point feet cannot balance."""
    (ax, ay, az), (bx, by, bz) = (p[0] - p[1]).tolist(), (c - p[1]).tolist()
    # In floats: numpy's cross and 1-D dot products of 3-vectors (left-to-right sums),
    # to the bit.
    nx, ny, nz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    nn = nx * nx + ny * ny + nz * nz
    if nn < 1e-12:
        return f
    fx, fy, fz = np.asarray(f, dtype=float).tolist()
    s = (fx * nx + fy * ny + fz * nz) / nn
    return np.array([fx - s * nx, fy - s * ny, fz - s * nz])


def zero_moment_point(f: np.ndarray, p: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The CoP at which the resultant f has no moment about c: where f's line of action
    through c meets the feet's mean height z̄, c - f (c_z - z̄) / f_z [m] (below c when
    f_z ≈ 0)."""
    z = float(p[:, 2].mean())
    if f[2] < 1e-6:
        return np.array([c[0], c[1], z])
    return c - f * ((c[2] - z) / f[2])


def line_weights(p: np.ndarray, cop: np.ndarray) -> np.ndarray:
    """Weights (w_a, w_b) of two feet whose resultant acts at the projection of the CoP
    onto the segment between them, s = (cop - p_b)·(p_a - p_b) / |p_a - p_b|² in x-y,
    clipped to [0.05, 0.95]."""
    dx, dy = p[0, 0] - p[1, 0], p[0, 1] - p[1, 1]
    s = ((cop[0] - p[1, 0]) * dx + (cop[1] - p[1, 1]) * dy) / max(dx * dx + dy * dy, 1e-9)
    s = min(max(s, 0.05), 0.95)
    return np.array([s, 1.0 - s])


def area_weights(p: np.ndarray, cop: np.ndarray) -> np.ndarray:
    """Least-norm weights w (Σ w = 1) with Σ w_i p_i = cop in x-y, kept ≥ 0.02 and
    renormalized (two feet: `line_weights`)."""
    n = len(p)
    if n == 1:
        return np.ones(1)
    if n == 2:
        return line_weights(p, cop)
    A = np.vstack([p[:, 0], p[:, 1], np.ones(n)])
    b = np.array([cop[0], cop[1], 1.0])
    w0 = np.full(n, 1.0 / n)
    w = w0 + A.T @ np.linalg.solve(A @ A.T, b - A @ w0)
    w = np.maximum(w, 0.02)
    return w / w.sum()


def moment_difference(r: np.ndarray, M: np.ndarray, regularization: float) -> np.ndarray:
    """Δf (n, 3): the least-norm force difference (Σ Δf_i = 0) whose moment is closest
    to M, min ||Σ r_i × Δf_i - M||² + λ ||Δf||² s.t. Σ Δf_i = 0, λ = `regularization`.

    With r̃_i = r_i - r̄ (a zero-sum force has the same moment about any point):
    Δf_i = m × r̃_i, (Σ (|r̃_i|² I - r̃_i r̃_iᵀ) + λ I) m = M, a 3 x 3 solve. Along a
    two-foot support line Q is singular but for λ: that moment is left out."""
    n = len(r)
    rt = (r - r.sum(axis=0) / n).tolist()
    sxx = syy = szz = sxy = sxz = syz = 0.0
    for x, y, z in rt:
        sxx += x * x
        syy += y * y
        szz += z * z
        sxy += x * y
        sxz += x * z
        syz += y * z
    lam = regularization
    a, b, c = syy + szz + lam, -sxy, -sxz  # Q, symmetric: [[a, b, c], [b, d, e], [c, e, f]]
    d, e, f = sxx + szz + lam, -syz, sxx + syy + lam
    # Q⁻¹ M by the adjugate.
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    D, E, F = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * A + b * B + c * C
    Mx, My, Mz = float(M[0]), float(M[1]), float(M[2])
    mx = (A * Mx + B * My + C * Mz) / det
    my = (B * Mx + D * My + E * Mz) / det
    mz = (C * Mx + E * My + F * Mz) / det
    return np.array([(my * z - mz * y, mz * x - mx * z, mx * y - my * x) for x, y, z in rt])


def friction_clip(
    f: np.ndarray,
    normals: np.ndarray,
    mu: float,
    *,
    min_normal_force: float,
    friction_margin: float,
) -> np.ndarray:
    """Each foot's force (n, 3) [N] with its normal part f_n = f·n raised to at least
    `min_normal_force` [N] and its tangential part scaled down to at most
    `friction_margin` μ f_n (unit contact normals `normals`, (n, 3))."""
    fn_raw = np.einsum("ij,ij->i", f, normals)
    fn = np.maximum(fn_raw, min_normal_force)
    ft = f - fn_raw[:, None] * normals
    norm = np.sqrt(np.einsum("ij,ij->i", ft, ft))
    limit = friction_margin * mu * fn
    scale = np.where(norm > limit, limit / np.maximum(norm, 1e-12), 1.0)
    return fn[:, None] * normals + scale[:, None] * ft


def split_net_force(
    f: np.ndarray,
    M: np.ndarray,
    p: np.ndarray,
    normals: np.ndarray,
    c: np.ndarray,
    mu: float,
    *,
    min_normal_force: float,
    friction_margin: float,
    regularization: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The net force f [N] (projected by Eq. 13 on two feet) and its split over the
    stance feet at contact points p (n, 3) [m] with unit normals `normals`: weights that
    put the resultant at the CoP (`zero_moment_point`), plus the zero-sum difference
    carrying the attitude moment M [N·m] (`moment_difference`), each foot's force
    clipped to the friction cone (`friction_clip`). Returns (f, per-foot forces (n, 3))."""
    if len(p) == 2:
        f = onto_support_line_plane_eq13(f, p, c)
    cop = zero_moment_point(f, p, c)
    weights = line_weights(p, cop) if len(p) == 2 else area_weights(p, cop)
    f_feet = weights[:, None] * f[None, :]
    f_feet += moment_difference(p - c, M, regularization)
    f_feet = friction_clip(
        f_feet,
        normals,
        mu,
        min_normal_force=min_normal_force,
        friction_margin=friction_margin,
    )
    return f, f_feet
