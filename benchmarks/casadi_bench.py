"""Side-by-side: the paper's long-term walking program written directly in CasADi and
solved by IPOPT (exact Hessian from CasADi's algorithmic differentiation, MUMPS linear
solver), against this project's default planner, `plan_long_term(scenario)` with the
`sqp` solver, in the same run.

Both sides solve THE SAME program (formulation.py, constraints.py, costs.py): the lifted
variables c, ċ per knot, c̈ per interval, p^f per step, μ = r × (c̈ - g) at the start
and μ⁺ at the end knot of every stance interval, and the rise Δz of each step's support
line, in the project's order; the same cost terms (Eq. 4-6) and constraint families
(Eq. 7-19 with the CoP box and the support-line strip at both ends of every stance
interval, the support-line rise, the friction pyramid about the terrain normal, the
initial state) with the numbers of the ProblemSpec that
`long_term_spec(scenario)` returns; the same initial guess,
`formulation.initial_guess(build_program(spec))`. The run checks this: it prints both
optimal costs, the largest CoM-path and foothold differences, the CasADi objective and
rows evaluated at the project's optimum (same function, same feasible point), and the
project's own `check_plan` on the CasADi solution.

What is timed (wall clock, median over --repeat runs, after one untimed warm-up each):
  project total    plan_long_term(scenario): spec, Drake program build, SQP set-up,
                   solve, read-back and check_plan;
  project solve    the SQP solve alone inside it (SolveResult.solve_time_s);
  casadi solve     the IPOPT call alone on an nlpsol built once;
  casadi build+solve  CasADi symbolic build + nlpsol creation + IPOPT call. The spec
                   and the initial guess (shared inputs, the project's code) are made
                   once, outside every CasADi timing.
Ratios are project time / CasADi time. No assertion on time anywhere.

CasADi is an optional extra: pip install 'drake_locomotion[bench]' (or casadi).

Examples:
  python benchmarks/casadi_bench.py
  python benchmarks/casadi_bench.py --scenarios walk_flat --repeat 3 --json outputs/casadi.json
"""

from __future__ import annotations

import argparse
import importlib.metadata
import platform
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drake_locomotion.cli import write_json
from drake_locomotion.obstacles import clearance_radius
from drake_locomotion.planning.check import check_plan
from drake_locomotion.planning.formulation import (
    Formulation,
    build_program,
    initial_guess,
    solution_vector_to_plan,
)
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.problem import ProblemSpec, long_term_spec
from drake_locomotion.point_mass import GRAVITY, heading_frame
from drake_locomotion.scenario import ScenarioError, load_scenario, scenario_names

try:
    import casadi as ca
except ImportError:  # the benchmark says so in main(); the module still imports
    ca = None

ROOT = Path(__file__).resolve().parents[1]
SCENARIO_DIR = ROOT / "scenarios"
G = -GRAVITY[2]  # [m/s²]

# IPOPT with its exact Hessian and MUMPS (CasADi's defaults, named explicitly). tol is
# 1e-10 instead of IPOPT's 1e-8 so that both sides stop equally close to the optimum:
# at 1e-8 IPOPT stops on walk_long with its CoM path 1.0e-5 m from the optimum that the
# sqp reaches within 5e-7 m (one more IPOPT iteration closes the gap; see --ipopt_tol).
# The constraint violation is held to 1e-8 so the answer passes check.TOLERANCE (1e-6).
IPOPT_OPTIONS = {
    "linear_solver": "mumps",
    "hessian_approximation": "exact",
    "tol": 1e-10,
    "constr_viol_tol": 1e-8,
    "max_iter": 3000,
    "print_level": 0,
    "sb": "yes",
}


@dataclass
class CasadiProgram:
    """The long-term program in CasADi: min f(z) s.t. lbg <= g(z) <= ubg, lbx <= z <= ubx,
    with z ordered as `formulation.Variables.all`."""

    z: object
    f: object
    g: object
    lbg: np.ndarray
    ubg: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    # Indices into g of each constraint family's rows (the names of
    # formulation.CONSTRAINT_FAMILIES); bound-only families live in lbx, ubx.
    family_rows: dict = field(default_factory=dict)

    @property
    def rows_per_family(self) -> dict:
        return {name: len(ids) for name, ids in self.family_rows.items()}


