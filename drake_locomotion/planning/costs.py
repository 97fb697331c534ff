"""One function per cost term of the paper (Eq. 3-6), each a Drake QuadraticCost over
the lifted variables, integrated over time with the rectangle rule (weight × T).

With free timing (scenario.StepTiming) the terms keep the weight T of the nominal
sample interval, so that they stay quadratic (h ||·||² would be cubic): a program whose
intervals sit at T costs exactly what the fixed-timing one does. Time enters through the
dynamics (the velocity tracked is distance over the chosen time) and through the
duration term ω_T Σ n_f h_f (`add_duration_cost`), linear in h."""

from __future__ import annotations

import numpy as np
from pydrake.solvers import MathematicalProgram

from drake_locomotion.point_mass import GRAVITY, heading_frame


def velocity_tracking_hessian(spec, k: int) -> np.ndarray:
    """The 3x3 weight of Eq. (4)'s velocity term at knot k+1: forward and lateral along
    the heading of the step in progress, vertical along z [s/m²]."""
    w = spec.weights
    j = spec.schedule.last_step_of_sample[k]
    e_f, e_l = heading_frame(spec.headings[j])
    ef = np.array([e_f[0], e_f[1], 0.0])
    el = np.array([e_l[0], e_l[1], 0.0])
    ez = np.array([0.0, 0.0, 1.0])
    return (
        w.forward_velocity * np.outer(ef, ef)
        + w.lateral_velocity * np.outer(el, el)
        + w.vertical_velocity * np.outer(ez, ez)
    )


def add_velocity_cost_eq4(prog: MathematicalProgram, x, spec):
    """Eq. (4), velocity part: Σ_k T (ċ_k - ṽ_k)ᵀ W_k (ċ_k - ṽ_k), k = 1..N, with W_k the
    forward/lateral/vertical weights in the heading frame and ṽ_k the reference (the
    desired speed along the heading, or the vector field's sequence, Eq. 25).

    One binding per knot, so the MPC updates ṽ_k with UpdateCoefficients. With free
    timing, the knots that end a sample of a free aerial phase are left out
    (`_in_free_flight`)."""
    skip = _in_free_flight(spec)
    return [
        prog.AddQuadraticCost(*velocity_cost_coefficients(spec, k), x.v[k + 1], is_convex=True)
        for k in range(x.num_samples)
        if not skip[k]
    ]


def _in_free_flight(spec) -> np.ndarray:
    """Per sample: whether it belongs to a free aerial phase. The knot terms at its end
    are left out of Eq. (4) and (6): their weight would be the chosen interval h, a
    cubic term, and at the nominal T a step whose flight shrinks to nothing would still
    pay for knots that no longer exist, so a walking step would cost more with a
    zero-length flight than without one. Left out, a flight of length zero costs exactly
    what the walking step costs; a flight is paid for through its stance samples."""
    out = np.zeros(spec.schedule.num_samples, dtype=bool)
    for phase in spec.schedule.free_phases:
        if phase.aerial:
            out[phase.first : phase.end] = True
    return out


def velocity_cost_coefficients(spec, k: int):
    """(Q, b, c) of Eq. (4)'s velocity term at knot k+1: ½ vᵀQv + bᵀv + c."""
    T = spec.schedule.dt
    W = velocity_tracking_hessian(spec, k)
    ref = spec.reference_velocity[k]
    return 2 * T * W, -2 * T * W @ ref, T * ref @ W @ ref


def velocity_cost_all(spec):
    """`velocity_cost_coefficients` for every knot at once: Q (N, 3, 3), b (N, 3),
    c (N,) (the MPC's update of Eq. 4 at every control period)."""
    T = spec.schedule.dt
    N = len(spec.reference_velocity)
    steps = np.asarray(spec.schedule.last_step_of_sample[:N], dtype=int)
    W_step = np.array([velocity_tracking_hessian(spec, int(k)) for k in _first_knot_of_each(steps)])
    W = W_step[np.unique(steps, return_inverse=True)[1]]
    ref = np.asarray(spec.reference_velocity, dtype=float)
    Wr = np.einsum("kij,kj->ki", W, ref)
    return 2 * T * W, -2 * T * Wr, T * np.einsum("ki,ki->k", ref, Wr)


