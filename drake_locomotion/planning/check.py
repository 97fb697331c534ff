"""Evaluates every constraint family of the paper on a finished Plan, from the plan's own
arrays (not from the solver's lifted variables), and reports the largest violation of
each. A plan that violates a family beyond the tolerance is reported as such, whatever
the solver said.

Units: meters for positions, leg length, step length, CoP offsets, terrain and obstacle
clearance; m/s for velocities; m/s² for accelerations; m²/s² for the support-line
moment (r × f)·r̂_trot / m. Eq. (11), a foothold fixed over its step, holds by
construction (one foothold per step in the program and in the Plan).

Eq. (12-13) are checked at both ends of every stance sample (the CoM at the sample's
start and end knots, with the sample's constant acceleration), against the line through
the two supporting feet at their terrain heights; the friction pyramid about the terrain
normal under the pair. A NaN anywhere in a family is a violation (inf).

Every family is evaluated at the plan's own sample intervals, the differences of its
knot times (free timing: each phase's chosen interval), and with free timing the
chosen durations are checked against their bounds ("timing").
"""

from __future__ import annotations

import numpy as np

from drake_locomotion.obstacles import clearance_eq16
from drake_locomotion.planning import leg_rows, takeoff_rows
from drake_locomotion.planning.constraints import friction_frames, pair_pieces, supporting_feet
from drake_locomotion.planning.plan import Plan
from drake_locomotion.planning.problem import ProblemSpec
from drake_locomotion.point_mass import GRAVITY, heading_frame
from drake_locomotion.torso import box_clearance, tube_margins

# A plan is feasible when every family is within this [family units].
TOLERANCE = 1e-6


def _box(value, lo, hi):
    return np.maximum(np.maximum(lo - value, value - hi), 0.0)


def _max(x) -> float:
    """The largest entry; a NaN anywhere is a violation (inf), not a value to skip."""
    x = np.asarray(x, dtype=float)
    if not x.size:
        return 0.0
    if np.isnan(x).any():
        return float("inf")
    return float(np.max(x))


def support_feet_3d(footholds: np.ndarray, support_lines: np.ndarray, terrain) -> np.ndarray:
    """The two supporting feet of each step on the terrain, shape (S, 2, 3) [m]: x-y at
    p^f ± r_xy / 2, z the terrain height there (so the line between them is not
    horizontal on a slope, or across a step's edge)."""
    feet = supporting_feet(np.asarray(footholds, dtype=float), support_lines).copy()
    feet[..., 2] = terrain.height(feet[..., 0], feet[..., 1])
    return feet