class _Program:
    """Collects rows lo <= expr <= hi per family and variable bounds while the families
    are written."""

    def __init__(self, form: Formulation):
        x = form.x
        self.N = x.num_samples
        self.S = x.num_steps
        self.M = len(x.moment_intervals)
        self.z = ca.SX.sym("z", x.num_vars)
        n_c, n_v, n_a, n_p = x.c.size, x.v.size, x.a.size, x.p.size
        o = np.cumsum([0, n_c, n_v, n_a, n_p, x.mu.size, x.mu_end.size, x.dz.size])
        # Columns are knots / intervals / steps / moments: column k of C is c_k (x, y, z),
        # the row-major (·, 3) layout of the project's variables.
        self.C = ca.reshape(self.z[o[0] : o[1]], 3, self.N + 1)
        self.V = ca.reshape(self.z[o[1] : o[2]], 3, self.N + 1)
        self.A = ca.reshape(self.z[o[2] : o[3]], 3, self.N)
        self.P = ca.reshape(self.z[o[3] : o[4]], 3, self.S)
        # μ_i at the start knot k and μ⁺_i at the end knot k + 1 of stance interval i.
        self.MU = ca.reshape(self.z[o[4] : o[5]], 3, self.M)
        self.MU_END = ca.reshape(self.z[o[5] : o[6]], 3, self.M)
        # Δz_j, the rise of step j's support line (foot₊ over foot₋).
        self.DZ = self.z[o[6] : o[7]]
        self.offsets = o
        self.lbx = np.full(x.num_vars, -np.inf)
        self.ubx = np.full(x.num_vars, np.inf)
        self.exprs, self.lbg, self.ubg, self.family_rows = [], [], [], {}
        self.num_rows = 0

    def rows(self, family: str, expr, lo, hi):
        expr = ca.vec(expr)
        n = expr.shape[0]
        if n == 0:
            return
        self.exprs.append(expr)
        self.lbg.append(np.broadcast_to(np.asarray(lo, dtype=float), (n,)).ravel())
        self.ubg.append(np.broadcast_to(np.asarray(hi, dtype=float), (n,)).ravel())
        ids = np.arange(self.num_rows, self.num_rows + n)
        self.family_rows[family] = np.concatenate([self.family_rows.get(family, []), ids])
        self.num_rows += n

    def bound(self, block: int, index, lo, hi):
        """Intersects the bounds of variables `index` (flat, within block 0..6 =
        c, v, a, p, mu, mu_end, dz) with [lo, hi]."""
        ids = self.offsets[block] + np.asarray(index, dtype=int).ravel()
        lo = np.broadcast_to(np.asarray(lo, dtype=float), ids.shape)
        hi = np.broadcast_to(np.asarray(hi, dtype=float), ids.shape)
        self.lbx[ids] = np.maximum(self.lbx[ids], lo)
        self.ubx[ids] = np.minimum(self.ubx[ids], hi)


def _flat(rows, cols):
    """Flat indices of entries (rows, cols) of a row-major (·, 3) block."""
    return 3 * np.asarray(rows, dtype=int) + np.asarray(cols, dtype=int)


# -- constraint families (constraints.py), the same rows and numbers ------------------
def dynamics_eq1_20(pr: _Program, spec: ProblemSpec):
    """c_{k+1} = c_k + T ċ_k + T²/2 c̈_k, ċ_{k+1} = ċ_k + T c̈_k."""
    T = spec.schedule.dt
    C, V, A = pr.C, pr.V, pr.A
    pr.rows("dynamics", C[:, 1:] - C[:, :-1] - T * V[:, :-1] - 0.5 * T * T * A, 0.0, 0.0)
    pr.rows("dynamics", V[:, 1:] - V[:, :-1] - T * A, 0.0, 0.0)


def initial_state(pr: _Program, spec: ProblemSpec):
    """c_0 = c(t_0), ċ_0 = ċ(t_0) (variable bounds)."""
    pr.bound(0, range(3), spec.initial_position, spec.initial_position)
    pr.bound(1, range(3), spec.initial_velocity, spec.initial_velocity)


def acceleration_bounds_eq8(pr: _Program, spec: ProblemSpec):
    """|c̈| <= a_max and c̈_z >= -g in stance; c̈ = g in aerial intervals (bounds)."""
    amax = spec.robot.com_acceleration_max
    stance = spec.schedule.stance
    lb = np.where(stance[:, None], np.array([-amax, -amax, max(-amax, -G)]), GRAVITY)
    ub = np.where(stance[:, None], np.full(3, amax), GRAVITY)
    pr.bound(2, range(3 * pr.N), lb.ravel(), ub.ravel())