def _first_knot_of_each(steps: np.ndarray) -> np.ndarray:
    """The first index of each distinct value of `steps`, in sorted order of values."""
    _values, first = np.unique(steps, return_index=True)
    return first


def add_terminal_cost(prog: MathematicalProgram, x, spec):
    """MPC only (beyond the paper): ω_F ||c_N,xy - c̃_xy||², pulling the end of the
    horizon toward the long-term path's point one horizon ahead of the CoM's projection,
    so the robot also closes the along-path gap that Eq. (22-25) leaves open."""
    if spec.terminal_position is None:
        return []
    return [prog.AddQuadraticCost(*terminal_cost_coefficients(spec), x.c[-1, :2], is_convex=True)]


def terminal_cost_coefficients(spec):
    w = spec.terminal_weight
    p = np.asarray(spec.terminal_position, dtype=float)[:2]
    return 2 * w * np.eye(2), -2 * w * p, w * p @ p


def add_capture_cost_eq4(prog: MathematicalProgram, x, spec):
    """MPC only (beyond the paper), an extension of Eq. (4)'s lateral velocity term to
    the horizon's end: ω_ξ (e_lᵀ (ξ_N - p^f_S))², the lateral part (e_l across the
    heading of the last step) of the divergent component of motion
    ξ_N = c_N + ċ_N / ω, ω = sqrt(g / r̃^z), against the horizon's last foothold.

    A CoM whose ξ lies on the support's line of the last step comes to rest over it (the
    linear inverted pendulum); one whose ξ lies beyond it keeps diverging sideways,
    which the 3-step horizon can otherwise leave to the steps after it, planning a
    lateral drift on that Eq. (10)'s lateral box does not let the footholds follow.
    Like the terminal pull, a weight on the end state, not integrated over time. Fixed
    numbers per structure (the heading, ω), so nothing is written per period. None with
    a zero weight, or without footholds.

    With a dead band b = spec.capture_dead_band > 0, ω_ξ s² on the slack s = x.s of
    the rows s >= d - b, s >= -d - b, s >= 0 (d = e_lᵀ (ξ_N - p^f_S)), so at the optimum
    s = max(0, |d| - b): an offset the step after the horizon can still catch costs
    nothing. Returns the cost and, with a dead band, the rows' binding."""
    w = spec.capture_weight
    if w == 0 or x.num_steps == 0:
        return []
    a = _capture_row(spec)
    vars_ = np.concatenate([x.c[-1, :2], x.v[-1, :2], x.p[-1, :2]])
    if not x.s.size:
        Q = 2 * w * np.outer(a, a)
        return [prog.AddQuadraticCost(Q, np.zeros(6), 0.0, vars_, is_convex=True)]
    b = spec.capture_dead_band
    A = np.zeros((3, 7))
    A[0, :6], A[1, :6], A[:, 6] = a, -a, [-1.0, -1.0, 1.0]
    rows = prog.AddLinearConstraint(A, [-np.inf, -np.inf, 0.0], [b, b, np.inf], [*vars_, x.s[0]])
    cost = prog.AddQuadraticCost(2 * w * np.eye(1), np.zeros(1), 0.0, x.s, is_convex=True)
    return [cost, rows]


def capture_has_dead_band(spec, num_steps: int) -> bool:
    """Whether `add_capture_cost_eq4` needs its slack variable (formulation.Variables.s)."""
    return spec.capture_weight > 0 and spec.capture_dead_band > 0 and num_steps > 0


def _capture_row_of(heading: float, com_height: float) -> np.ndarray:
    """a with d = aᵀ (c_N,xy, ċ_N,xy, p^f_S,xy) = e_lᵀ (ξ_N - p^f_S) of Eq. (4)'s capture
    extension, e_l across `heading` [rad], ω = sqrt(g / `com_height`)."""
    omega = np.sqrt(-GRAVITY[2] / com_height)
    _e_f, e_l = heading_frame(heading)
    return np.concatenate([e_l, e_l / omega, -e_l])


def _capture_row(spec) -> np.ndarray:
    """`_capture_row_of` across the last step's heading at the nominal CoM height r̃^z."""
    return _capture_row_of(spec.headings[-1], spec.robot.nominal_com_height)