def normals_under_feet(feet: np.ndarray, terrain) -> np.ndarray:
    """The terrain normal under each step's supporting pair (the mean of the two feet's
    unit normals, renormalized), shape (S, 3) [-]."""
    n = terrain.normal(feet[..., 0], feet[..., 1]).sum(axis=1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def sample_intervals(plan: Plan):
    """The interval of every sample [s]: the plan's T where its knots are evenly spaced
    at T (fixed timing), else the differences of its knot times, shape (N, 1)."""
    t = np.asarray(plan.times, dtype=float)
    if abs(t[-1] - t[0] - plan.num_samples * plan.dt) <= 1e-9 * max(1.0, abs(t[-1])):
        return plan.dt
    return np.diff(t)[:, None]


def stance_knots_of_plan(plan: Plan) -> list[tuple[int, int]]:
    """(knot k, step j) for every knot at which step j supports, from the plan's own
    samples: the start knot of each of its stance samples and the end knot of the last
    (`gait.Schedule.stance_knots` of the plan's schedule)."""
    out = []
    sos = np.asarray(plan.step_of_sample, dtype=int)
    for j in range(len(plan.footholds)):
        ks = np.flatnonzero(sos == j)
        if ks.size:
            out += [(int(k), j) for k in range(ks[0], ks[-1] + 2)]
    return out


def moments_within_samples(plan: Plan, tau: float):
    """At the fraction `tau` in [0, 1] of every stance sample k on step j: the CoM
    c(t_k + τT) = c_k + ċ_k τT + ½ c̈_k (τT)², the specific force s = c̈_k - g (constant
    over the sample) and the moment per unit mass μ(τ) = (c(τ) - p^f_j) × s.

    Returns (stance sample indices, their steps, c(τ), s, μ(τ))."""
    ks = np.flatnonzero(plan.stance)
    js = plan.step_of_sample[ks]
    T = sample_intervals(plan)
    t = tau * (T if np.isscalar(T) else T[ks])
    a = plan.com_acceleration[ks]
    c = plan.com_position[ks] + plan.com_velocity[ks] * t + 0.5 * a * t * t
    s = a - GRAVITY
    return ks, js, c, s, np.cross(c - plan.footholds[js], s)


def _cop_violations(plan: Plan, spec: ProblemSpec, tau: float):
    """Per stance sample at fraction `tau`: the CoP box violation of Eq. (12) in the
    program's form (offset × f_z / (m g) against the box) [m], the support-line moment
    |μ · r_trot| / |r_xy| about the line through the two feet in 3-D beyond the strip
    w (c̈_z + g) (Eq. 13; w per sample, `ProblemSpec.strip_half_widths`) [m²/s²], and
    the CoP's distance from that line, |μ · r_trot| / (|r_xy| (c̈_z + g)) [m] (NaN with
    no line)."""
    r = spec.robot
    G = -GRAVITY[2]
    ks, js, _, s, moment = moments_within_samples(plan, tau)
    widths = spec.strip_half_widths(ks)
    feet = support_feet_3d(plan.footholds, plan.support_lines, spec.terrain)
    lines = feet[:, 0] - feet[:, 1]
    offset_fz = np.stack([-moment[:, 1], moment[:, 0]], axis=1)  # (p^p - p^f)_xy f_z / m
    box = np.zeros(len(js))
    line = np.zeros(len(js))
    distance = np.full(len(js), np.nan)
    for i, j in enumerate(js):
        e_f, e_l = heading_frame(plan.headings[j])
        fz = s[i, 2]
        worst = 0.0
        for e, lo, hi in (
            (e_f, r.cop_forward_min, r.cop_forward_max),
            (e_l, r.cop_lateral_min, r.cop_lateral_max),
        ):
            val = offset_fz[i] @ e
            worst = np.maximum(worst, np.maximum(lo * fz - val, val - hi * fz))  # NaN stays NaN
        box[i] = worst / G
        if np.linalg.norm(plan.support_lines[j]) > 0:
            # Normalized by the line's horizontal length, as the program's rows.
            moment_about_line = abs(moment[i] @ lines[j]) / np.linalg.norm(lines[j, :2])
            line[i] = np.maximum(moment_about_line - widths[i] * fz, 0.0)
            distance[i] = moment_about_line / fz if fz > 0 else np.inf
    return box, line, distance


def _mean_line_violation(plan: Plan, spec: ProblemSpec) -> float:
    """The largest |½ (μ_i + μ⁺_i) · r_trot| / |r_xy| beyond w̄ (c̈_z + g) over the
    samples with a mean row (`ProblemSpec.strip_mean_half_widths`) [m²/s²], 0 without."""
    ks, js, _, s, start = moments_within_samples(plan, 0.0)
    end = moments_within_samples(plan, 1.0)[4]
    widths = spec.strip_mean_half_widths(ks)
    feet = support_feet_3d(plan.footholds, plan.support_lines, spec.terrain)
    lines = feet[:, 0] - feet[:, 1]
    worst = [0.0]
    for i, j in enumerate(js):
        n = np.linalg.norm(lines[j, :2])
        if np.isnan(widths[i]) or n == 0:
            continue
        mean = abs(0.5 * (start[i] + end[i]) @ lines[j]) / n
        worst.append(max(mean - widths[i] * s[i, 2], 0.0))
    return _max(worst)


def cop_line_and_box_at(plan: Plan, spec: ProblemSpec, tau: float) -> tuple[float, float]:
    """The largest CoP distance from the support line [m] and the largest CoP box
    violation [m] at the fraction `tau` of every stance sample (0: its start knot, 1: its
    end knot, 0.5: its midpoint, a diagnostic between the knots)."""
    box, _, distance = _cop_violations(plan, spec, tau)
    d = distance[~np.isnan(distance)] if distance.size else distance
    return (float(np.max(d)) if d.size else 0.0), _max(box)


def check_plan(plan: Plan, spec: ProblemSpec) -> dict[str, float]:
    """Largest violation per constraint family (0 where it holds)."""
    r = spec.robot
    T = sample_intervals(plan)
    c, v, a = plan.com_position, plan.com_velocity, plan.com_acceleration
    p = plan.footholds
    stance = plan.stance
    G = -GRAVITY[2]
    out: dict[str, float] = {}

    # c̈ is the contact's part; a known extra acceleration (an MPC's push estimate)
    # moves the CoM too (constraints.add_dynamics).
    e = np.zeros(3) if spec.external_acceleration is None else spec.external_acceleration
    out["dynamics"] = max(
        _max(np.abs(c[1:] - (c[:-1] + T * v[:-1] + 0.5 * T * T * (a + e)))),
        _max(np.abs(v[1:] - (v[:-1] + T * (a + e)))),
    )
    out["initial_state"] = max(
        _max(np.abs(c[0] - spec.initial_position)), _max(np.abs(v[0] - spec.initial_velocity))
    )
    amax = r.com_acceleration_max
    # Eq. (8)'s c̈_z upper bound per sample: a_leg on the take-off stances with the
    # rows' acceleration_eq8 (constraints.acceleration_bounds_eq8), else a_max.
    hi = np.full((len(a), 3), amax)
    upper = takeoff_rows.takeoff_upper_eq8(spec)
    if upper is not None and len(upper) == len(a):
        hi[:, 2] = np.where(np.isfinite(upper), upper, amax)
    out["acceleration_eq8"] = max(
        _max(_box(a[stance], -amax, hi[stance])),
        _max(np.abs(a[~stance] - GRAVITY)),
    )
    out["unilateral_contact"] = _max(np.maximum(-(a[stance, 2] + G), 0.0))
    mu = r.friction_coefficient
    if mu > 0:
        # About the terrain normal under the supporting pair, in the frame of the
        # program's pyramid (constraints.friction_frames), at the plan's own feet.
        feet = support_feet_3d(p, plan.support_lines, spec.terrain)
        frames = friction_frames(spec, normals_under_feet(feet, spec.terrain))
        s = a[stance] - GRAVITY
        local = np.einsum("kij,kj->ki", frames[plan.step_of_sample[stance]], s)
        out["friction"] = _max(np.maximum(np.abs(local[:, :2]) - mu * local[:, 2:3], 0.0))
    else:
        out["friction"] = 0.0

    knots = stance_knots_of_plan(plan)
    kk = np.array([k for k, _ in knots], dtype=int)
    jj = np.array([j for _, j in knots], dtype=int)
    height = c[kk, 2] - p[jj, 2]
    out["com_bounds_eq8"] = max(
        _max(_box(v[1:, :2], -r.com_speed_max, r.com_speed_max)),
        _max(_box(height, r.com_height_min, r.com_height_max)),
    )
    # From d_j below the foothold for a pair on two levels (leg_rows; 0 on one level).
    shifts = leg_rows.pair_leg_shifts(spec, pair_pieces)
    legs = np.linalg.norm(leg_rows.leg_vector(c[kk], p[jj], shifts[jj]), axis=1)
    out["leg_length_eq9"] = _max(_box(legs, r.leg_length_min, r.leg_length_max))
    if spec.takeoff_rows is not None:
        out.update(takeoff_rows.takeoff_violations(plan, spec))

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

    # Eq. (12-13) at both ends of every stance sample (its start knot with its c̈, and
    # its end knot with the same c̈); the mid-sample is a diagnostic (`cop_diagnostics`).
    box_start, line_start, _ = _cop_violations(plan, spec, 0.0)
    box_end, line_end, _ = _cop_violations(plan, spec, 1.0)
    out["cop_box_eq12"] = max(_max(box_start), _max(box_end))
    out["support_line_eq13"] = max(
        _max(line_start), _max(line_end), _mean_line_violation(plan, spec)
    )

    terrain = spec.terrain
    feet_xy = supporting_feet(p, plan.support_lines)[..., :2]
    mean_height = 0.5 * (
        terrain.height(feet_xy[:, 0, 0], feet_xy[:, 0, 1])
        + terrain.height(feet_xy[:, 1, 0], feet_xy[:, 1, 1])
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
    if spec.torso is not None:
        out["torso_obstacles_eq16"] = torso_violation(plan, spec)

    final = []
    if spec.final_velocity_tolerance is not None:
        final.append(
            _max(_box(v[-1], -spec.final_velocity_tolerance, spec.final_velocity_tolerance))
        )
    if spec.final_position is not None:
        tol = spec.final_position_tolerance
        final.append(_max(_box(c[-1, :2] - spec.final_position, -tol, tol)))
    out["final_boxes_eq18_19"] = max(final) if final else 0.0
    if spec.fixed_first_foothold is not None:
        out["fixed_foothold_eq11"] = _max(np.abs(p[0] - spec.fixed_first_foothold))
    if spec.schedule.is_timed:
        out["timing"] = timing_violation(plan, spec)
    return out


def torso_clearances(plan: Plan, spec: ProblemSpec) -> np.ndarray:
    """Per obstacle and knot k = 1..N, the exact clearance of the torso box (from the
    cylinder's axis to the box's cross-section, minus r_obs + r_sec and the MPC's
    tube margin at the knot, `torso.tube_margins`), with the knot's heading from the
    plan's own steps, shape (len(obstacles), N) [m]."""
    sos = np.asarray(plan.step_of_sample, dtype=int)
    last = np.maximum.accumulate(np.where(sos >= 0, sos, 0))
    headings = np.asarray(plan.headings, dtype=float)[last]
    c = plan.com_position[1:]
    t = np.asarray(plan.times, dtype=float)[1:]
    rows = [
        box_clearance(spec.torso, ob, c, headings) - tube_margins(spec.torso, ob, t)
        for ob in spec.obstacles
    ]
    return np.array(rows).reshape(len(spec.obstacles), len(c))


def torso_violation(plan: Plan, spec: ProblemSpec) -> float:
    """Largest intrusion of an obstacle's clearance radius into the torso box over the
    knots [m] (0 when every knot is clear)."""
    return _max(np.maximum(-torso_clearances(plan, spec), 0.0))


def step_durations(plan: Plan) -> tuple[np.ndarray, np.ndarray]:
    """Each step's stance duration and the aerial duration after it, from the plan's
    knot times, shape (S,) each [s]."""
    t = np.asarray(plan.times, dtype=float)
    sos = np.asarray(plan.step_of_sample, dtype=int)
    S = len(plan.footholds)
    stance, aerial = np.zeros(S), np.zeros(S)
    for j in range(S):
        ks = np.flatnonzero(sos == j)
        if not ks.size:
            continue
        stance[j] = t[ks[-1] + 1] - t[ks[0]]
        nxt = np.flatnonzero(sos == j + 1)
        if nxt.size:
            aerial[j] = t[nxt[0]] - t[ks[-1] + 1]
    return stance, aerial


def timing_violation(plan: Plan, spec: ProblemSpec) -> float:
    """How far a free phase's duration, read from the plan's knot times, is outside its
    bounds n [h_min, h_max] (an aerial phase the Plan left out counts as 0 s) [s]."""
    stance, aerial = step_durations(plan)
    viol = []
    for ph in spec.schedule.free_phases:
        d = (aerial if ph.aerial else stance)[ph.step]
        n = ph.num_samples
        viol.append(_box(d, n * ph.interval_min - 1e-12, n * ph.interval_max + 1e-12))
    return _max(viol)


def cop_diagnostics(plan: Plan, spec: ProblemSpec) -> dict[str, float]:
    """How far the CoP leaves the support line and the CoP box at the start, the middle
    and the end of the stance samples [m] (the program holds the ends; between them the
    CoP follows a parabola in time, see `cop_line_and_box_at`)."""
    out = {}
    for where, tau in (("start", 0.0), ("mid", 0.5), ("end", 1.0)):
        line, box = cop_line_and_box_at(plan, spec, tau)
        out[f"cop_off_line_{where}"] = line
        out[f"cop_box_excess_{where}"] = box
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
