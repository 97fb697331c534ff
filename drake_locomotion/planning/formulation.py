"""The one assembler: `build_program(spec)` turns a ProblemSpec into a Drake
MathematicalProgram over the lifted variables, with every cost and constraint family of
the paper, and reads a solution back into a Plan.

Decision variables (Eq. 2, 20, lifted so that every row is sparse and at most bilinear):
c_k, ċ_k per knot k = 0..N; c̈_k per interval k = 0..N-1; p^f_j per step j; the
moment per unit mass μ = r × (c̈ - g) at both ends of every stance interval k (μ_i at
knot k and μ⁺_i at knot k + 1, both with the interval's c̈_k), so that the CoP box
(Eq. 12) and the support line (Eq. 13) hold at both ends of every sample; and the rise
Δz_j of each step's support line (the height of its front foot over its hind foot);
with free timing (scenario.StepTiming), the sample interval h_f of every free phase
(the stance or the aerial part of a step), last. The states are variables with exact
integration rows (not condensed), so the program grows linearly with N.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import MathematicalProgram

from drake_locomotion.gait import SNAP_FLIGHT
from drake_locomotion.planning import constraints as C
from drake_locomotion.planning import costs as J
from drake_locomotion.planning import obstacle_rows, takeoff_rows
from drake_locomotion.planning.plan import Plan
from drake_locomotion.planning.problem import ProblemSpec, guess_accelerations
from drake_locomotion.point_mass import GRAVITY, moment_per_mass


@dataclass
class Variables:
    """The decision variables, in the order they were created (so index arithmetic is
    exact): c (N+1, 3), ċ (N+1, 3), c̈ (N, 3), p^f (S, 3), μ (M, 3), μ⁺ (M, 3), Δz (S,),
    h (F,) (empty with fixed timing), s (1,) (the capture term's dead-band slack, empty
    without one)."""

    c: np.ndarray
    v: np.ndarray
    a: np.ndarray
    p: np.ndarray
    # Moment per unit mass at the first knot (μ) and at the last knot (μ⁺) of each
    # stance interval, with that interval's acceleration [m²/s²].
    mu: np.ndarray
    mu_end: np.ndarray
    # Rise of each step's support line: z of foot₊ minus z of foot₋ [m].
    dz: np.ndarray
    # (interval k, step j) of each moment row μ_i (and μ⁺_i).
    moment_intervals: list
    # (knot k, step j) pairs in stance: knots stance_begin..stance_end of each step.
    knots_in_stance: list
    # Sample interval of each free phase (Schedule.free_phases) [s].
    h: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=object))
    # The lateral capture offset beyond its dead band (costs.add_capture_cost_eq4) [m].
    s: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=object))

    @property
    def num_samples(self) -> int:
        return len(self.a)

    @property
    def num_steps(self) -> int:
        return len(self.p)

    @property
    def all(self) -> np.ndarray:
        return np.concatenate(
            [
                self.c.ravel(),
                self.v.ravel(),
                self.a.ravel(),
                self.p.ravel(),
                self.mu.ravel(),
                self.mu_end.ravel(),
                self.dz,
            ]
            + ([self.h] if self.h.size else [])
            + ([self.s] if self.s.size else [])
        )

    @property
    def num_vars(self) -> int:
        return (
            self.c.size
            + self.v.size
            + self.a.size
            + self.p.size
            + 2 * self.mu.size
            + self.dz.size
            + self.h.size
            + self.s.size
        )

    def ic(self, k: int, i: int) -> int:
        return 3 * k + i

    def iv(self, k: int, i: int) -> int:
        return self.c.size + 3 * k + i

    def ia(self, k: int, i: int) -> int:
        return self.c.size + self.v.size + 3 * k + i

    def ip(self, j: int, i: int) -> int:
        return self.c.size + self.v.size + self.a.size + 3 * j + i

    def imu(self, m: int, i: int) -> int:
        return self.c.size + self.v.size + self.a.size + self.p.size + 3 * m + i

    def imu_end(self, m: int, i: int) -> int:
        return self.imu(m, i) + self.mu.size

    def idz(self, j: int) -> int:
        return self.c.size + self.v.size + self.a.size + self.p.size + 2 * self.mu.size + j

    def ih(self, f: int) -> int:
        return self.idz(0) + self.dz.size + f

    def stance_knots(self):
        return self.knots_in_stance


@dataclass
class Formulation:
    """A built program with its variables and the bindings of each family."""

    prog: MathematicalProgram
    spec: ProblemSpec
    x: Variables
    # family name -> list of bindings
    bindings: dict = field(default_factory=dict)

    _sqp: object = None
    _decision_variables: np.ndarray | None = None

    def sqp_solver(self):
        """The SqpSolver of this program, compiled once and reused across solves."""
        if self._sqp is None:
            from drake_locomotion.planning.sqp import SqpSolver

            self._sqp = SqpSolver(self.prog)
        return self._sqp

    @property
    def decision_variables(self) -> np.ndarray:
        """The program's decision variables, read from Drake once."""
        if self._decision_variables is None:
            self._decision_variables = self.prog.decision_variables()
        return self._decision_variables

    @property
    def num_constraint_rows(self) -> int:
        return sum(b.evaluator().num_constraints() for b in self.prog.GetAllConstraints())