def _pair_pieces(spec: ProblemSpec) -> list:
    """Per step, the affine terrain pieces (foot₊, foot₋) its two feet stand on, assigned
    from the guessed foothold with the feet at p^f ± r_trot / 2 (flat, slope, step)."""
    terrain = spec.terrain
    if terrain.kind == "height_map":
        raise NotImplementedError("height-map terrain is not transcribed to CasADi")
    halves = 0.5 * spec.support_lines
    guess = spec.guess_footholds
    out = []
    for j in range(len(spec.schedule.steps)):
        g = guess[j, :2] if guess is not None else np.zeros(2)
        h = halves[j, :2]
        out.append((terrain.foothold_region(*(g + h)), terrain.foothold_region(*(g - h))))
    return out


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def friction_pyramid(pr: _Program, spec: ProblemSpec):
    """With s = c̈ - g: ±s · t₁, ±s · t₂ <= μ s · n in stance, n the mean of the unit
    normals of the pieces under the pair, t₁ the heading's forward direction projected
    onto the tangent plane, t₂ = n × t₁."""
    mu = spec.robot.friction_coefficient
    if mu <= 0:
        return
    frames = []
    for j, (plus, minus) in enumerate(_pair_pieces(spec)):
        n = _unit(sum(_unit(np.array([-q.gx, -q.gy, 1.0])) for q in (plus, minus)))
        e_f, _ = heading_frame(spec.headings[j])
        forward = np.array([e_f[0], e_f[1], 0.0])
        t1 = _unit(forward - (forward @ n) * n)
        frames.append((t1, np.cross(n, t1), n))
    ks = np.flatnonzero(spec.schedule.stance)
    js = spec.schedule.step_of_sample[ks]
    s = pr.A[:, ks.tolist()] + ca.DM([0.0, 0.0, G]) @ ca.DM.ones(1, len(ks))
    n = ca.DM(np.array([frames[j][2] for j in js]).T)
    for which in (0, 1):
        t = ca.DM(np.array([frames[j][which] for j in js]).T)
        for sign in (1.0, -1.0):
            pr.rows("friction", ca.sum1((sign * t - mu * n) * s), -np.inf, 0.0)


def com_bounds_eq8(pr: _Program, spec: ProblemSpec):
    """|ċ_x|, |ċ_y| <= v_max at knots 1..N; h_min <= c_z,k - p^f_z,j <= h_max in stance."""
    vmax = spec.robot.com_speed_max
    knots = np.arange(1, pr.N + 1)
    pr.bound(1, np.concatenate([_flat(knots, 0), _flat(knots, 1)]), -vmax, vmax)
    kj = np.array(spec.schedule.stance_knots(), dtype=int).reshape(-1, 2)
    if len(kj):
        expr = pr.C[2, kj[:, 0].tolist()] - pr.P[2, kj[:, 1].tolist()]
        pr.rows("com_bounds_eq8", expr, spec.robot.com_height_min, spec.robot.com_height_max)


def leg_length_eq9(pr: _Program, spec: ProblemSpec):
    """r_low² <= ||c_k - p^f_j||² <= r_upp² at every stance knot."""
    kj = np.array(spec.schedule.stance_knots(), dtype=int).reshape(-1, 2)
    if not len(kj):
        return
    r = pr.C[:, kj[:, 0].tolist()] - pr.P[:, kj[:, 1].tolist()]
    lo, hi = spec.robot.leg_length_min**2, spec.robot.leg_length_max**2
    pr.rows("leg_length_eq9", ca.sum1(r * r), lo, hi)


def step_length_eq10(pr: _Program, spec: ProblemSpec):
    """l_low <= R(ψ_j)ᵀ (p^f_j - p^f_{j-1})_xy <= l_upp, step 0 from the previous foothold."""
    r = spec.robot
    bounds = ((r.step_forward_min, r.step_forward_max), (r.step_lateral_min, r.step_lateral_max))
    P = pr.P
    for j in range(pr.S):
        for e, (lo, hi) in zip(heading_frame(spec.headings[j]), bounds):
            if j == 0:
                if spec.previous_foothold is None:
                    continue
                base = e @ np.asarray(spec.previous_foothold)[:2]
                pr.rows("step_length_eq10", e[0] * P[0, 0] + e[1] * P[1, 0], lo + base, hi + base)
            else:
                d = P[:2, j] - P[:2, j - 1]
                pr.rows("step_length_eq10", e[0] * d[0] + e[1] * d[1], lo, hi)


def _moment_columns(pr: _Program, form: Formulation):
    kj = np.array(form.x.moment_intervals, dtype=int).reshape(-1, 2)
    return kj[:, 0].tolist(), kj[:, 1].tolist()


def _cross(r, s):
    """Column-wise r × s of two 3 x M matrices."""
    return ca.vertcat(
        r[1, :] * s[2, :] - r[2, :] * s[1, :],
        r[2, :] * s[0, :] - r[0, :] * s[2, :],
        r[0, :] * s[1, :] - r[1, :] * s[0, :],
    )


