"""The numbers `formulation.update_program` writes between MPC solves, written straight
into the program's QP structure (`_QpWriter`), and the rows of the applied sample
(`_first_stage`) on which the real-time iteration is accepted."""

from __future__ import annotations

import numpy as np

from drake_locomotion.planning import constraints as C
from drake_locomotion.planning import costs as J
from drake_locomotion.planning import leg_rows
from drake_locomotion.planning.formulation import (  # noqa: F401 - re-exported
    flatten_bindings as _flatten,
)
from drake_locomotion.planning.height_rows import first_step_height_min, height_mins_eq8
from drake_locomotion.planning.problem import ProblemSpec

# The families whose rows may turn infeasible once linearized, from a measured state the
# plan did not foresee (the nonconvex obstacle rows: their tangent half-planes and the
# reachable c_1): an infeasible QP is solved again with slacks on these rows only
# (`SqpSolver.set_soft_rows`; 42 slacks on obstacle_dead_ahead instead of 2 x 596 for
# the elastic QP on every inequality row: 6-8 ms instead of 7-54).
# Not the step-length rows (Eq. 10), which a strong push puts out of reach by 1-2 cm
# (push_recovery_3x): soft, with the real-time iterates that relaxed only them accepted,
# push_recovery_3x's p99 fell from 180 to 27 ms, but two 5x pushes of push_levels (330°,
# 1.0 and 1.5 s) fell, where main halts and re-plans; soft alone, with the next solve
# starting at the soft QP (`MpcState.qp_mode`), the same two fell (2026-12-16). With
# ℓ1-priced slacks in every QP, the regular one included (no infeasible QP to prove):
# on 83 regular QPs of push_recovery_3x PIQP took 16 iterations instead of 11 (2.9
# against 2.1 ms per QP; 13 at a price of 30, still above every multiplier), and the
# steps moved by up to 2e-4 with every slack 0 (2026-12-17).
SOFT_FAMILIES = ("obstacles_eq16_17", "torso_obstacles_eq16")

# The rows that define lifted variables (`SqpSolver.set_lifted_rows`): past the first
# stage a real-time iterate holds them within real_time_lifted_tolerance, the other rows
# within real_time_horizon_tolerance (both 0.1 by default). Over the 15 reactive runs
# of benchmarks/mpc_bench.py every iterate refused at 0.1 and accepted at 0.3 was
# refused on these rows alone; 0.3 cut big_push's point-mass p99 from 14.7 to 7.9 ms
# (3-4 QPs per period after its push, then 2) and the multibody push runs reached, but
# push_levels reached 71/72 (5x at 30°, 0.5 s failed; 430 failed MPC periods against
# 359) and multibody obstacle_dead_ahead came 1.5 cm into a security radius.
LIFTED_FAMILIES = ("moment_definition",)

# The families `formulation.update_program` writes between MPC solves; the SQP's QP path
# re-reads only these (and the friction rows on a height map, whose normals follow the
# guessed footholds).
UPDATED_FAMILIES = (
    "dynamics",
    "initial_state",
    "step_length_eq10",
    "fixed_foothold_eq11",
    "velocity_eq4",
    "terminal",
)