def _new_variables(prog: MathematicalProgram, spec: ProblemSpec) -> Variables:
    sched = spec.schedule
    N = sched.num_samples
    S = len(sched.steps)
    # Vectors reshaped row-major (Drake orders matrix variables column-major), so that
    # knot k's (x, y, z) are consecutive decision variables.
    c = prog.NewContinuousVariables(3 * (N + 1), "c").reshape(N + 1, 3)
    v = prog.NewContinuousVariables(3 * (N + 1), "v").reshape(N + 1, 3)
    a = prog.NewContinuousVariables(3 * N, "a").reshape(N, 3)
    p = prog.NewContinuousVariables(3 * S, "p").reshape(S, 3)
    moment_intervals = [
        (int(k), int(sched.step_of_sample[k])) for k in np.flatnonzero(sched.stance)
    ]
    mu = prog.NewContinuousVariables(3 * len(moment_intervals), "mu")
    mu_end = prog.NewContinuousVariables(3 * len(moment_intervals), "mu_end")
    dz = prog.NewContinuousVariables(S, "dz")
    h = (
        prog.NewContinuousVariables(len(sched.free_phases), "h")
        if sched.is_timed
        else np.zeros(0, dtype=object)
    )
    s = (
        prog.NewContinuousVariables(1, "s")
        if J.capture_has_dead_band(spec, S)
        else np.zeros(0, dtype=object)
    )
    return Variables(
        c,
        v,
        a,
        p,
        mu.reshape(-1, 3),
        mu_end.reshape(-1, 3),
        dz,
        moment_intervals,
        sched.stance_knots(),
        h,
        s,
    )


# Constraint families, in the order they are added; `check` evaluates the same families.
CONSTRAINT_FAMILIES = {
    "dynamics": lambda prog, x, spec: (
        C.add_dynamics_free_timing(prog, x, spec)
        if spec.schedule.is_timed
        else C.add_dynamics(prog, x, spec.schedule.dt, spec.external_acceleration)
    ),
    "initial_state": lambda prog, x, spec: C.add_initial_state(
        prog, x, spec.initial_position, spec.initial_velocity
    ),
    "acceleration_eq8": lambda prog, x, spec: C.add_acceleration_bounds_eq8(
        prog, x, spec, takeoff_rows.takeoff_upper_eq8(spec)
    ),
    "friction": C.add_friction_pyramid,
    "com_bounds_eq8": C.add_com_bounds_eq8,
    "leg_length_eq9": C.add_leg_length_eq9,
    # planner.takeoff_rows (no rows without it).
    "takeoff_reach_eq9": takeoff_rows.add_takeoff_reach_eq9,
    "takeoff_energy": takeoff_rows.add_takeoff_energy,
    "step_length_eq10": C.add_step_length_eq10,
    "moment_definition": C.add_moment_definition,
    "support_line_rise": C.add_support_line_rise,
    "cop_box_eq12": C.add_cop_box_eq12,
    "support_line_eq13": C.add_support_line_eq13,
    "terrain_eq15": C.add_terrain_eq15,
    "obstacles_eq16_17": obstacle_rows.add_obstacles_eq16_17,
    "torso_obstacles_eq16": obstacle_rows.add_torso_clearance_eq16,
    "final_boxes_eq18_19": C.add_final_boxes_eq18_19,
    "fixed_foothold_eq11": C.add_fixed_first_foothold,
    "timing": C.add_interval_bounds,
}