def moment_definition(pr: _Program, spec: ProblemSpec, form: Formulation):
    """μ_i = (c_k - p^f_j) × (c̈_k - g) and μ⁺_i = (c_{k+1} - p^f_j) × (c̈_k - g) at every
    stance interval k on step j (bilinear equalities, 6 per interval)."""
    if pr.M == 0:
        return
    ks, js = _moment_columns(pr, form)
    s = pr.A[:, ks] + ca.DM([0.0, 0.0, G]) @ ca.DM.ones(1, pr.M)
    start = _cross(pr.C[:, ks] - pr.P[:, js], s)
    end = _cross(pr.C[:, [k + 1 for k in ks]] - pr.P[:, js], s)
    pr.rows("moment_definition", pr.MU - start, 0.0, 0.0)
    pr.rows("moment_definition", pr.MU_END - end, 0.0, 0.0)


def support_line_rise(pr: _Program, spec: ProblemSpec):
    """Δz_j = f_terr(foot₊) - f_terr(foot₋), the feet at p^f_j ± h_j (h_j = r_trot / 2) on
    their assigned pieces: Δz_j = z0₊ + g₊ · (p + h) - z0₋ - g₋ · (p - h) (linear)."""
    halves = 0.5 * spec.support_lines
    for j, (plus, minus) in enumerate(_pair_pieces(spec)):
        h = halves[j, :2]
        gp, gm = np.array([plus.gx, plus.gy]), np.array([minus.gx, minus.gy])
        p = pr.P[:2, j]
        rise = plus.z0 - minus.z0 + (gp + gm) @ h + (gp[0] - gm[0]) * p[0] + (gp[1] - gm[1]) * p[1]
        pr.rows("support_line_rise", pr.DZ[j] - rise, 0.0, 0.0)


def cop_box_eq12(pr: _Program, spec: ProblemSpec, form: Formulation):
    """l_low (c̈_z + g) <= e · (-μ_y, μ_x) <= l_upp (c̈_z + g), e = forward, lateral, for
    μ = μ_i and μ⁺_i (both ends of every stance interval)."""
    if pr.M == 0:
        return
    r = spec.robot
    ks, js = _moment_columns(pr, form)
    frames = [heading_frame(spec.headings[j]) for j in js]
    az = pr.A[2, ks]
    for MU in (pr.MU, pr.MU_END):
        for which, lo, hi in (
            (0, r.cop_forward_min, r.cop_forward_max),
            (1, r.cop_lateral_min, r.cop_lateral_max),
        ):
            e = np.array([f[which] for f in frames]).T  # (2, M)
            s = ca.DM(e[1]).T * MU[0, :] - ca.DM(e[0]).T * MU[1, :]
            pr.rows("cop_box_eq12", s - hi * az, -np.inf, hi * G)
            pr.rows("cop_box_eq12", s - lo * az, lo * G, np.inf)


def support_line_eq13(pr: _Program, spec: ProblemSpec, form: Formulation):
    """-w (c̈_z + g) <= μ · (r_xy, Δz_j) / |r_xy| <= w (c̈_z + g) for μ = μ_i, μ⁺_i, with
    w = spec.support_line_half_width (μ · r̂ = 0 when w = 0); Δz_j is the constant rise
    of the assigned pieces where their gradients are equal (flat, slope, step: linear
    rows), else the variable (bilinear μ_z Δz_j). Dropped for a point support."""
    lines = spec.support_lines
    w = float(spec.support_line_half_width)
    halves = 0.5 * lines
    rises = []
    for j, (plus, minus) in enumerate(_pair_pieces(spec)):
        if plus.gx == minus.gx and plus.gy == minus.gy:
            rises.append(plus.z0 - minus.z0 + 2 * (plus.gx * halves[j, 0] + plus.gy * halves[j, 1]))
        else:
            rises.append(pr.DZ[j])
    for i, (k, j) in enumerate(form.x.moment_intervals):
        n = np.linalg.norm(lines[j])
        if n == 0:
            continue
        for MU in (pr.MU, pr.MU_END):
            mu = MU[:, i]
            along = (lines[j, 0] * mu[0] + lines[j, 1] * mu[1] + rises[j] * mu[2]) / n
            if w == 0:
                pr.rows("support_line_eq13", along, 0.0, 0.0)
                continue
            for sign in (1.0, -1.0):
                pr.rows("support_line_eq13", sign * along - w * pr.A[2, k], -np.inf, w * G)


def terrain_eq15(pr: _Program, spec: ProblemSpec):
    """p^f_z = ½ (f_terr(foot₊) + f_terr(foot₋)) on the affine pieces the guess assigns
    (flat, slope, step), and the pieces' x limits as bounds on p^f_x."""
    halves = 0.5 * spec.support_lines
    for j, (plus, minus) in enumerate(_pair_pieces(spec)):
        h = halves[j]
        gx = 0.5 * (plus.gx + minus.gx)
        gy = 0.5 * (plus.gy + minus.gy)
        z0 = 0.5 * (plus.z0 + minus.z0) + 0.5 * (
            (plus.gx - minus.gx) * h[0] + (plus.gy - minus.gy) * h[1]
        )
        p = pr.P[:, j]
        pr.rows("terrain_eq15", p[2] - gx * p[0] - gy * p[1], z0, z0)
        lo = max(plus.x_min - h[0], minus.x_min + h[0])
        hi = min(plus.x_max - h[0], minus.x_max + h[0])
        pr.bound(3, [_flat(j, 0)], lo, hi)