def capture_slack_guess(spec, c_end, v_end, p_last) -> float:
    """max(0, |d| - b) of `add_capture_cost_eq4` at a guessed end state and last
    foothold: the slack's value at the guess (feasible for its rows)."""
    d = _capture_row(spec) @ np.concatenate([c_end[:2], v_end[:2], p_last[:2]])
    return max(0.0, abs(float(d)) - spec.capture_dead_band)


def capture_offset_eq4(plan, heading: float, com_height: float) -> float:
    """e_lᵀ (ξ_N - p^f_S) of `add_capture_cost_eq4` on a solved horizon `plan`, across
    `heading` [rad], with ω from the nominal CoM height `com_height` [m] -> [m]."""
    end = (plan.com_position[-1, :2], plan.com_velocity[-1, :2], plan.footholds[-1, :2])
    return float(_capture_row_of(heading, com_height) @ np.concatenate(end))


def add_acceleration_cost_eq4(prog: MathematicalProgram, x, spec):
    """Eq. (4), acceleration part: Σ_k ω_a T ||c̈_k||² over stance intervals (aerial
    accelerations are fixed to g); one small binding per interval keeps the Hessian
    sparse for the SQP's QP."""
    T = spec.schedule.dt
    w = spec.weights.acceleration
    if w == 0:
        return []
    Q = 2 * w * T * np.eye(3)
    return [
        prog.AddQuadraticCost(Q, np.zeros(3), x.a[k], is_convex=True)
        for k in np.flatnonzero(spec.schedule.stance)
    ]


def add_cop_cost_eq5(prog: MathematicalProgram, x, spec):
    """Eq. (5): Σ_k ω_p T ||r_k × f_k||² / m² = Σ_k ω_p T ||μ_k||²."""
    T = spec.schedule.dt
    w = spec.weights.cop
    if w == 0:
        return []
    Q = 2 * w * T * np.eye(3)
    return [prog.AddQuadraticCost(Q, np.zeros(3), mu, is_convex=True) for mu in x.mu]


def add_height_cost_eq6(prog: MathematicalProgram, x, spec):
    """Eq. (6): Σ_k ω_z T (r^z_k - r̃^z)², r^z = c_z - p^f_z over every stance knot; over
    an aerial knot the support height is interpolated linearly in time between the
    footholds before and after the flight (knots of a free flight left out, see
    `_in_free_flight`)."""
    T = spec.schedule.dt
    w = spec.weights.com_height
    h = spec.robot.nominal_com_height
    if w == 0:
        return []
    out = []
    steps = spec.schedule.steps
    skip = _in_free_flight(spec)
    for k in range(1, x.num_samples + 1):
        kk = k - 1
        if skip[kk]:
            continue
        j = spec.schedule.step_of_sample[kk]
        if j >= 0:
            coeffs, vars_ = np.array([1.0, -1.0]), [x.c[k, 2], x.p[j, 2]]
        else:
            jl = spec.schedule.last_step_of_sample[kk]
            step = steps[jl]
            if jl + 1 < len(steps):
                alpha = (k - step.stance_end) / max(step.aerial_end - step.stance_end, 1)
                coeffs = np.array([1.0, -(1 - alpha), -alpha])
                vars_ = [x.c[k, 2], x.p[jl, 2], x.p[jl + 1, 2]]
            else:
                coeffs, vars_ = np.array([1.0, -1.0]), [x.c[k, 2], x.p[jl, 2]]
        Q = 2 * w * T * np.outer(coeffs, coeffs)
        b = -2 * w * T * h * coeffs
        out.append(prog.AddQuadraticCost(Q, b, w * T * h * h, vars_, is_convex=True))
    return out


def add_duration_cost(prog: MathematicalProgram, x, spec):
    """Beyond the paper: ω_T Σ_f n_f h_f, each free phase's duration weighted by its
    segment's duration_weight (none with fixed timing, or with every weight zero)."""
    phases = spec.schedule.free_phases
    weights = np.array([f.duration_weight * f.num_samples for f in phases])
    if not phases or not np.any(weights):
        return []
    return [prog.AddLinearCost(weights, 0.0, x.h)]