COST_TERMS = {
    "velocity_eq4": J.add_velocity_cost_eq4,
    "acceleration_eq4": J.add_acceleration_cost_eq4,
    "cop_eq5": J.add_cop_cost_eq5,
    "com_height_eq6": J.add_height_cost_eq6,
    "terminal": J.add_terminal_cost,
    "capture_eq4": J.add_capture_cost_eq4,
    "duration": J.add_duration_cost,
}


def flatten_bindings(bindings):
    """Every binding of `bindings`, a family's list that may nest lists or tuples (a
    family's `Formulation.bindings` entry), in order."""
    for b in bindings:
        if isinstance(b, (list, tuple)):
            yield from flatten_bindings(b)
        else:
            yield b


def build_program(spec: ProblemSpec) -> Formulation:
    """Assembles the program of Eq. (21) for `spec`, with its initial guess set."""
    prog = MathematicalProgram()
    x = _new_variables(prog, spec)
    form = Formulation(prog=prog, spec=spec, x=x)
    for name, add in CONSTRAINT_FAMILIES.items():
        form.bindings[name] = add(prog, x, spec)
    for name, add in COST_TERMS.items():
        form.bindings[name] = add(prog, x, spec)
    prog.SetInitialGuessForAllVariables(initial_guess(form))
    return form


def update_program(form: Formulation, spec: ProblemSpec) -> None:
    """Writes the numbers of a new `spec` into a built program, without rebuilding it.

    The spec must have the structure `form` was built for: the same schedule, headings,
    terrain regions, obstacles and the same optional parts (fixed first foothold,
    previous foothold, terminal target). What changes between MPC solves is updated: the
    initial state, the step-length rows from the previous foothold (Eq. 10), the fixed
    foothold (Eq. 11), the velocity references (Eq. 4), the terminal target and the
    known extra acceleration of the dynamics rows (when the spec has one).
    """
    b = form.bindings
    x = form.x
    if spec.external_acceleration is not None:
        rhs = C.dynamics_rhs(x.num_samples, spec.schedule.dt, spec.external_acceleration)
        b["dynamics"][0].evaluator().set_bounds(rhs, rhs)
    b["initial_state"][0].evaluator().set_bounds(spec.initial_position, spec.initial_position)
    b["initial_state"][1].evaluator().set_bounds(spec.initial_velocity, spec.initial_velocity)
    C.step_length_rows(x, spec).update(b["step_length_eq10"])
    # The terrain normal under a step comes from the guessed foothold on a height map
    # (elsewhere from the terrain pieces, which are part of the program's structure).
    if spec.terrain.kind == "height_map":
        C.friction_rows(x, spec).update(b["friction"])
    if spec.fixed_first_foothold is not None:
        p = np.asarray(spec.fixed_first_foothold, dtype=float)
        b["fixed_foothold_eq11"][0].evaluator().set_bounds(p, p)
    Q, lin, const = J.velocity_cost_all(spec)
    for k, binding in enumerate(b["velocity_eq4"]):
        binding.evaluator().UpdateCoefficients(Q[k], lin[k], const[k], is_convex=True)
    if b["terminal"]:
        b["terminal"][0].evaluator().UpdateCoefficients(
            *J.terminal_cost_coefficients(spec), is_convex=True
        )
    form.spec = spec
    form.prog.SetInitialGuessForAllVariables(initial_guess(form))


def _moment_index(x: Variables) -> tuple[np.ndarray, np.ndarray]:
    """The (interval k, step j) of each moment row as two index arrays, converted from
    `x.moment_intervals` once per list (the guess reads them every MPC period)."""
    cached = x.__dict__.get("_moment_index")
    if cached is None or cached[0] is not x.moment_intervals:
        ks, js = np.asarray(x.moment_intervals, dtype=int).T
        cached = (x.moment_intervals, ks, js)
        x.__dict__["_moment_index"] = cached
    return cached[1], cached[2]


