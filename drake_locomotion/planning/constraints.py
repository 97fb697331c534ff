"""One function per constraint family of the paper (Eq. 7-19), each adding its rows to a
MathematicalProgram over the lifted variables of `formulation.Variables`.

Every nonlinear row is quadratic or bilinear in the lifted variables (CoM state c, ċ,
acceleration c̈, footholds p^f and the moment μ = r × (c̈ - g)), and is added as a
Drake QuadraticConstraint; the rest are linear. Functions return their bindings so that
an MPC can update them between solves.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning import leg_rows
from drake_locomotion.planning.height_rows import height_mins_eq8
from drake_locomotion.point_mass import GRAVITY, heading_frame

G = -GRAVITY[2]  # [m/s²]


class _Rows:
    """Accumulates sparse linear rows lb <= A z <= ub over all variables z = x.all, so
    that a family is one binding however long the horizon."""

    def __init__(self):
        self.rows, self.cols, self.vals, self.lb, self.ub = [], [], [], [], []

    def add(self, cols, vals, lo, hi):
        r = len(self.lb)
        self.rows += [r] * len(cols)
        self.cols += list(cols)
        self.vals += list(vals)
        self.lb.append(lo)
        self.ub.append(hi)

    def matrix(self, x):
        return sp.csc_matrix((self.vals, (self.rows, self.cols)), shape=(len(self.lb), x.num_vars))

    def update(self, bindings):
        """Writes new coefficients and bounds into the binding `add_to` made."""
        if bindings:
            A = sp.csc_matrix(
                (self.vals, (self.rows, self.cols)),
                shape=(len(self.lb), bindings[0].evaluator().num_vars()),
            )
            bindings[0].evaluator().UpdateCoefficients(A, np.array(self.lb), np.array(self.ub))

    def add_to(self, prog, x, equality=False):
        if not self.lb:
            return []
        A = self.matrix(x)
        if equality:
            return [prog.AddLinearEqualityConstraint(A, np.array(self.lb), x.all)]
        return [prog.AddLinearConstraint(A, np.array(self.lb), np.array(self.ub), x.all)]


def add_dynamics(prog: MathematicalProgram, x, dt: float, external=None):
    """Exact integration of piecewise-constant c̈ (Eq. 1 and 20):

    c_{k+1} = c_k + T ċ_k + T²/2 (c̈_k + e_k),  ċ_{k+1} = ċ_k + T (c̈_k + e_k),

    with c̈ = f/m + g the contact's part and e a known extra acceleration, (3,) or one
    per sample (N, 3) (an estimated push, the MPC's; 0 by default) [m/s²]. One sparse
    linear equality over all knots, so the program grows linearly with N.
    """
    N = x.num_samples
    rows, cols, vals = [], [], []
    r = 0
    for k in range(N):
        for i in range(3):
            # position row
            rows += [r, r, r, r]
            cols += [x.ic(k + 1, i), x.ic(k, i), x.iv(k, i), x.ia(k, i)]
            vals += [1.0, -1.0, -dt, -0.5 * dt * dt]
            r += 1
            # velocity row
            rows += [r, r, r]
            cols += [x.iv(k + 1, i), x.iv(k, i), x.ia(k, i)]
            vals += [1.0, -1.0, -dt]
            r += 1
    A = sp.csc_matrix((vals, (rows, cols)), shape=(r, x.num_vars))
    return [prog.AddLinearEqualityConstraint(A, dynamics_rhs(N, dt, external), x.all)]


def dynamics_rhs(num_samples: int, dt: float, external=None) -> np.ndarray:
    """The right-hand side of `add_dynamics`' rows: T²/2 e_k (position rows) and T e_k
    (velocity rows) per sample k and axis, in the rows' order; e is (3,) or (N, 3)."""
    e = np.zeros(3) if external is None else np.asarray(external, dtype=float)
    e = np.broadcast_to(e, (num_samples, 3))
    # Per sample and axis: (position row, velocity row), as add_dynamics orders them.
    return np.stack([0.5 * dt * dt * e, dt * e], axis=2).ravel()


def add_dynamics_free_timing(prog: MathematicalProgram, x, spec):
    """Eq. (1, 20) with the sample interval h of each free phase a decision variable
    (scenario.StepTiming), still exact for piecewise-constant c̈:

        ċ_{k+1} = ċ_k + h c̈_k,   c_{k+1} = c_k + ½ h (ċ_k + ċ_{k+1}),

    the second being c_k + h ċ_k + ½ h² c̈_k once the first holds, so every row is
    bilinear (h ċ, h c̈) and no h² is needed. In an aerial phase c̈ = g is a constant,
    so its velocity row ċ_{k+1} = ċ_k + h g is linear. Samples of fixed phases keep the
    linear rows of `add_dynamics` at T. Rows are per component, 3 + 3 per free sample."""
    sched = spec.schedule
    T = sched.dt
    phase = sched.phase_of_sample
    stance = sched.stance
    fixed = _Rows()
    out = []
    # ½ zᵀQz + bᵀz over [v_{k+1}, v_k, h, a_k]: v_{k+1} - v_k - h a_k.
    Qv = np.zeros((4, 4))
    Qv[2, 3] = Qv[3, 2] = -1.0
    bv = np.array([1.0, -1.0, 0.0, 0.0])
    # Over [c_{k+1}, c_k, h, v_k, v_{k+1}]: c_{k+1} - c_k - ½ h (v_k + v_{k+1}).
    Qc = np.zeros((5, 5))
    Qc[2, 3] = Qc[3, 2] = Qc[2, 4] = Qc[4, 2] = -0.5
    bc = np.array([1.0, -1.0, 0.0, 0.0, 0.0])
    for k in range(x.num_samples):
        f = phase[k]
        for i in range(3):
            if f < 0:
                fixed.add(
                    [x.ic(k + 1, i), x.ic(k, i), x.iv(k, i), x.ia(k, i)],
                    [1.0, -1.0, -T, -0.5 * T * T],
                    0.0,
                    0.0,
                )
                fixed.add([x.iv(k + 1, i), x.iv(k, i), x.ia(k, i)], [1.0, -1.0, -T], 0.0, 0.0)
                continue
            h = x.h[f]
            if stance[k]:
                zv = np.array([x.v[k + 1, i], x.v[k, i], h, x.a[k, i]])
                out.append(prog.AddQuadraticConstraint(Qv, bv, 0.0, 0.0, zv))
            else:
                fixed.add([x.iv(k + 1, i), x.iv(k, i), x.ih(f)], [1.0, -1.0, -GRAVITY[i]], 0, 0)
            zc = np.array([x.c[k + 1, i], x.c[k, i], h, x.v[k, i], x.v[k + 1, i]])
            out.append(prog.AddQuadraticConstraint(Qc, bc, 0.0, 0.0, zc))
    return fixed.add_to(prog, x, equality=True) + out


def add_interval_bounds(prog: MathematicalProgram, x, spec):
    """The duration bounds of each free phase (scenario.StepTiming) as bounds on its
    sample interval: min / n <= h_f <= max / n, n its sample count (none with fixed
    timing)."""
    phases = spec.schedule.free_phases
    if not phases:
        return []
    lo = np.array([f.interval_min for f in phases])
    hi = np.array([f.interval_max for f in phases])
    return [prog.AddBoundingBoxConstraint(lo, hi, x.h)]


def add_initial_state(prog: MathematicalProgram, x, position, velocity):
    """The CoM starts at the measured state: c_0 = c(t_0), ċ_0 = ċ(t_0)."""
    b1 = prog.AddBoundingBoxConstraint(position, position, x.c[0])
    b2 = prog.AddBoundingBoxConstraint(velocity, velocity, x.v[0])
    return [b1, b2]


def acceleration_bounds_eq8(spec, takeoff_upper=None) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (8)'s bounds (lb, ub) (N, 3) on c̈: |c̈| <= a_max in stance with c̈_z >= g_z,
    c̈ = g aloft; `takeoff_upper` (N,) or None: c̈_z's upper bound where finite
    (beyond the paper: the take-off push, `takeoff_rows.takeoff_upper_eq8`)."""
    amax = spec.robot.com_acceleration_max
    stance = spec.schedule.stance
    lb = np.where(stance[:, None], np.array([-amax, -amax, max(-amax, -G)]), GRAVITY)
    ub = np.where(stance[:, None], np.full(3, amax), GRAVITY)
    if takeoff_upper is not None:
        raised = stance & np.isfinite(takeoff_upper)
        ub[raised, 2] = np.asarray(takeoff_upper)[raised]
    return lb, ub


def add_acceleration_bounds_eq8(prog: MathematicalProgram, x, spec, takeoff_upper=None):
    """Eq. (8) on c̈ and unilateral contact: |c̈| <= a_max in stance with f_z >= 0, i.e.
    c̈_z >= g_z; c̈ = g exactly in aerial phases (no foothold, no force); c̈_z's upper
    bound per sample `takeoff_upper` where given (`acceleration_bounds_eq8`)."""
    lb, ub = acceleration_bounds_eq8(spec, takeoff_upper)
    return [prog.AddBoundingBoxConstraint(lb.ravel(), ub.ravel(), x.a.ravel())]


def add_friction_pyramid(prog: MathematicalProgram, x, spec):
    """Linearized friction cone about the terrain normal n_j under the supporting pair
    (beyond the paper, which assumes enough friction): with s = c̈ - g = f / m,

        |s · t₁|, |s · t₂| <= μ s · n   in stance,

    t₁ the heading's forward direction projected onto the tangent plane and t₂ = n × t₁.
    On flat ground, |c̈_x|, |c̈_y| <= μ (c̈_z + g) in the heading frame. Linear in c̈."""
    return friction_rows(x, spec).add_to(prog, x)


def friction_frames(spec, normals: np.ndarray | None = None) -> np.ndarray:
    """Per step, the rows (t₁, t₂, n) of the pyramid's frame, shape (S, 3, 3) [-];
    `normals` defaults to those of `support_normals`."""
    normals = support_normals(spec) if normals is None else normals
    out = np.zeros((len(normals), 3, 3))
    for j, n in enumerate(normals):
        e_f, _ = heading_frame(spec.headings[j])
        f = np.array([e_f[0], e_f[1], 0.0])
        t1 = f - (f @ n) * n
        t1 /= np.linalg.norm(t1)
        out[j] = [t1, np.cross(n, t1), n]
    return out


def friction_rows(x, spec) -> _Rows:
    """The rows of the friction pyramid (see add_friction_pyramid)."""
    mu = spec.robot.friction_coefficient
    rows = _Rows()
    if mu <= 0:
        return rows
    frames = friction_frames(spec)
    for k in np.flatnonzero(spec.schedule.stance):
        t1, t2, n = frames[spec.schedule.step_of_sample[k]]
        cols = [x.ia(k, 0), x.ia(k, 1), x.ia(k, 2)]
        for t in (t1, t2):
            for sign in (1.0, -1.0):
                # sign (a + G e_z)·t - μ (a + G e_z)·n <= 0
                rows.add(cols, sign * t - mu * n, -np.inf, G * (mu * n[2] - sign * t[2]))
    return rows


def support_normals(spec) -> np.ndarray:
    """The unit terrain normal under each step's pair of feet (the mean of the two
    feet's normals), shape (S, 3) [-]: from the pieces the feet are assigned to (flat,
    slope, step), or at the guessed feet on a height map."""
    terrain = spec.terrain
    out = []
    if terrain.kind == "height_map":
        feet = supporting_feet(np.asarray(spec.guess_footholds, dtype=float), spec.support_lines)
        n = terrain.normal(feet[..., 0], feet[..., 1]).sum(axis=1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)
    for plus, minus in pair_pieces(spec):
        n = np.zeros(3)
        for piece in (plus, minus):
            m = np.array([-piece.gx, -piece.gy, 1.0])
            n += m / np.linalg.norm(m)
        out.append(n / np.linalg.norm(n))
    return np.array(out).reshape(-1, 3)


def add_com_bounds_eq8(prog: MathematicalProgram, x, spec):
    """Eq. (8) on the CoM state: |ċ_x|, |ċ_y| <= v_max at every knot, and the CoM height
    above the supporting foothold within [h_min, h_max] at every stance knot; on the first
    step in stance h_min is at most `spec.first_step_height_min` when set, and on step j
    at most `spec.step_height_mins[j]` when set (`height_mins_eq8`)."""
    vmax = spec.robot.com_speed_max
    out = [prog.AddBoundingBoxConstraint(-vmax, vmax, x.v[1:, :2].ravel())]
    rows = _Rows()
    knots = x.stance_knots()
    lows = height_mins_eq8(spec, [j for _k, j in knots])
    for (k, j), low in zip(knots, lows, strict=True):
        rows.add([x.ic(k, 2), x.ip(j, 2)], [1.0, -1.0], low, spec.robot.com_height_max)
    return out + rows.add_to(prog, x)


def add_leg_length_eq9(prog: MathematicalProgram, x, spec):
    """Eq. (9): r_low² <= ||c_k - p^f_j||² <= r_upp² at every knot in stance on step j
    (both steps at the instant of a support exchange); on the first step in stance
    (step 0, or in a flight the landing's) r_low is `spec.first_step_leg_length_min`
    and r_upp `spec.first_step_leg_length_max` when set. For a pair on two levels (a
    step's edge) ||c_k - p^f_j + d_j e_z|| instead (`leg_rows`; d_j = 0 on one level)."""
    lo, hi = spec.robot.leg_length_min**2, spec.robot.leg_length_max**2
    lo_first, hi_first = first_step_leg_bounds(spec)
    Q = np.zeros((6, 6))
    Q[:3, :3] = 2 * np.eye(3)
    Q[3:, 3:] = 2 * np.eye(3)
    Q[:3, 3:] = Q[3:, :3] = -2 * np.eye(3)
    shifts = leg_rows.pair_leg_shifts(spec, pair_pieces)
    out = []
    knots = x.stance_knots()
    for k, j in knots:
        low, high = (lo_first, hi_first) if j == knots[0][1] else (lo, hi)
        z = np.concatenate([x.c[k], x.p[j]])
        if shifts[j] == 0.0:
            out.append(prog.AddQuadraticConstraint(Q, np.zeros(6), low, high, z))
            continue
        _Q, b, const = leg_rows.leg_row_terms(float(shifts[j]))
        out.append(prog.AddQuadraticConstraint(Q, b, low - const, high - const, z))
    return out


def first_step_leg_bounds(spec) -> tuple[float, float]:
    """(r_low², r_upp²) of Eq. (9) at the knots of the first step in stance [m²]: the
    smaller of robot.leg_length_min and `spec.first_step_leg_length_min`, the larger of
    robot.leg_length_max and `spec.first_step_leg_length_max` (None: the robot's)."""
    low, upp = spec.robot.leg_length_min, spec.robot.leg_length_max
    if spec.first_step_leg_length_min is not None:
        low = min(low, float(spec.first_step_leg_length_min))
    if spec.first_step_leg_length_max is not None:
        upp = max(upp, float(spec.first_step_leg_length_max))
    return low**2, upp**2


def add_step_length_eq10(prog: MathematicalProgram, x, spec):
    """Eq. (10): l_low <= R(ψ_{j+1})ᵀ (p^f_{j+1} - p^f_j)_xy <= l_upp, in the heading frame
    (forward, lateral) of the later step; the first step is measured from the foothold
    the robot stands on at the start (`spec.previous_foothold`, if any)."""
    return step_length_rows(x, spec).add_to(prog, x)


def step_length_rows(x, spec) -> _Rows:
    """The rows of Eq. (10) (see add_step_length_eq10); their bounds are
    `step_length_bounds`'s, row by row."""
    lbs, ubs = step_length_bounds(x, spec)
    rows = _Rows()
    i = 0
    for j in range(x.num_steps):
        if j == 0 and spec.previous_foothold is None:
            continue
        for e in heading_frame(spec.headings[j]):
            if j == 0:
                rows.add([x.ip(0, 0), x.ip(0, 1)], e, lbs[i], ubs[i])
            else:
                cols = [x.ip(j, 0), x.ip(j, 1), x.ip(j - 1, 0), x.ip(j - 1, 1)]
                rows.add(cols, [e[0], e[1], -e[0], -e[1]], lbs[i], ubs[i])
            i += 1
    return rows


def step_length_bounds(x, spec) -> tuple[list, list]:
    """The bounds of Eq. (10)'s rows (`step_length_rows`), in their order: the first
    step's about the previous foothold along its heading frame, the others' the box
    itself (what the MPC writes per period: the rows' coefficients follow the
    headings, fixed per structure)."""
    r = spec.robot
    bounds = ((r.step_forward_min, r.step_forward_max), (r.step_lateral_min, r.step_lateral_max))
    lbs, ubs = [], []
    for j in range(x.num_steps):
        if j == 0:
            if spec.previous_foothold is None:
                continue
            previous = np.asarray(spec.previous_foothold)[:2]
            for e, (lo, hi) in zip(heading_frame(spec.headings[0]), bounds):
                base = e @ previous
                lbs.append(lo + base)
                ubs.append(hi + base)
        else:
            for lo, hi in bounds:
                lbs.append(lo)
                ubs.append(hi)
    return lbs, ubs


def add_moment_definition(prog: MathematicalProgram, x, spec):
    """The lifted moment per unit mass at both ends of every stance interval k on step j,
    with the interval's constant acceleration:

        μ_i  = (c_k     - p^f_j) × (c̈_k - g)   (start knot),
        μ⁺_i = (c_{k+1} - p^f_j) × (c̈_k - g)   (end knot),

    three bilinear equalities each. Eq. (5), (12) and (13) are linear or bilinear in μ.

    Within the interval c(τ) is quadratic in τ and c̈_k constant, so μ(τ) is quadratic in
    τ: holding Eq. (12-13) at both ends bounds, but does not zero, the excursion between
    them (see `check.cop_line_and_box_at`)."""
    out = []
    for i, (k, j) in enumerate(x.moment_intervals):
        out += _moment_rows(prog, x.mu[i], x.c[k], x.p[j], x.a[k])
        out += _moment_rows(prog, x.mu_end[i], x.c[k + 1], x.p[j], x.a[k])
    return out


def _moment_rows(prog, mu, c, p, a):
    """μ - (c - p) × (a - g) = 0, one bilinear row per component over [μ_i, c, p, a]."""
    out = []
    # (r × s)_i with r = c - p and s = a - g = a + (0, 0, G).
    z = np.concatenate([[mu[0]], c, p, a])
    for comp in range(3):
        Q = np.zeros((10, 10))
        b = np.zeros(10)
        b[0] = 1.0
        # cross product component comp: r_{c1} s_{c2} - r_{c2} s_{c1}
        c1, c2 = (comp + 1) % 3, (comp + 2) % 3
        for ri, si, sign in ((c1, c2, -1.0), (c2, c1, 1.0)):
            # term sign * r_ri * s_si, with r = c - p, s = a + G e_z
            for ridx, rs in ((1 + ri, 1.0), (4 + ri, -1.0)):
                aidx = 7 + si
                Q[ridx, aidx] += sign * rs
                Q[aidx, ridx] += sign * rs
                if si == 2:
                    b[ridx] += sign * rs * G
        z_i = z.copy()
        z_i[0] = mu[comp]
        out.append(prog.AddQuadraticConstraint(Q, b, 0.0, 0.0, z_i))
    return out


def _moment_columns(x):
    """Per stance interval i: (interval k, step j, columns of μ_i, columns of μ⁺_i)."""
    for i, (k, j) in enumerate(x.moment_intervals):
        yield k, j, [x.imu(i, n) for n in range(3)], [x.imu_end(i, n) for n in range(3)]


def add_cop_box_eq12(prog: MathematicalProgram, x, spec):
    """Eq. (12): the CoP stays in a box around the foothold, in the heading frame, at both
    ends of every stance interval.

    With d = (p^p - p^f)_xy = (-μ_y, μ_x) / (c̈_z + g), and c̈_z + g >= 0 in stance:
    l_low (c̈_z + g) <= e · (-μ_y, μ_x) <= l_upp (c̈_z + g) for e = forward, lateral and
    μ = μ_i, μ⁺_i. Linear in (μ, c̈_z)."""
    r = spec.robot
    rows = _Rows()
    for k, j, start, end in _moment_columns(x):
        e_f, e_l = heading_frame(spec.headings[j])
        for mu_cols in (start, end):
            cols = [mu_cols[0], mu_cols[1], x.ia(k, 2)]
            for e, lo, hi in (
                (e_f, r.cop_forward_min, r.cop_forward_max),
                (e_l, r.cop_lateral_min, r.cop_lateral_max),
            ):
                # e · (-μ_y, μ_x) = e_x (-μ_y) + e_y μ_x over [μ_x, μ_y, c̈_z]
                rows.add(cols, [e[1], -e[0], -hi], -np.inf, hi * G)
                rows.add(cols, [e[1], -e[0], -lo], lo * G, np.inf)
    return rows.add_to(prog, x)


def add_support_line_eq13(prog: MathematicalProgram, x, spec):
    """Eq. (13-14): (r × f) · r̂_trot = 0, the CoP on the line of the supporting pair,
    held at both ends of every stance interval within the half-width w of the feet's
    contact strip (`spec.support_line_half_width`):

        -w (c̈_z + g) <= μ · r̂_trot <= w (c̈_z + g)   for μ = μ_i, μ⁺_i,

    i.e. the CoP within w of the line at the interval's start and end knots. r_trot is
    the 3-D line from foot₋ to foot₊, (r_xy, Δz_j): r_xy fixed per step by the heading,
    Δz_j the rise between the feet's terrain heights (`add_support_line_rise`; not zero
    on a slope or across a step's edge), so μ · r_trot = μ_xy · r_xy + μ_z Δz_j is
    bilinear in (μ_z, Δz_j). Normalized by |r_xy|. Dropped for a point (biped) support.

    Why a strip and not w = 0: with c̈ constant over an interval, the line at both ends
    exactly puts c_k, c_{k+1} and the line in one plane (the force lines through both
    knots are parallel and meet the line), so every knot of a step would lie in one plane
    through its support line; the walking scenarios are then infeasible.

    The program's first sample may have its own w (`spec.first_sample_half_width`, the
    MPC's current sample, see `Mpc._spec`).

    Point feet (a program with a flight, `spec.flight_mean_half_width` = w̄): two point
    feet exert no moment about their line at any instant, so the moment's mean over the
    interval, which (μ_i + μ⁺_i) / 2 approximates, is held within w̄ (c̈_z + g) too. One
    row per interval, so the knots need not share a plane and the CoM may cross the
    line as the real one does; its lateral motion is then the inverted pendulum's about
    the line, steered only by where the next pair lands."""
    lines = spec.support_lines
    samples = [k for k, _ in x.moment_intervals]
    widths = spec.strip_half_widths(samples)
    means = spec.strip_mean_half_widths(samples)
    rises = constant_rises(spec)
    out = []
    linear = _Rows()
    # Over [μ_x, μ_y, μ_z, Δz_j, c̈_z]: ½ zᵀQz + bᵀz with the bilinear μ_z Δz_j; linear
    # rows where Δz_j is a constant of the terrain pieces (flat, slope, step).
    for i, (k, j) in enumerate(x.moment_intervals):
        n = np.linalg.norm(lines[j])
        if n == 0:
            continue
        w = float(widths[i])
        if not np.isnan(means[i]):
            out += _mean_moment_rows(prog, x, linear, i, k, lines[j] / n, rises[j], n, means[i])
        if rises[j] is not None:
            coeffs = np.array([lines[j][0], lines[j][1], rises[j]]) / n
            for start in (x.imu(i, 0), x.imu_end(i, 0)):
                cols = [start, start + 1, start + 2, x.ia(k, 2)]
                if w == 0:
                    linear.add(cols[:3], coeffs, 0.0, 0.0)
                    continue
                for sign in (1.0, -1.0):
                    linear.add(cols, [*(sign * coeffs), -w], -np.inf, w * G)
            continue
        Q = np.zeros((5, 5))
        Q[2, 3] = Q[3, 2] = 1.0 / n
        base = np.array([lines[j][0], lines[j][1], 0.0, 0.0, 0.0]) / n
        for mu in (x.mu[i], x.mu_end[i]):
            z = np.concatenate([mu, [x.dz[j], x.a[k, 2]]])
            if w == 0:
                out.append(prog.AddQuadraticConstraint(Q, base, 0.0, 0.0, z))
                continue
            for sign in (1.0, -1.0):
                # sign μ · r̂ - w c̈_z <= w g
                b = sign * base
                b[4] = -w
                out.append(prog.AddQuadraticConstraint(sign * Q, b, -np.inf, w * G, z))
    return linear.add_to(prog, x) + out


def _mean_moment_rows(prog, x, linear, i, k, r_xy, rise, n, w) -> list:
    """-w (c̈_z + g) <= ½ (μ_i + μ⁺_i) · r̂_trot <= w (c̈_z + g) of
    `add_support_line_eq13` for interval i (sample k), r_xy the line's unit horizontal
    direction, `rise` its constant Δz_j (or None: bilinear in μ_z, Δz_j), n = |r_xy| of
    the unnormalized line. Linear rows go into `linear`; returns the quadratic ones."""
    mu_cols = [x.imu(i, 0), x.imu(i, 0) + 1, x.imu(i, 0) + 2]
    end_cols = [x.imu_end(i, 0), x.imu_end(i, 0) + 1, x.imu_end(i, 0) + 2]
    if rise is not None:
        half = 0.5 * np.array([r_xy[0], r_xy[1], rise / n])
        cols = [*mu_cols, *end_cols, x.ia(k, 2)]
        if w == 0:
            linear.add(cols[:6], [*half, *half], 0.0, 0.0)
            return []
        for sign in (1.0, -1.0):
            linear.add(cols, [*(sign * half), *(sign * half), -w], -np.inf, w * G)
        return []
    # Over [μ_i (3), μ⁺_i (3), Δz_j, c̈_z], the bilinear ½ (μ_z + μ⁺_z) Δz_j / n.
    Q = np.zeros((8, 8))
    Q[2, 6] = Q[6, 2] = Q[5, 6] = Q[6, 5] = 0.5 / n
    base = 0.5 * np.array([r_xy[0], r_xy[1], 0.0, r_xy[0], r_xy[1], 0.0, 0.0, 0.0])
    z = np.concatenate([x.mu[i], x.mu_end[i], [x.dz[x.moment_intervals[i][1]], x.a[k, 2]]])
    if w == 0:
        return [prog.AddQuadraticConstraint(Q, base, 0.0, 0.0, z)]
    out = []
    for sign in (1.0, -1.0):
        b = sign * base
        b[7] = -w
        out.append(prog.AddQuadraticConstraint(sign * Q, b, -np.inf, w * G, z))
    return out


def constant_rises(spec) -> list:
    """Per step, the rise Δz_j of its support line when the terrain pieces its feet are
    assigned to make it a constant (equal gradients: flat, slope, step), else None."""
    if spec.terrain.kind == "height_map":
        return [None] * len(spec.schedule.steps)
    halves = 0.5 * spec.support_lines
    out = []
    for j, (plus, minus) in enumerate(pair_pieces(spec)):
        if plus.gx == minus.gx and plus.gy == minus.gy:
            out.append(plus.z0 - minus.z0 + 2 * (plus.gx * halves[j][0] + plus.gy * halves[j][1]))
        else:
            out.append(None)
    return out


def add_support_line_rise(prog: MathematicalProgram, x, spec):
    """The rise of each step's support line, Δz_j = f_terr(foot₊) - f_terr(foot₋), the
    feet at p^f_j ± r_xy / 2 (Eq. 15 for each foot). On the affine pieces the feet are
    assigned to (flat, slope, step), Δz_j = z0₊ - z0₋ + g₊ · (p + h) - g₋ · (p - h):
    linear. On a height map, a smooth nonlinear row with its gradient."""
    terrain = spec.terrain
    halves = 0.5 * spec.support_lines
    out = []
    if terrain.kind == "height_map":
        for j in range(x.num_steps):
            out.append(_add_height_map_rise_row(prog, terrain, x.dz[j], x.p[j], halves[j]))
        return out
    for j, (plus, minus) in enumerate(pair_pieces(spec)):
        h = halves[j]
        gp, gm = np.array([plus.gx, plus.gy]), np.array([minus.gx, minus.gy])
        const = plus.z0 - minus.z0 + (gp + gm) @ h[:2]
        coeffs = np.concatenate([[1.0], -(gp - gm)])
        out.append(
            prog.AddLinearEqualityConstraint(
                coeffs.reshape(1, -1), [const], np.concatenate([[x.dz[j]], x.p[j, :2]])
            )
        )
    return out


def support_line_rises(spec, footholds: np.ndarray) -> np.ndarray:
    """Δz_j of `add_support_line_rise` at the given footholds (S, 3) [m]."""
    feet = supporting_feet(np.asarray(footholds, dtype=float), spec.support_lines)
    z = spec.terrain.height(feet[..., 0], feet[..., 1])
    return np.asarray(z[:, 0] - z[:, 1], dtype=float).reshape(-1)


def _add_height_map_rise_row(prog, terrain, dz, p, half):
    """Δz - (h(p + half) - h(p - half)) = 0 with its gradient, as a generic row."""
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff

    half = np.asarray(half, dtype=float)[:2]

    def rise(xy):
        a, b = xy + half, xy - half
        return float(terrain.height(*a)) - float(terrain.height(*b)), terrain.gradient(
            *a
        ) - terrain.gradient(*b)

    def f(z):
        if z.dtype == float:
            return np.array([z[0] - rise(z[1:3])[0]])
        val = ExtractValue(z).ravel()
        grad = ExtractGradient(z)
        r, g = rise(val[1:3])
        dval = np.array([1.0, -g[0], -g[1]]) @ grad
        out = InitializeAutoDiff(np.array([val[0] - r]), dval.reshape(1, -1))
        return np.array([AutoDiffXd(out[0, 0].value(), out[0, 0].derivatives())])

    return prog.AddConstraint(
        f, [0.0], [0.0], np.concatenate([[dz], p[:2]]), description="support_line_rise"
    )


def add_terrain_eq15(prog: MathematicalProgram, x, spec):
    """Eq. (15) for the pair of feet that a foothold stands for: the point-mass foothold
    is the midpoint of its supporting pair (feet at p^f ± r_trot / 2), so

        p^f_z = ½ (f_terr(foot₊) + f_terr(foot₋)),

    which is f_terr(p^f) itself for a point support and on flat or sloped ground.

    Flat and slope: one affine equality per foothold. Step: each foot is assigned from
    the initial guess to the low or the high flat piece and kept on it at least
    `step_edge_margin` from the edge (linear bounds on p^f_x), so the program never sees
    the discontinuity, and a pair may straddle the edge (front feet up, hind feet down).
    Height map: a smooth nonlinear equality on the C¹ interpolant with its gradient.
    On a step, a fixed first foothold (Eq. 11) gets no row."""
    terrain = spec.terrain
    out = []
    halves = 0.5 * spec.support_lines
    if terrain.kind == "height_map":
        for j in range(x.num_steps):
            out.append(_add_height_map_row(prog, terrain, x.p[j], halves[j]))
        return out
    for j, pair in enumerate(pair_pieces(spec)):
        if j == 0 and spec.fixed_first_foothold is not None and terrain.kind == "step":
            # A step's foothold the feet already stand on (the MPC's measured one) is
            # fixed by Eq. (11) where they stand, straddling the edge or not: its pieces
            # and margin, assigned from a guess, could only contradict that.
            continue
        (p_plus, p_minus), h = pair, halves[j]
        # z = ½ Σ (z0 + g · foot) over the two feet = z0_mean + g_mean · p + ½ (g₊ - g₋) · h
        gx = 0.5 * (p_plus.gx + p_minus.gx)
        gy = 0.5 * (p_plus.gy + p_minus.gy)
        z0 = 0.5 * (p_plus.z0 + p_minus.z0) + 0.5 * (
            (p_plus.gx - p_minus.gx) * h[0] + (p_plus.gy - p_minus.gy) * h[1]
        )
        out.append(prog.AddLinearEqualityConstraint(np.array([[-gx, -gy, 1.0]]), [z0], x.p[j]))
        lo = max(p_plus.x_min - h[0], p_minus.x_min + h[0])
        hi = min(p_plus.x_max - h[0], p_minus.x_max + h[0])
        if np.isfinite(lo) or np.isfinite(hi):
            out.append(prog.AddBoundingBoxConstraint(lo, hi, x.p[j, 0]))
    return out


def pair_pieces(spec):
    """Per step, the terrain pieces (foot₊, foot₋) that its two feet stand on, assigned
    from the guessed foothold (flat, slope and step terrain)."""
    guess = spec.guess_footholds
    halves = 0.5 * spec.support_lines
    out = []
    for j in range(len(spec.schedule.steps)):
        g = guess[j, :2] if guess is not None else np.zeros(2)
        h = halves[j, :2]
        out.append((spec.terrain.foothold_region(*(g + h)), spec.terrain.foothold_region(*(g - h))))
    return out


def _add_height_map_row(prog, terrain, p, half):
    """p_z - ½ (h(p + half) + h(p - half)) = 0 with its gradient, as a generic row."""
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff

    half = np.asarray(half, dtype=float)[:2]

    def mean_height(xy):
        a, b = xy + half, xy - half
        h = 0.5 * (float(terrain.height(*a)) + float(terrain.height(*b)))
        g = 0.5 * (terrain.gradient(*a) + terrain.gradient(*b))
        return h, g

    def f(z):
        if z.dtype == float:
            return np.array([z[2] - mean_height(z[:2])[0]])
        val = ExtractValue(z).ravel()
        grad = ExtractGradient(z)
        h, gxy = mean_height(val[:2])
        dval = np.array([-gxy[0], -gxy[1], 1.0]) @ grad
        out = InitializeAutoDiff(np.array([val[2] - h]), dval.reshape(1, -1))
        return np.array([AutoDiffXd(out[0, 0].value(), out[0, 0].derivatives())])

    return prog.AddConstraint(f, [0.0], [0.0], p, description="terrain_eq15")


def supporting_feet(footholds: np.ndarray, support_lines: np.ndarray) -> np.ndarray:
    """The two feet of each step's supporting pair, p^f ± r_trot / 2, shape (S, 2, 3) [m]
    (both at p^f for a point support)."""
    half = 0.5 * np.asarray(support_lines)
    return np.stack([footholds + half, footholds - half], axis=1)


def add_final_boxes_eq18_19(prog: MathematicalProgram, x, spec):
    """Eq. (18): |ċ(t_F)| <= ċ_F box; Eq. (19): c_xy(t_F) within the target box."""
    out = []
    if spec.final_velocity_tolerance is not None:
        tol = spec.final_velocity_tolerance
        out.append(prog.AddBoundingBoxConstraint(-tol, tol, x.v[-1]))
    if spec.final_position is not None:
        p = np.asarray(spec.final_position)
        tol = spec.final_position_tolerance
        out.append(prog.AddBoundingBoxConstraint(p - tol, p + tol, x.c[-1, :2]))
    return out


def add_fixed_first_foothold(prog: MathematicalProgram, x, spec):
    """Eq. (11) across solves: a step already in contact keeps its foothold."""
    if spec.fixed_first_foothold is None:
        return []
    p = np.asarray(spec.fixed_first_foothold)
    return [prog.AddBoundingBoxConstraint(p, p, x.p[0])]