def obstacles_eq16_17(pr: _Program, spec: ProblemSpec):
    """||c_k - P||² >= (r_obs + r_sec)² at knots 1..N (x-y or x-z); for a vertical
    cylinder also every foothold and both feet of its pair, p^f ± r_trot / 2."""
    lines = spec.support_lines
    for ob in spec.obstacles:
        R2 = clearance_radius(ob) ** 2
        P = np.asarray(ob.center, dtype=float)
        axes = [0, 1] if ob.kind == "vertical" else [0, 2]
        d = pr.C[axes, 1:] - ca.DM(P) @ ca.DM.ones(1, pr.N)
        pr.rows("obstacles_eq16_17", ca.sum1(d * d), R2, np.inf)
        if ob.kind != "vertical":
            continue
        for j in range(pr.S):
            half = 0.5 * lines[j, :2]
            centers = [P]
            if np.linalg.norm(half) > 0:
                centers += [P - half, P + half]
            for center in centers:
                d = pr.P[:2, j] - ca.DM(center)
                pr.rows("obstacles_eq16_17", ca.sumsqr(d), R2, np.inf)


def final_boxes_eq18_19(pr: _Program, spec: ProblemSpec):
    """|ċ(t_F)| <= ċ_F, c_xy(t_F) in the target box (bounds)."""
    if spec.final_velocity_tolerance is not None:
        tol = spec.final_velocity_tolerance
        pr.bound(1, _flat(pr.N, np.arange(3)), -tol, tol)
    if spec.final_position is not None:
        p = np.asarray(spec.final_position, dtype=float)
        tol = spec.final_position_tolerance
        pr.bound(0, _flat(pr.N, np.arange(2)), p - tol, p + tol)


def fixed_first_foothold_eq11(pr: _Program, spec: ProblemSpec):
    """p^f_0 = the foothold already in contact (bounds)."""
    if spec.fixed_first_foothold is not None:
        p = np.asarray(spec.fixed_first_foothold, dtype=float)
        pr.bound(3, range(3), p, p)


# -- cost terms (costs.py), each integrated with the rectangle rule (weight × T) --------
def velocity_cost_eq4(pr: _Program, spec: ProblemSpec):
    """Σ_k T (ċ_k - ṽ_k)ᵀ W_k (ċ_k - ṽ_k), k = 1..N, W_k in the heading frame of the step
    in progress (forward, lateral, vertical weights)."""
    w = spec.weights
    T = spec.schedule.dt
    frames = [heading_frame(spec.headings[j]) for j in spec.schedule.last_step_of_sample]
    ef = ca.DM(np.array([f[0] for f in frames]).T)
    el = ca.DM(np.array([f[1] for f in frames]).T)
    d = pr.V[:, 1:] - ca.DM(np.asarray(spec.reference_velocity, dtype=float).T)
    forward = ca.sum1(ef * d[:2, :])
    lateral = ca.sum1(el * d[:2, :])
    return T * (
        w.forward_velocity * ca.sumsqr(forward)
        + w.lateral_velocity * ca.sumsqr(lateral)
        + w.vertical_velocity * ca.sumsqr(d[2, :])
    )


def acceleration_cost_eq4(pr: _Program, spec: ProblemSpec):
    """Σ_k ω_a T ||c̈_k||² over stance intervals."""
    ks = np.flatnonzero(spec.schedule.stance).tolist()
    return spec.weights.acceleration * spec.schedule.dt * ca.sumsqr(pr.A[:, ks])


def cop_cost_eq5(pr: _Program, spec: ProblemSpec):
    """Σ_i ω_p T ||μ_i||² (μ at the start knot of each stance interval only)."""
    return spec.weights.cop * spec.schedule.dt * ca.sumsqr(pr.MU)


def height_cost_eq6(pr: _Program, spec: ProblemSpec):
    """Σ_k ω_z T (c_z,k - p^f_z - r̃^z)², k = 1..N; over an aerial knot the support height
    is interpolated in time between the footholds before and after the flight."""
    sched = spec.schedule
    steps = sched.steps
    support = []
    for k in range(1, pr.N + 1):
        j = sched.step_of_sample[k - 1]
        if j >= 0:
            support.append(pr.P[2, int(j)])
            continue
        jl = int(sched.last_step_of_sample[k - 1])
        step = steps[jl]
        if jl + 1 < len(steps):
            alpha = (k - step.stance_end) / max(step.aerial_end - step.stance_end, 1)
            support.append((1 - alpha) * pr.P[2, jl] + alpha * pr.P[2, jl + 1])
        else:
            support.append(pr.P[2, jl])
    r = pr.C[2, 1:] - ca.horzcat(*support) - spec.robot.nominal_com_height
    return spec.weights.com_height * sched.dt * ca.sumsqr(r)