def initial_guess(form: Formulation) -> np.ndarray:
    """The guess of the spec (positions and footholds) lifted to all variables, with
    velocities, accelerations and moments consistent with it."""
    spec, x = form.spec, form.x
    N = x.num_samples
    T = spec.schedule.dt
    if spec.schedule.is_timed:
        c, v, a = _timed_guess(spec)
    elif spec.guess_accelerations is not None:
        a = np.asarray(spec.guess_accelerations, dtype=float)
        # Exact integration of piecewise-constant accelerations (with the known extra
        # one e), in closed form: v_k = v_0 + T Σ_{i<k} (a_i + e),
        # c_k = c_0 + T Σ_{i<k} v_i + ½ T² Σ_{i<k} (a_i + e).
        total = a + (0.0 if spec.external_acceleration is None else spec.external_acceleration)
        zero = np.zeros((1, 3))
        v = spec.initial_velocity + T * np.concatenate([zero, np.cumsum(total, axis=0)])
        c = spec.initial_position + np.concatenate(
            [zero, np.cumsum(T * v[:-1] + 0.5 * T * T * total, axis=0)]
        )
    else:
        c = np.array(spec.guess_positions, dtype=float)
        v = np.gradient(c, T, axis=0)
        v[0] = spec.initial_velocity
        c[0] = spec.initial_position
        a = guess_accelerations(spec)
    p = np.asarray(spec.guess_footholds, dtype=float)
    mu = np.zeros((len(x.moment_intervals), 3))
    mu_end = np.zeros((len(x.moment_intervals), 3))
    if x.moment_intervals:
        ks, js = _moment_index(x)
        mu = moment_per_mass(c[ks] - p[js], a[ks])
        mu_end = moment_per_mass(c[ks + 1] - p[js], a[ks])
    dz = C.support_line_rises(spec, p)
    assert a.shape == (N, 3)
    parts = [c.ravel(), v.ravel(), a.ravel(), p.ravel(), mu.ravel(), mu_end.ravel(), dz]
    if spec.schedule.is_timed:
        parts.append(np.array([f.interval_guess for f in spec.schedule.free_phases]))
    if x.s.size:
        parts.append([J.capture_slack_guess(spec, c[-1], v[-1], p[-1])])
    return np.concatenate(parts)


def _timed_guess(spec: ProblemSpec):
    """(c, ċ, c̈) of the guess on a schedule with free phases, at the guessed intervals:
    the spec's guessed positions (or the exact integration of its guessed
    accelerations), velocities by central differences over the knot times (carried over
    zero-length intervals), accelerations from them (g in aerial intervals)."""
    sched = spec.schedule
    h = sched.intervals
    zero = np.zeros((1, 3))
    if spec.guess_accelerations is not None:
        a = np.asarray(spec.guess_accelerations, dtype=float)
        v = spec.initial_velocity + np.concatenate([zero, np.cumsum(h[:, None] * a, axis=0)])
        steps = h[:, None] * v[:-1] + 0.5 * (h * h)[:, None] * a
        c = spec.initial_position + np.concatenate([zero, np.cumsum(steps, axis=0)])
        return c, v, a
    c = np.array(spec.guess_positions, dtype=float)
    c[0] = spec.initial_position
    t = sched.times
    v = np.zeros_like(c)
    for k in range(1, len(c) - 1):
        span = t[k + 1] - t[k - 1]
        v[k] = (c[k + 1] - c[k - 1]) / span if span > 1e-9 else v[k - 1]
    v[0] = spec.initial_velocity
    v[-1] = v[-2]
    a = np.zeros((len(h), 3))
    moving = h > 1e-9
    a[moving] = (v[1:][moving] - v[:-1][moving]) / h[moving, None]
    a[~sched.stance] = GRAVITY
    return c, v, a


