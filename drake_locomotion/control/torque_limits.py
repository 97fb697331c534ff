"""The joint torques kept within a fraction of their effort limits before the
controller's clip (`QuadrupedController` step 7), so that the clip never acts:

- a swing leg's task-space force F (the foot's PD) is scaled by the largest α in [0, 1]
  with |b + α Jᵀ F| <= ρ u_max on each of its joints, b the leg's torque without F
  (gravity compensation and joint damping): the foot is pulled the same way, less hard;
- the stance QP (`whole_body_qp.StanceQp`), whose torque rows hold |b - J_Cᵀ f| <=
  u_max, is solved again with the limits ρ u_max when its forces use more than that.

ρ = `ControllerGains.torque_limit_fraction` (1: off). Both act only on a tick whose
torque would pass ρ u_max; below it the torques are bit for bit those without them.
"""

from __future__ import annotations

import numpy as np


def swing_force_scale(bias: np.ndarray, torque: np.ndarray, limit: np.ndarray) -> float:
    """The largest α in [0, 1] with |bias + α torque| <= limit on every joint (0 when
    the bias alone passes a limit), all per joint of one leg [N·m]."""
    total = bias + torque
    if (np.abs(total) <= limit).all():
        return 1.0
    alpha = 1.0
    for b, u, lim in zip(bias.tolist(), torque.tolist(), limit.tolist()):
        if abs(b + u) <= lim:
            continue
        if abs(b) >= lim or u == 0.0:
            return 0.0
        # b + α u reaches the limit on u's side.
        alpha = min(alpha, (np.copysign(lim, u) - b) / u)
    return float(min(max(alpha, 0.0), 1.0))


def stance_torques(forces: np.ndarray, jacobians: np.ndarray, bias: np.ndarray) -> np.ndarray:
    """Per stance leg (n, m): u_i = b_i - J_iᵀ f_i for forces (n, 3), Jacobians (n, 3, m)
    and biases (n, m) [N·m]."""
    return bias - np.einsum("ni,nij->nj", forces, jacobians)


def over_fraction(torques: np.ndarray, effort: np.ndarray, fraction: float) -> bool:
    """Whether a torque uses more than `fraction` of its effort limit."""
    return bool((np.abs(torques) > fraction * effort).any())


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