def terminal_cost(pr: _Program, spec: ProblemSpec):
    """ω_F ||c_N,xy - c̃_xy||² (MPC only; zero for a long-term spec)."""
    if spec.terminal_position is None:
        return 0
    p = np.asarray(spec.terminal_position, dtype=float)[:2]
    return spec.terminal_weight * ca.sumsqr(pr.C[:2, -1] - ca.DM(p))


def casadi_program(spec: ProblemSpec, form: Formulation) -> CasadiProgram:
    """The program of `build_program(spec)` written in CasADi (`form` gives only the
    variable layout: sizes and the moment intervals)."""
    pr = _Program(form)
    dynamics_eq1_20(pr, spec)
    initial_state(pr, spec)
    acceleration_bounds_eq8(pr, spec)
    friction_pyramid(pr, spec)
    com_bounds_eq8(pr, spec)
    leg_length_eq9(pr, spec)
    step_length_eq10(pr, spec)
    moment_definition(pr, spec, form)
    support_line_rise(pr, spec)
    cop_box_eq12(pr, spec, form)
    support_line_eq13(pr, spec, form)
    terrain_eq15(pr, spec)
    obstacles_eq16_17(pr, spec)
    final_boxes_eq18_19(pr, spec)
    fixed_first_foothold_eq11(pr, spec)
    f = (
        velocity_cost_eq4(pr, spec)
        + acceleration_cost_eq4(pr, spec)
        + cop_cost_eq5(pr, spec)
        + height_cost_eq6(pr, spec)
        + terminal_cost(pr, spec)
    )
    return CasadiProgram(
        z=pr.z,
        f=f,
        g=ca.vertcat(*pr.exprs),
        lbg=np.concatenate(pr.lbg),
        ubg=np.concatenate(pr.ubg),
        lbx=pr.lbx,
        ubx=pr.ubx,
        family_rows={name: ids.astype(int) for name, ids in pr.family_rows.items()},
    )


def ipopt_solver(program: CasadiProgram, options: dict | None = None):
    """CasADi's nlpsol over IPOPT for `program` (exact Hessian, MUMPS)."""
    opts = {"ipopt": dict(IPOPT_OPTIONS, **(options or {})), "print_time": False}
    return ca.nlpsol("long_term", "ipopt", {"x": program.z, "f": program.f, "g": program.g}, opts)


@dataclass
class CasadiSolution:
    z: np.ndarray
    cost: float
    success: bool
    status: str
    iterations: int
    solve_s: float


def solve_casadi(solver, program: CasadiProgram, z0: np.ndarray) -> CasadiSolution:
    """One IPOPT solve from z0, timed around the call alone."""
    t0 = time.perf_counter()
    out = solver(x0=z0, lbx=program.lbx, ubx=program.ubx, lbg=program.lbg, ubg=program.ubg)
    elapsed = time.perf_counter() - t0
    stats = solver.stats()
    return CasadiSolution(
        z=np.asarray(out["x"]).ravel(),
        cost=float(out["f"]),
        success=bool(stats["success"]),
        status=str(stats["return_status"]),
        iterations=int(stats["iter_count"]),
        solve_s=elapsed,
    )


def family_slacks(program: CasadiProgram, z: np.ndarray) -> dict:
    """Per constraint family, each row's signed slack at z, max(lb - g, g - ub): > 0 by
    how much it is violated, < 0 how far inside its nearer bound; |g - b| for an
    equality. Rows in the order of g."""
    g = np.asarray(ca.Function("g", [program.z], [program.g])(z)).ravel()
    slack = np.maximum(program.lbg - g, g - program.ubg)
    return {name: slack[ids] for name, ids in program.family_rows.items()}


def row_violation(program: CasadiProgram, z: np.ndarray) -> float:
    """Largest violation of `program`'s rows and variable bounds at z."""
    rows = max(
        (float(np.max(s, initial=0.0)) for s in family_slacks(program, z).values()), default=0.0
    )
    bounds = float(np.max(np.maximum(program.lbx - z, z - program.ubx), initial=0.0))
    return max(rows, bounds, 0.0)


def objective(program: CasadiProgram, z: np.ndarray) -> float:
    return float(ca.Function("f", [program.z], [program.f])(z))