class _QpWriter:
    """What `formulation.update_program` writes between MPC solves, written straight
    into the numbers of the program's QP structure (`qp_structure.QpStructure`): the
    dynamics rows' right-hand side (the push estimate), the initial state and the fixed
    foothold (box equalities), the first step's length rows (Eq. 10, their bounds) and
    leg length bounds (Eq. 9), the take-off reach rows' ρ (opt-in), the velocity
    references (Eq. 4) and the terminal target (linear cost terms). Slots are found
    once per structure; per period only numbers are scattered, no Drake binding is read
    or written (the program itself keeps its build-time numbers for these families;
    `write` says when the slow path is needed).
    """

    def __init__(self, form):
        self.structure = S = form.sqp_solver().structure
        b = form.bindings
        # The dynamics rows' right-hand side (the push estimate, scenario.MpcPushEstimate).
        self.dynamics_rows = S.linear_rows(b["dynamics"][0])
        self.c0 = S.box_equality_slots(b["initial_state"][0])
        self.v0 = S.box_equality_slots(b["initial_state"][1])
        fixed = b["fixed_foothold_eq11"]
        self.p0 = S.box_equality_slots(fixed[0]) if fixed else None
        steps = b["step_length_eq10"]
        self.step_rows = S.linear_rows(steps[0]) if steps else None
        # Eq. (9)'s rows at the knots of step 0 (their r_low and r_upp,
        # `first_step_leg_bounds`).
        legs = b.get("leg_length_eq9") or []
        self.first_leg_rows = np.array(
            [
                S.rows_of(legs[i])[0] - S.m_lin
                for i, (_k, j) in enumerate(form.x.stance_knots())
                if j == form.x.stance_knots()[0][1] and i < len(legs)
            ],
            dtype=int,
        )
        # ... and the constant d² of a pair on two levels those rows carry (leg_rows).
        shifts = leg_rows.pair_leg_shifts(form.spec, C.pair_pieces)
        knots = [kj for i, kj in enumerate(form.x.stance_knots()) if i < len(legs)]
        first = [kj for kj in knots if kj[1] == form.x.stance_knots()[0][1]]
        self.first_leg_constants = leg_rows.row_constants(shifts, first)
        # The take-off reach rows (`planner.takeoff_rows.in_mpc`): ρ² - |w|² each, so the
        # period's relaxed ρ (`takeoff_rows.measured_takeoff_rows`) is a number written.
        reach = b.get("takeoff_reach_eq9") or []
        self.takeoff_rows = np.array([S.rows_of(r)[0] - S.m_lin for r in reach], dtype=int)
        self.takeoff_constants = np.zeros(len(reach))
        if reach:
            built = float(form.spec.takeoff_rows.reach) ** 2
            ubs = [float(r.evaluator().upper_bound()[0]) for r in reach]
            self.takeoff_constants = built - np.array(ubs)
        # Eq. (8)'s CoM height rows at the knots of step 0 (`first_step_height_min`).
        heights = b["com_bounds_eq8"][1:]
        self.first_height_rows = np.zeros(0, dtype=int)
        self.height_rows = self.height_steps = np.zeros(0, dtype=int)
        if heights:
            rows, all_knots = S.linear_rows(heights[0]), form.x.stance_knots()
            on_first = [kj[1] == all_knots[0][1] for kj in all_knots]
            self.first_height_rows = np.arange(rows.start, rows.stop)[on_first]
            # ... and every stance knot's with its step (`step_height_mins`).
            self.height_rows = np.arange(rows.start, rows.stop)
            self.height_steps = np.array([j for _k, j in all_knots], dtype=int)
        self.velocity = np.array([S.cost_index(v) for v in b["velocity_eq4"]], dtype=int)
        self.terminal = np.array([S.cost_index(t) for t in b["terminal"]], dtype=int)
        # The coefficients that depend on the headings and weights alone, as built.
        self.headings = np.array(form.spec.headings, dtype=float)
        self.weights = form.spec.weights
        self.velocity_Q = J.velocity_cost_all(form.spec)[0]

    def write(self, form, spec: ProblemSpec) -> bool:
        """Writes `spec`'s numbers; False (nothing written) when more than these would
        change (new headings or weights: other coefficients), for `update_program`."""
        S = self.structure
        if (
            not np.array_equal(spec.headings, self.headings)
            or (spec.weights is not self.weights and spec.weights != self.weights)
            or (spec.fixed_first_foothold is None) != (self.p0 is None)
        ):
            return False
        step_lb, step_ub = C.step_length_bounds(form.x, spec)  # same A, new bounds
        # Eq. (4)'s velocity terms ½ vᵀQv + bᵀv + c with Q as built: b = -Q ṽ,
        # c = ½ ṽᵀQṽ (costs.velocity_cost_coefficients).
        ref = np.asarray(spec.reference_velocity, dtype=float)
        lin = -np.einsum("kij,kj->ki", self.velocity_Q, ref)
        const = -0.5 * np.einsum("ki,ki->k", ref, lin)
        rhs = C.dynamics_rhs(form.x.num_samples, spec.schedule.dt, spec.external_acceleration)
        S.set_row_bounds(self.dynamics_rows, rhs, rhs)
        S.set_box_equalities(self.c0, spec.initial_position)
        S.set_box_equalities(self.v0, spec.initial_velocity)
        if self.p0 is not None:
            S.set_box_equalities(self.p0, spec.fixed_first_foothold)
        if self.step_rows is not None:
            S.set_row_bounds(self.step_rows, step_lb, step_ub)
        if self.first_leg_rows.size:
            low, upp = C.first_step_leg_bounds(spec)
            S.quad.lb[self.first_leg_rows] = low - self.first_leg_constants
            S.quad.ub[self.first_leg_rows] = upp - self.first_leg_constants
        if self.takeoff_rows.size:
            rho2 = float(spec.takeoff_rows.reach) ** 2
            S.quad.ub[self.takeoff_rows] = rho2 - self.takeoff_constants
        if spec.step_height_mins is not None and self.height_rows.size:
            S.lin_lb[self.height_rows] = height_mins_eq8(spec, self.height_steps)
        elif self.first_height_rows.size:
            S.lin_lb[self.first_height_rows] = first_step_height_min(spec)
        groups = [(self.velocity, lin, const)]
        if self.terminal.size:
            _Q, b_t, c_t = J.terminal_cost_coefficients(spec)
            groups.append((self.terminal, b_t[None, :], np.array([c_t])))
        S.set_linear_costs(*groups)
        return True


def _first_stage(form) -> np.ndarray:
    """The variables of the applied sample: its acceleration c̈_0, the state it leads
    to (c_1, ċ_1) and, in stance, its moments μ_0, μ⁺_0 (the real-time iterate is
    accepted on the rows that involve them, `SqpSolver.solve`). Cached on the form."""
    cols = getattr(form, "_first_stage", None)
    if cols is None:
        x = form.x
        cols = [x.ia(0, i) for i in range(3)]
        cols += [x.ic(1, i) for i in range(3)] + [x.iv(1, i) for i in range(3)]
        if x.moment_intervals and x.moment_intervals[0][0] == 0:
            cols += [x.imu(0, i) for i in range(3)] + [x.imu_end(0, i) for i in range(3)]
        cols = form._first_stage = np.array(cols, dtype=int)
    return cols
