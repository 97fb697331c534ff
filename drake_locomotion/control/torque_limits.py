"""A swing leg's joint torques kept within a fraction ρ of their effort limits before
the controller's clip (`QuadrupedController` step 7), so that the clip never cuts them:
the leg's task-space force F (the foot's PD) is scaled by the largest α in [0, 1] with
|b + α Jᵀ F| <= ρ u_max on each of its joints, b the leg's torque without F (gravity
compensation and joint damping): the foot is pulled the same way, less hard.

ρ = `ControllerGains.torque_limit_fraction` (1: off). It acts only on a tick whose
swing torque would pass ρ u_max; below it the torques are bit for bit those without it.
The stance legs' torques are the stance QP's (`whole_body_qp.StanceQp`), whose rows hold
them within u_max itself.
"""

from __future__ import annotations

import numpy as np


def swing_force_scale(bias: np.ndarray, torque: np.ndarray, limit: np.ndarray) -> float:
    """The largest α in [0, 1] with |bias + α torque| <= limit on every joint (0 when
    the bias alone passes a limit), all per joint of one leg [N·m]."""
    bias, torque, limit = bias.tolist(), torque.tolist(), limit.tolist()
    # In floats (numpy's elementwise sum and abs, to the bit).
    if all(abs(b + u) <= lim for b, u, lim in zip(bias, torque, limit)):
        return 1.0
    alpha = 1.0
    for b, u, lim in zip(bias, torque, limit):
        if abs(b + u) <= lim:
            continue
        if abs(b) >= lim or u == 0.0:
            return 0.0
        # b + α u reaches the limit on u's side.
        alpha = min(alpha, (np.copysign(lim, u) - b) / u)
    return float(min(max(alpha, 0.0), 1.0))


def limit_swing_forces(F, tau, J, swing, leg_cols, effort_v, fraction: float) -> None:
    """Scales each swing leg's task-space force in F (12) in place by `swing_force_scale`
    against `fraction` of its joints' effort limits, `tau` (nv) holding the torques
    without F and J (12 x nv) the feet's Jacobians."""
    for leg in swing:
        rows = slice(3 * leg, 3 * leg + 3)
        cols = leg_cols[leg]
        torque = J[rows][:, cols].T @ F[rows]
        alpha = swing_force_scale(tau[cols], torque, fraction * effort_v[cols])
        if alpha < 1.0:
            F[rows] *= alpha