def equivalence(
    form: Formulation, program: CasadiProgram, z_project, sol: CasadiSolution, project_cost
):
    """How far the two optima (and the two programs at one point) are apart."""
    x = form.x
    n_c = x.c.size
    n_p0 = x.c.size + x.v.size + x.a.size
    n_p1 = n_p0 + x.p.size
    spec = form.spec
    plan = solution_vector_to_plan(form, sol.z)
    checked = check_plan(plan, spec)
    return {
        "project_cost": float(project_cost),
        "casadi_cost": sol.cost,
        "cost_difference": abs(sol.cost - float(project_cost)),
        "com_path_max_difference_m": float(np.max(np.abs(sol.z[:n_c] - z_project[:n_c]))),
        "foothold_max_difference_m": float(np.max(np.abs(sol.z[n_p0:n_p1] - z_project[n_p0:n_p1]))),
        "solution_max_difference": float(np.max(np.abs(sol.z - z_project))),
        # The same objective and rows at one point: the project's optimum.
        "casadi_objective_at_project_optimum": objective(program, z_project),
        "casadi_row_violation_at_project_optimum": row_violation(program, z_project),
        # The project's own checker on the CasADi optimum.
        "check_plan_max_violation_of_casadi_optimum": float(max(checked.values(), default=0.0)),
    }


def _median(values):
    return float(statistics.median(values))


def bench_scenario(
    label: str, path: Path, name: str, repeats: int, ipopt: dict | None = None
) -> dict:
    """Times both sides on one scenario and compares their optima (`ipopt`: options
    over IPOPT_OPTIONS)."""
    scenario = load_scenario(path, name)
    # Project side: plan_long_term total (spec + build + solve + read back + check).
    plan_long_term(scenario)  # warm-up, untimed
    totals, solves, project = [], [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        project = plan_long_term(scenario)
        totals.append(time.perf_counter() - t0)
        solves.append(project.result.solve_time_s)
    # Shared inputs of the CasADi side (outside its timings): spec and initial guess.
    spec = long_term_spec(scenario)
    form = build_program(spec)
    z0 = initial_guess(form)
    # CasADi (b): build + solve, from scratch each time.
    program = casadi_program(spec, form)
    solve_casadi(ipopt_solver(program, ipopt), program, z0)  # warm-up, untimed
    builds = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        program = casadi_program(spec, form)
        solver = ipopt_solver(program, ipopt)
        solve_casadi(solver, program, z0)
        builds.append(time.perf_counter() - t0)
    # CasADi (a): solve only, on the last nlpsol.
    casadi_solves, sol = [], None
    for _ in range(repeats):
        sol = solve_casadi(solver, program, z0)
        casadi_solves.append(sol.solve_s)
    eq = equivalence(form, program, project.result.z, sol, project.result.cost)
    row = {
        "scenario": label,
        "num_steps": len(spec.schedule.steps),
        "num_variables": int(form.prog.num_vars()),
        "num_constraint_rows_project": int(form.num_constraint_rows),
        "num_rows_casadi": int(program.g.shape[0]),
        "casadi_rows_per_family": program.rows_per_family,
        "repeats": repeats,
        "project_success": bool(project.success),
        "project_status": project.result.status,
        "project_iterations": project.result.info.get("iterations"),
        "project_total_s": _median(totals),
        "project_solve_s": _median(solves),
        "casadi_success": sol.success,
        "casadi_status": sol.status,
        "casadi_iterations": sol.iterations,
        "casadi_solve_s": _median(casadi_solves),
        "casadi_build_solve_s": _median(builds),
        "times_s": {
            "project_total": totals,
            "project_solve": solves,
            "casadi_solve": casadi_solves,
            "casadi_build_solve": builds,
        },
        **eq,
    }
    row["ratio_project_total_to_casadi_build_solve"] = (
        row["project_total_s"] / row["casadi_build_solve_s"]
    )
    row["ratio_project_total_to_casadi_solve"] = row["project_total_s"] / row["casadi_solve_s"]
    row["ratio_project_solve_to_casadi_solve"] = row["project_solve_s"] / row["casadi_solve_s"]
    return row


TIME_COLUMNS = [
    ("scenario", "{}", "scenario"),
    ("num_variables", "{:d}", "vars"),
    ("project_total_s", "{:.3f}", "project total [s]"),
    ("project_solve_s", "{:.3f}", "project solve [s]"),
    ("casadi_build_solve_s", "{:.3f}", "casadi build+solve [s]"),
    ("casadi_solve_s", "{:.3f}", "casadi solve [s]"),
    ("ratio_project_total_to_casadi_build_solve", "{:.2f}", "total/(build+solve)"),
    ("ratio_project_total_to_casadi_solve", "{:.2f}", "total/solve"),
    ("ratio_project_solve_to_casadi_solve", "{:.2f}", "solve/solve"),
    ("project_iterations", "{}", "sqp it"),
    ("casadi_iterations", "{}", "ipopt it"),
]
CHECK_COLUMNS = [
    ("scenario", "{}", "scenario"),
    ("project_cost", "{:.9f}", "project cost"),
    ("casadi_cost", "{:.9f}", "casadi cost"),
    ("cost_difference", "{:.1e}", "|Δcost|"),
    ("com_path_max_difference_m", "{:.1e}", "max|Δc| [m]"),
    ("foothold_max_difference_m", "{:.1e}", "max|Δp^f| [m]"),
    ("casadi_objective_at_project_optimum", "{:.9f}", "casadi f(z_project)"),
    ("casadi_row_violation_at_project_optimum", "{:.1e}", "casadi viol(z_project)"),
    ("check_plan_max_violation_of_casadi_optimum", "{:.1e}", "check_plan(z_casadi)"),
]


def print_table(rows: list[dict], columns) -> None:
    headers = [h for _, _, h in columns]
    cells = [
        [
            fmt.format(row[k]) if "error" not in row or k == "scenario" else "-"
            for k, fmt, _ in columns
        ]
        for row in rows
    ]
    widths = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(headers)]
    print("  ".join(h.ljust(w) for h, w in zip(headers, widths)))
    print("  ".join("-" * w for w in widths))
    for row, cell in zip(rows, cells):
        line = "  ".join(c.ljust(w) for c, w in zip(cell, widths))
        if "error" in row:
            line += f"  error: {row['error']}"
        print(line)


