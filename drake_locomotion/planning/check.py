"""Evaluates every constraint family of the paper on a finished Plan, from the plan's own
arrays (not from the solver's lifted variables), and reports the largest violation of
each. A plan that violates a family beyond the tolerance is reported as such, whatever
the solver said.

Units: meters for positions, leg length, step length, CoP offsets, terrain and obstacle
clearance; m/s for velocities; m/s² for accelerations; m²/s² for the support-line
moment (r × f)·r̂_trot / m. Eq. (11), a foothold fixed over its step, holds by
construction (one foothold per step in the program and in the Plan).
"""

from __future__ import annotations

import numpy as np

from drake_locomotion.obstacles import clearance_eq16
from drake_locomotion.planning.constraints import supporting_feet
from drake_locomotion.planning.plan import Plan
from drake_locomotion.planning.problem import ProblemSpec
from drake_locomotion.point_mass import GRAVITY, heading_frame

# A plan is feasible when every family is within this [family units].
TOLERANCE = 1e-6


def _box(value, lo, hi):
    return np.maximum(np.maximum(lo - value, value - hi), 0.0)


def _max(x) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.nanmax(x)) if x.size else 0.0


def check_plan(plan: Plan, spec: ProblemSpec) -> dict[str, float]:
    """Largest violation per constraint family (0 where it holds)."""
    r = spec.robot
    T = plan.dt
    c, v, a = plan.com_position, plan.com_velocity, plan.com_acceleration
    p = plan.footholds
    stance = plan.stance
    G = -GRAVITY[2]
    out: dict[str, float] = {}

    out["dynamics"] = max(
        _max(np.abs(c[1:] - (c[:-1] + T * v[:-1] + 0.5 * T * T * a))),
        _max(np.abs(v[1:] - (v[:-1] + T * a))),
    )
    out["initial_state"] = max(
        _max(np.abs(c[0] - spec.initial_position)), _max(np.abs(v[0] - spec.initial_velocity))
    )
    amax = r.com_acceleration_max
    out["acceleration_eq8"] = max(
        _max(_box(a[stance], -amax, amax)),
        _max(np.abs(a[~stance] - GRAVITY)),
    )
    out["unilateral_contact"] = _max(np.maximum(-(a[stance, 2] + G), 0.0))
    mu = r.friction_coefficient
    if mu > 0:
        fz = a[stance, 2] + G
        out["friction"] = _max(np.maximum(np.abs(a[stance, :2]) - mu * fz[:, None], 0.0))
    else:
        out["friction"] = 0.0

    knots = spec.schedule.stance_knots()
    kk = np.array([k for k, _ in knots], dtype=int)
    jj = np.array([j for _, j in knots], dtype=int)
    height = c[kk, 2] - p[jj, 2]
    out["com_bounds_eq8"] = max(
        _max(_box(v[1:, :2], -r.com_speed_max, r.com_speed_max)),
        _max(_box(height, r.com_height_min, r.com_height_max)),
    )
    legs = np.linalg.norm(c[kk] - p[jj], axis=1)
    out["leg_length_eq9"] = _max(_box(legs, r.leg_length_min, r.leg_length_max))

    step_viol = []
    prev = spec.previous_foothold
    for j in range(len(p)):
        base = p[j - 1] if j > 0 else prev
        if base is None:
            continue
        e_f, e_l = heading_frame(plan.headings[j])
        d = p[j, :2] - np.asarray(base)[:2]
        step_viol.append(_box(d @ e_f, r.step_forward_min, r.step_forward_max))
        step_viol.append(_box(d @ e_l, r.step_lateral_min, r.step_lateral_max))
    out["step_length_eq10"] = _max(step_viol)

    ks = np.flatnonzero(stance)
    js = plan.step_of_sample[ks]
    leg = c[ks] - p[js]
    s_force = a[ks] - GRAVITY  # f / m
    moment = np.cross(leg, s_force)
    # CoP box, in the form of the program's rows: offset × f_z / (m g) against the box.
    offset_fz = np.stack([-moment[:, 1], moment[:, 0]], axis=1)  # (p^p - p^f)_xy f_z / m
    cop_viol = []
    line_viol = []
    for i, j in enumerate(js):
        e_f, e_l = heading_frame(plan.headings[j])
        fz = s_force[i, 2]
        for e, lo, hi in ((e_f, r.cop_forward_min, r.cop_forward_max), (e_l, r.cop_lateral_min, r.cop_lateral_max)):
            val = offset_fz[i] @ e
            cop_viol.append(max(lo * fz - val, val - hi * fz, 0.0) / G)
        line = plan.support_lines[j]
        n = np.linalg.norm(line)
        if n > 0:
            line_viol.append(abs(moment[i] @ line) / n)
    out["cop_box_eq12"] = _max(cop_viol)
    out["support_line_eq13"] = _max(line_viol)

    terrain = spec.terrain
    feet_xy = supporting_feet(p, plan.support_lines)[..., :2]
    mean_height = 0.5 * (
        terrain.height(feet_xy[:, 0, 0], feet_xy[:, 0, 1]) + terrain.height(feet_xy[:, 1, 0], feet_xy[:, 1, 1])
    )
    out["terrain_eq15"] = _max(np.abs(p[:, 2] - mean_height))

    clear = []
    feet = supporting_feet(p, plan.support_lines).reshape(-1, 3)
    for ob in spec.obstacles:
        clear.append(np.maximum(-clearance_eq16(ob, c[1:]), 0.0))
        if ob.kind == "vertical":
            clear.append(np.maximum(-clearance_eq16(ob, p), 0.0))
            clear.append(np.maximum(-clearance_eq16(ob, feet), 0.0))
    out["obstacles_eq16_17"] = _max(np.concatenate(clear)) if clear else 0.0

    final = []
    if spec.final_velocity_tolerance is not None:
        final.append(_max(_box(v[-1], -spec.final_velocity_tolerance, spec.final_velocity_tolerance)))
    if spec.final_position is not None:
        tol = spec.final_position_tolerance
        final.append(_max(_box(c[-1, :2] - spec.final_position, -tol, tol)))
    out["final_boxes_eq18_19"] = max(final) if final else 0.0
    if spec.fixed_first_foothold is not None:
        out["fixed_foothold_eq11"] = _max(np.abs(p[0] - spec.fixed_first_foothold))
    return out


def smallest_obstacle_clearance(com_positions, footholds, obstacles) -> float:
    """Smallest margin |q - P| - (r_obs + r_sec) of Eq. (16-17) over CoM positions
    (M, 3) and footholds (K, 3) [m] (pass the feet too to include them); inf without
    obstacles."""
    com_positions = np.asarray(com_positions, dtype=float).reshape(-1, 3)
    footholds = np.asarray(footholds, dtype=float).reshape(-1, 3)
    best = np.inf
    for ob in obstacles:
        best = min(best, float(np.min(clearance_eq16(ob, com_positions), initial=np.inf)))
        if ob.kind == "vertical":
            best = min(best, float(np.min(clearance_eq16(ob, footholds), initial=np.inf)))
    return best


def is_feasible(violations: dict[str, float], tolerance: float = TOLERANCE) -> bool:
    return all(value <= tolerance for value in violations.values())