def solution_vector_to_plan(form: Formulation, z: np.ndarray, metadata: dict | None = None) -> Plan:
    """Reads a solution vector (ordered as `Variables.all`) into a Plan."""
    spec, x = form.spec, form.x
    n1 = x.c.size
    n2 = n1 + x.v.size
    n3 = n2 + x.a.size
    n4 = n3 + x.p.size
    sched = spec.schedule
    if sched.is_timed:
        return _timed_plan(form, z, metadata)
    return Plan(
        dt=sched.dt,
        mass=spec.robot.mass,
        times=sched.times.copy(),
        com_position=z[:n1].reshape(-1, 3).copy(),
        com_velocity=z[n1:n2].reshape(-1, 3).copy(),
        com_acceleration=z[n2:n3].reshape(-1, 3).copy(),
        footholds=z[n3:n4].reshape(-1, 3).copy(),
        step_of_sample=sched.step_of_sample.copy(),
        headings=np.asarray(spec.headings, dtype=float).copy(),
        support_lines=spec.support_lines,
        supports=[s.support for s in sched.steps],
        gait_kinds=[s.kind for s in sched.steps],
        initial_foothold=(
            np.asarray(spec.previous_foothold, dtype=float).copy()
            if spec.previous_foothold is not None
            else np.full(3, np.nan)
        ),
        metadata=dict(metadata or {}),
    )


# A free aerial phase shorter than this is no flight: its samples are left out of the
# Plan (their knots coincide to ~1e-7 m and m/s, inside check.TOLERANCE) [s].
NO_FLIGHT = 1e-7


def _timed_plan(form: Formulation, z: np.ndarray, metadata: dict | None) -> Plan:
    """The Plan of a program with free phases: knot times from the solved intervals; the
    samples of aerial phases that came out with no duration left out (the step walks);
    a walking trot step that flies is reported as a flying trot step. The metadata
    holds each step's stance and aerial durations ("step_timing")."""
    spec, x = form.spec, form.x
    sched = spec.schedule
    n1 = x.c.size
    n2 = n1 + x.v.size
    n3 = n2 + x.a.size
    n4 = n3 + x.p.size
    c = z[:n1].reshape(-1, 3)
    v = z[n1:n2].reshape(-1, 3)
    a = z[n2:n3].reshape(-1, 3)
    h_free = z[[x.ih(f) for f in range(x.h.size)]]
    phase = sched.phase_of_sample
    h = np.where(phase >= 0, h_free[np.maximum(phase, 0)], sched.dt)
    keep = np.ones(len(h), dtype=bool)
    for f, ph in enumerate(sched.free_phases):
        if ph.aerial and ph.num_samples * h_free[f] < NO_FLIGHT:
            keep[ph.first : ph.end] = False
    knots = np.concatenate([[True], keep])
    # The knot after a dropped sample goes; the one before it stays.
    times = np.concatenate([[0.0], np.cumsum(h[keep])])
    S = len(sched.steps)
    stance_time = np.zeros(S)
    aerial_time = np.zeros(S)
    for k, j in enumerate(sched.step_of_sample):
        if j >= 0:
            stance_time[j] += h[k]
        elif keep[k]:
            aerial_time[sched.last_step_of_sample[k]] += h[k]
    kinds = [
        "flying_trot" if s.kind == "walking_trot" and aerial_time[s.index] > 0 else s.kind
        for s in sched.steps
    ]
    meta = dict(metadata or {})
    meta["step_timing"] = {
        "stance_duration_s": stance_time.tolist(),
        "aerial_duration_s": aerial_time.tolist(),
        # A flight shorter than SNAP_FLIGHT is not one (a lengthened re-solve,
        # timing.lengthen_short_flights, may leave such; the closed loop drops them).
        "flight_steps": [int(j) for j in np.flatnonzero(aerial_time >= SNAP_FLIGHT)],
    }
    return Plan(
        dt=sched.dt,
        mass=spec.robot.mass,
        times=times,
        com_position=c[knots].copy(),
        com_velocity=v[knots].copy(),
        com_acceleration=a[keep].copy(),
        footholds=z[n3:n4].reshape(-1, 3).copy(),
        step_of_sample=sched.step_of_sample[keep].copy(),
        headings=np.asarray(spec.headings, dtype=float).copy(),
        support_lines=spec.support_lines,
        supports=[s.support for s in sched.steps],
        gait_kinds=kinds,
        initial_foothold=(
            np.asarray(spec.previous_foothold, dtype=float).copy()
            if spec.previous_foothold is not None
            else np.full(3, np.nan)
        ),
        metadata=meta,
    )
