"""The generic point-mass model of the paper's Sec. 2, numeric and symbolic.

Every function works on numpy arrays of floats, of pydrake symbolic Expressions or of
AutoDiffXd alike (they use only arithmetic), so that the planner, `check` and the tests
share one definition. Shapes: a trailing axis of 3 is (x, y, z) in the world frame W.
"""

from __future__ import annotations

import numpy as np

# Gravity g in the world frame [m/s²].
GRAVITY = np.array([0.0, 0.0, -9.81])


def grf_eq1(mass: float, com_acceleration: np.ndarray) -> np.ndarray:
    """Eq. (1): m c̈ = f + m g, solved for the ground reaction force f [N]."""
    return mass * (np.asarray(com_acceleration) - GRAVITY)


def leg_vector(com_position: np.ndarray, foothold: np.ndarray) -> np.ndarray:
    """The leg r = c - p^f from the foothold to the CoM (Fig. 2) [m]."""
    return np.asarray(com_position) - np.asarray(foothold)


def moment_per_mass(leg: np.ndarray, com_acceleration: np.ndarray) -> np.ndarray:
    """r × f / m = r × (c̈ - g), the lifted variable of the CoP terms (Eq. 5, 12, 13).

    [m²/s²]. Its x and y components times 1/(c̈_z - g_z) are the CoP's offset from the
    foothold across and along (Eq. 12), see `cop_offset_from_moment`."""
    a = np.asarray(leg)
    b = np.asarray(com_acceleration) - GRAVITY
    # np.cross's products and differences, written out (its axis handling cost more
    # than the arithmetic: 2 calls per MPC period); symbolic arrays stay symbolic.
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.result_type(a, b))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def cop_offset_from_moment(moment: np.ndarray, specific_force_z) -> np.ndarray:
    """The CoP offset p^p - p^f in x-y from μ = r × (c̈ - g) and (c̈ - g)_z.

    The force line through the CoM meets the support plane z = p^f_z at
    p^p = c - f r_z / f_z, so (p^p - p^f)_xy f_z / m = (-μ_y, μ_x)."""
    moment = np.asarray(moment)
    return (
        np.stack([-moment[..., 1], moment[..., 0]], axis=-1)
        / np.asarray(specific_force_z)[..., None]
    )


def center_of_pressure(
    com_position: np.ndarray, foothold: np.ndarray, grf: np.ndarray
) -> np.ndarray:
    """The CoP p^p: where the GRF's line through the CoM meets the plane z = p^f_z [m]."""
    r = leg_vector(com_position, foothold)
    grf = np.asarray(grf)
    scale = np.asarray(r[..., 2] / grf[..., 2])
    return np.asarray(com_position) - grf * scale[..., None]


def heading_frame(heading: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit forward and left vectors in x-y of a heading angle ψ [rad] from the x axis."""
    forward = np.array([np.cos(heading), np.sin(heading)])
    left = np.array([-np.sin(heading), np.cos(heading)])
    return forward, left


def rotate_xy(yaw: float, v_xy) -> np.ndarray:
    """R_z(ψ) v in x-y: the horizontal vector `v_xy` turned by the yaw ψ [rad]."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([c * v_xy[0] - s * v_xy[1], s * v_xy[0] + c * v_xy[1]])


def rotation_z(yaw: float) -> np.ndarray:
    """R_z(ψ), the 3 x 3 rotation about z by the yaw ψ [rad]."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