# Two programs are taken as the same when their optima agree this closely [-], [m].
AGREEMENT = 1e-5


def _cases(selection: str) -> list[tuple[str, Path, str]]:
    cases = []
    for item in (s.strip() for s in selection.split(",") if s.strip()):
        path = Path(item) if Path(item).suffix else SCENARIO_DIR / f"{item}.yaml"
        names = scenario_names(path)
        for name in names:
            cases.append((name if len(names) == 1 else f"{path.stem}:{name}", path, name))
    return cases


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--scenarios",
        default="walk_flat,walk_long",
        help="comma-separated scenario files (stems in scenarios/ or paths) (default: %(default)s)",
    )
    parser.add_argument(
        "--repeat", type=int, default=5, help="timed runs per side (default: %(default)s)"
    )
    parser.add_argument(
        "--ipopt_tol",
        type=float,
        default=IPOPT_OPTIONS["tol"],
        help="IPOPT's tol (default: %(default)g; IPOPT's own default is 1e-8)",
    )
    parser.add_argument("--json", default=None, help="write the results to this JSON file")
    args = parser.parse_args(argv)
    if ca is None:
        print(
            "error: casadi is not installed; "
            "pip install 'drake_locomotion[bench]' (or casadi>=3.6)",
            file=sys.stderr,
        )
        return 2
    if args.repeat < 1:
        parser.error("--repeat must be >= 1")
    if not args.ipopt_tol > 0:
        parser.error("--ipopt_tol must be > 0")
    ipopt = {"tol": args.ipopt_tol}
    try:
        cases = _cases(args.scenarios)
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2

    rows = []
    for label, path, name in cases:
        try:
            row = bench_scenario(label, path, name, args.repeat, ipopt)
        except Exception as e:  # noqa: BLE001 - one failing case must not stop the run
            row = {"scenario": label, "error": f"{type(e).__name__}: {e}"}
        rows.append(row)
        print(f"{label}: done", file=sys.stderr)
    print(f"median of {args.repeat} runs; ratio = project time / CasADi time")
    print_table(rows, TIME_COLUMNS)
    print()
    print("equivalence (same program, same initial guess):")
    print_table(rows, CHECK_COLUMNS)
    agree = True
    for row in rows:
        if "error" in row:
            agree = False
            continue
        worst = max(
            row["cost_difference"],
            row["com_path_max_difference_m"],
            row["foothold_max_difference_m"],
        )
        if worst > AGREEMENT or not (row["project_success"] and row["casadi_success"]):
            agree = False
            print(
                f"{row['scenario']}: the optima differ by {worst:.1e} (> {AGREEMENT:g}) or a side "
                f"failed (project {row['project_status']}, casadi {row['casadi_status']})"
            )
    if agree:
        print(f"both sides agree within {AGREEMENT:g} in cost, CoM path and footholds")
    if args.json:
        data = {
            "python": platform.python_version(),
            "platform": platform.platform(),
            "drake": _version("drake"),
            "casadi": ca.__version__,
            "ipopt_options": dict(IPOPT_OPTIONS, **ipopt),
            "agreement_tolerance": AGREEMENT,
            "results": rows,
        }
        print(f"wrote {write_json(args.json, data)}")
    return 0 if agree else 1


def _version(package: str):
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


if __name__ == "__main__":
    raise SystemExit(main())
