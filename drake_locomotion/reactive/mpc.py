"""The receding-horizon program of the paper's Sec. 4: the long-term formulation over the
next `horizon_steps` step durations, from the measured CoM state, tracking the vector
field's velocity sequence (Eq. 25), with every constraint that applies (leg, step, CoP,
support line, terrain, obstacles including those the long-term plan did not know,
aerial phases).

The MPC keeps its own stepping clock (step index, sample within the step): the robot
keeps stepping with the long-term plan's gait, step by step, however late it runs, and
takes as many steps as it needs. A step's gait and durations are those of the long-term
step with the same index (the last one beyond the plan's end). The foothold of a step
in contact stays fixed (Eq. 11 across solves): it is chosen by the solve at the step's
first sample and held from then on.

Programs are built once per horizon structure (the split of the horizon into steps,
which changes with the sample within the step), all of them when the MPC starts tracking
a plan (`prebuild`), so that no control period pays for a build; between solves only the
numbers change (`formulation.update_program`, then the SQP re-reads just the bindings
that moved, `UPDATED_FAMILIES`). Warm start: the previous solution shifted
by one period, and for steps it did not cover, the long-term footholds at the matching
reference time (the time at the CoM's projection onto the long-term path), as the paper
warm-starts from the long-term footholds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from drake_locomotion.gait import schedule_from_steps
from drake_locomotion.planning.constraints import pair_pieces
from drake_locomotion.planning.formulation import (
    build_program,
    solution_vector_to_plan,
    update_program,
)
from drake_locomotion.planning.plan import Plan
from drake_locomotion.planning.problem import ProblemSpec
from drake_locomotion.planning.solve import solve
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.scenario import Scenario
from drake_locomotion.terrain import TerrainModel


@dataclass(frozen=True)
class MpcState:
    """The MPC's stepping clock and memory between solves."""

    # Index of the step in progress (0 = the long-term plan's first step) [-].
    step: int = 0
    # Sample within that step [-].
    sample_in_step: int = 0
    # Foothold of the step in progress once chosen, else None [m].
    foothold: np.ndarray | None = None
    # Foothold of the step before (the first step's length is measured from it) [m].
    previous_foothold: np.ndarray | None = None
    # The last successful solution, for the warm start and as a fallback.
    last: MpcSolution | None = None
    # The last iterate when it is newer than `last` (a real-time iterate that was not
    # applied), for the warm start only.
    iterate: MpcSolution | None = None
    # The last solve's quadratic-row multipliers by (family, knot, ordinal), for the
    # dual warm start.
    last_duals: dict | None = None
    # Failed solves in a row, and in all [-].
    consecutive_failures: int = 0
    total_failures: int = 0
    # The last period's time [s], measured CoM velocity [m/s] and applied c̈ [m/s²],
    # or None; and the push estimate ê (scenario.MpcPushEstimate) [m/s²].
    measured: tuple | None = None
    push_estimate: np.ndarray | None = None


@dataclass(frozen=True)
class StepClock:
    """Where the robot is in its stepping, at a solve (for viewers and controllers)."""

    # Step in progress and the sample within it [-].
    step: int
    sample_in_step: int
    # Stance and aerial samples of that step [-].
    stance_samples: int
    aerial_samples: int
    # Support kind and pair parity of the step ("diagonal", "same_side", "point"; 0/1).
    support: str
    parity: int
    # Heading of the step [rad].
    heading: float
    # Footholds of the step before, and of the next step as planned now, or None [m].
    previous_foothold: np.ndarray | None
    next_foothold: np.ndarray | None
    # Support kind of the step before and of the next step.
    previous_support: str
    next_support: str


@dataclass
class MpcSolution:
    """One MPC solve."""

    success: bool
    status: str
    # Wall time of this solve, including the update of the program [s].
    solve_time_s: float
    # c̈ to apply over [t, t + T) [m/s²].
    acceleration: np.ndarray
    # The predicted horizon, with absolute times [s].
    horizon: Plan
    # Foothold of the step in progress (None in flight) [m].
    current_foothold: np.ndarray | None
    in_stance: bool
    # Index of the step in progress [-].
    step: int
    # Global step index of the horizon's first step [-].
    first_step: int
    # Time of the solve [s].
    time: float = 0.0
    # Failed solves in a row, this one included [-].
    consecutive_failures: int = 0
    # The stepping clock at this solve.
    clock: StepClock | None = None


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


def _flatten(bindings):
    for b in bindings:
        if isinstance(b, (list, tuple)):
            yield from _flatten(b)
        else:
            yield b


def _accelerations_at(plan: Plan, t: np.ndarray) -> np.ndarray:
    """The plan's (piecewise-constant) CoM acceleration at each time of `t`, zero
    after its end (as `Plan.sample`), vectorized [m/s²]."""
    rel = np.asarray(t, dtype=float) - plan.times[0]
    k = np.clip(np.floor(rel / plan.dt).astype(int), 0, plan.num_samples - 1)
    acc = plan.com_acceleration[k].copy()
    acc[rel >= plan.times[-1] - plan.times[0]] = 0.0
    return acc


class Mpc:
    """Receding-horizon point-mass program, tracking the vector field."""

    def __init__(self, scenario: Scenario, long_term: Plan):
        self.scenario = scenario
        self.dt = long_term.dt
        self.terrain = TerrainModel(scenario.terrain)
        # Every obstacle, including those unknown to the long-term planner.
        self.obstacles = list(scenario.obstacles)
        self._cache: dict = {}
        self.solver = scenario.mpc.solver
        self._set_plan(long_term)
        first = self._step_layout(0)
        self.horizon_samples = scenario.mpc.horizon_steps * (first[0] + first[1])
        self.prebuild()

    def reset(self, long_term: Plan) -> None:
        """Tracks a new long-term plan (after a re-plan); cached programs are dropped
        since the headings may have changed, and the new plan's are built."""
        self._set_plan(long_term)
        self.prebuild()

    def prebuild(self) -> int:
        """Builds the program (and its QP structure) of every horizon structure the
        plan can visit: each sample of each step, from the first step to a horizon past
        the plan's last one, from the plan's own state there. Returns how many."""
        S = len(self.plan.footholds)
        state0 = self.initial_state()
        for j in range(S + self.scenario.mpc.horizon_steps + 1):
            n_st, n_ae, *_ = self._step_layout(j)
            for s in range(n_st + n_ae):
                k = (
                    int(np.flatnonzero(self.plan.step_of_sample == j)[0])
                    if j < S
                    else self.plan.num_samples
                )
                tau = min(self.plan.duration, (k + s) * self.dt)
                c0, v0, _ = self.plan.sample(tau)
                previous = (
                    self.plan.footholds[j - 1]
                    if 0 < j <= S
                    else (state0.previous_foothold if j == 0 else self.plan.footholds[-1])
                )
                state = replace(
                    state0,
                    step=j,
                    sample_in_step=s,
                    foothold=self.plan.footholds[min(j, S - 1)].copy(),
                    previous_foothold=np.asarray(previous, dtype=float),
                )
                steps = self._horizon_steps(state)
                fixed = state.foothold if s > 0 else None
                spec = self._spec(
                    state, steps, c0, v0, np.tile(v0, (self.horizon_samples, 1)), tau, fixed
                )
                key = self._key(steps, fixed, spec)
                if key not in self._cache:
                    form = build_program(spec)
                    if self.solver.name == "sqp":
                        # One iteration sets up the QP solver objects of this structure.
                        prime = replace(self.solver.sqp, max_iterations=1)
                        self._quad_row_keys(form)
                        self._updated_bindings(form)
                        form.sqp_solver().solve(
                            form.prog.GetInitialGuess(form.prog.decision_variables()), prime
                        )
                    self._cache[key] = form
        return len(self._cache)

    def _updated_bindings(self, form) -> list:
        """The bindings `update_program` writes, cached on the form."""
        bindings = getattr(form, "_updated_bindings", None)
        if bindings is None:
            height_map = self.terrain.kind == "height_map"
            families = UPDATED_FAMILIES + (("friction",) if height_map else ())
            bindings = list(_flatten(form.bindings[f] for f in families))
            form._updated_bindings = bindings
        return bindings

    def _quad_row_keys(self, form) -> list:
        """Per quadratic row of `form` (SqpSolver order): (family, knot, ordinal), the
        knot being the first CoM knot the row involves (None for rows on footholds
        alone), cached on the form."""
        keys = getattr(form, "_quad_row_keys", None)
        if keys is None:
            # Evaluators are matched by identity: the wrappers are kept alive in
            # `alive` while the map is in use, so that pybind11 hands out the same
            # Python object (and id) for each (a temporary's id may be reused).
            alive, family_of = [], {}
            for family, bindings in form.bindings.items():
                for b in _flatten(bindings):
                    e = b.evaluator()
                    alive.append(e)
                    family_of[id(e)] = family
            c_end = form.x.c.size
            count: dict = {}
            keys = []
            for b in form.sqp_solver().quad.bindings:
                ids = np.asarray(form.prog.FindDecisionVariableIndices(b.variables()))
                on_c = ids[ids < c_end]
                knot = int(on_c.min()) // 3 if on_c.size else None
                family = family_of.get(id(b.evaluator()), "")
                ordinal = count.get((family, knot), 0)
                count[(family, knot)] = ordinal + 1
                keys.append((family, knot, ordinal))
            form._quad_row_keys = keys
        return keys

    def _shifted_multipliers(self, form, state: MpcState):
        """The quadratic rows' multipliers of the last solve, shifted by one period
        (the row at knot k now was at knot k + 1 then), zero where there is none."""
        memory = state.last_duals
        if self.solver.name != "sqp" or memory is None:
            return None
        return np.array(
            [
                memory.get((f, None if k is None else k + 1, r), 0.0)
                for f, k, r in self._quad_row_keys(form)
            ]
        )

    def _key(self, steps, fixed, spec):
        return (
            tuple(steps),
            fixed is not None,
            spec.previous_foothold is not None,
            self._regions(spec),
        )

    def _set_plan(self, long_term: Plan) -> None:
        self.plan = long_term
        self._cache.clear()
        sos = long_term.step_of_sample
        S = len(long_term.footholds)
        self._n_stance = np.array([np.count_nonzero(sos == j) for j in range(S)])
        self._n_aerial = np.zeros(S, dtype=int)
        for j in range(S):
            idx = np.flatnonzero(sos == j)
            end = idx[-1] + 1
            k = end
            while k < len(sos) and sos[k] == -1:
                k += 1
            self._n_aerial[j] = k - end

    def initial_state(self) -> MpcState:
        """Standing at the plan's start, about to take the first step."""
        return MpcState(previous_foothold=np.asarray(self.plan.initial_foothold, dtype=float))

    # -- the horizon's structure ------------------------------------------------------
    def _step_layout(self, j: int):
        S = len(self.plan.footholds)
        i = min(j, S - 1)
        # Beyond the plan the robot keeps stepping like the last step (no flight).
        n_aerial = self._n_aerial[i] if j < S - 1 else 0
        return (
            int(self._n_stance[i]),
            int(n_aerial),
            self.plan.gait_kinds[i],
            self.plan.supports[i],
            # Pairs alternate as in the whole gait: a plan of the remaining task starts
            # at the gait's step plan.metadata["from_step"].
            (j + int(self.plan.metadata.get("from_step", 0))) % 2,
        )

    def _horizon_steps(self, state: MpcState):
        steps = []
        total = 0
        j = state.step
        s = state.sample_in_step
        n_st, n_ae, kind, support, pair = self._step_layout(j)
        first = (max(n_st - s, 0), n_ae - max(s - n_st, 0), kind, support, pair)
        steps.append(first)
        total += first[0] + first[1]
        while total < self.horizon_samples:
            j += 1
            n_st, n_ae, kind, support, pair = self._step_layout(j)
            take_st = min(n_st, self.horizon_samples - total)
            take_ae = min(n_ae, self.horizon_samples - total - take_st)
            steps.append((take_st, take_ae, kind, support, pair))
            total += take_st + take_ae
        if total > self.horizon_samples:  # the first step alone is longer than the horizon
            n_st, n_ae = first[0], first[1]
            n_st = min(n_st, self.horizon_samples)
            steps[0] = (n_st, self.horizon_samples - n_st, *first[2:])
        return steps

    def _reference_foothold(self, t: float) -> np.ndarray:
        """The long-term foothold in use (or last used) at long-term time t."""
        plan = self.plan
        k = int(np.clip(np.floor(t / plan.dt), 0, plan.num_samples - 1))
        sos = plan.step_of_sample
        while k > 0 and sos[k] < 0:
            k -= 1
        return plan.footholds[max(sos[k], 0)].copy()

    # -- one solve -------------------------------------------------------------------
    def solve(
        self,
        state: MpcState,
        com_position,
        com_velocity,
        desired_velocity,
        reference_time: float,
        t: float = 0.0,
        halt: bool = False,
    ) -> tuple[MpcState, MpcSolution]:
        """Solves the horizon from the measured CoM state, tracking `desired_velocity`
        (n, 3), with the long-term reference at `reference_time` (Eq. 22-25). With
        `halt`, the terminal pull holds the CoM where it is, so the robot stops."""
        t0 = time.perf_counter()
        c0 = np.asarray(com_position, dtype=float)
        v0 = np.asarray(com_velocity, dtype=float)
        state = replace(state, push_estimate=self._push_estimate(state, t, v0))
        steps = self._horizon_steps(state)
        fixed = state.foothold if state.sample_in_step > 0 else None
        spec = self._spec(state, steps, c0, v0, desired_velocity, reference_time, fixed)
        if halt:
            spec.terminal_position = c0[:2].copy()
        key = self._key(steps, fixed, spec)
        form = self._cache.get(key)
        if form is None:  # a structure the plan did not foresee (a step terrain region)
            form = build_program(spec)
            self._cache[key] = form
        else:
            update_program(form, spec)
            if self.solver.name == "sqp":
                form.sqp_solver().refresh(self._updated_bindings(form))
        duals = self._shifted_multipliers(form, state)
        result = solve(form, self.solver, quad_multipliers=duals)
        if result.quad_multipliers is not None:
            keys = self._quad_row_keys(form)
            state = replace(state, last_duals=dict(zip(keys, result.quad_multipliers)))
        elapsed = time.perf_counter() - t0
        # Only physical solutions are applied: a converged solve, or one stopped at its
        # iteration limit whose every row (equalities and inequalities: contact,
        # friction, leg, CoP box, obstacles) holds within accept_violation.
        tol = self.scenario.mpc.accept_violation
        info = result.info
        within_tolerance = not result.success
        ok = result.success or (
            result.status.startswith("iteration limit") and info.get("max_violation", np.inf) <= tol
        )
        if (
            not ok
            and result.status.startswith("iteration limit")
            and info.get("elastic_steps", 1) == 0
        ):
            # Not applied, but carried: the next period's warm start continues from this
            # iterate (real-time iteration), not from an older solution.
            carried = solution_vector_to_plan(form, result.z, {"status": result.status})
            carried.times = carried.times + t
            state = replace(
                state,
                iterate=MpcSolution(
                    False,
                    result.status,
                    elapsed,
                    carried.com_acceleration[0].copy(),
                    carried,
                    None,
                    bool(carried.step_of_sample[0] >= 0),
                    state.step,
                    state.step,
                    time=t,
                ),
            )
        if ok:
            horizon = solution_vector_to_plan(form, result.z, {"status": result.status})
            horizon.times = horizon.times + t
            solution = MpcSolution(
                success=True,
                status=("within accept_violation: " if within_tolerance else "") + result.status,
                solve_time_s=elapsed,
                acceleration=horizon.com_acceleration[0].copy(),
                horizon=horizon,
                current_foothold=horizon.footholds[0].copy() if steps[0][0] > 0 else None,
                in_stance=bool(horizon.step_of_sample[0] >= 0),
                step=state.step,
                first_step=state.step,
                time=t,
                clock=self._clock(
                    state, horizon.footholds[1] if len(horizon.footholds) > 1 else None
                ),
            )
            return self._advance(state, solution, True, v0), solution
        return self.failure(
            state, result.status, elapsed, reference_time, t, com_velocity=v0, com_position=c0
        )

    def _predicted_push(self, state: MpcState, num_samples: int) -> np.ndarray:
        """The push estimate over the horizon's samples, fading as exp(-t_k / τ) from
        the sample's midpoint t_k, shape (N, 3) [m/s²]."""
        estimate = np.zeros(3) if state.push_estimate is None else state.push_estimate
        t_mid = (np.arange(num_samples) + 0.5) * self.dt
        fade = np.exp(-t_mid / self.scenario.mpc.push_estimate.fade_time)
        return fade[:, None] * np.asarray(estimate, dtype=float)[None, :]

    def _push_estimate(self, state: MpcState, t: float, v) -> np.ndarray:
        """ê after the measurement ċ(t) (scenario.MpcPushEstimate): the part of the
        velocity change over the last period that the c̈ applied then does not explain,
        horizontal, low-passed with the gain β and bounded [m/s²]. Zero before the
        second period; held when the last period was not one control period long."""
        config = self.scenario.mpc.push_estimate
        estimate = np.zeros(3) if state.push_estimate is None else state.push_estimate
        if config.gain == 0 or state.measured is None:
            return estimate
        t_last, v_last, applied = state.measured
        elapsed = t - t_last
        if not 0.5 * self.dt < elapsed < 1.5 * self.dt:
            return estimate
        residual = (np.asarray(v, dtype=float) - v_last) / elapsed - applied
        residual[2] = 0.0  # pushes are horizontal; the height is the contact's to hold
        new = estimate + config.gain * (residual - estimate)
        limit = config.max_acceleration
        return np.clip(new, -limit, limit)

    def _spec(self, state, steps, c0, v0, desired_velocity, tau, fixed) -> ProblemSpec:
        sc = self.scenario
        schedule = schedule_from_steps(steps, self.dt)
        N = schedule.num_samples
        headings = np.full(
            len(steps), float(self.plan.headings[min(state.step, len(self.plan.headings) - 1)])
        )
        ref = np.zeros((N, 3))
        dv = np.atleast_2d(np.asarray(desired_velocity, dtype=float))
        m = min(N, len(dv))
        ref[:m, : dv.shape[1]] = dv[:m]
        if m < N:
            ref[m:] = ref[m - 1] if m else 0.0
        # Warm start: previous solution shifted by one period; else the long-term plan at
        # the reference time, offset to the measured CoM.
        # Accelerations integrated from the measured state, so the guess satisfies the
        # dynamics rows; stance/aerial as the schedule says.
        times = np.arange(N) * self.dt
        last = state.iterate if state.iterate is not None else state.last
        offset = c0 - self.plan.sample(tau)[0]
        if last is not None:
            acc = _accelerations_at(last.horizon, last.time + self.dt + times + 0.5 * self.dt)
        else:
            acc = _accelerations_at(self.plan, tau + times + 0.5 * self.dt)
        acc[~schedule.stance] = GRAVITY
        stance_acc = acc[schedule.stance]
        stance_acc[:, 2] = np.maximum(stance_acc[:, 2], GRAVITY[2] + 0.5)
        acc[schedule.stance] = stance_acc
        footholds = np.zeros((len(steps), 3))
        k0 = 0
        for i, (n_st, n_ae, *_rest) in enumerate(steps):
            g = state.step + i
            mid = (k0 + n_st / 2.0) * self.dt
            if i == 0 and fixed is not None:
                footholds[i] = fixed
            elif (
                last is not None
                and 0 <= g - last.first_step < len(last.horizon.footholds)
                and not (
                    i == len(steps) - 1 and g - last.first_step == len(last.horizon.footholds) - 1
                )
            ):
                footholds[i] = last.horizon.footholds[g - last.first_step]
            else:
                p = self._reference_foothold(tau + mid)
                p[:2] += offset[:2]
                footholds[i] = p
            k0 += n_st + n_ae
        footholds[:, 2] = self.terrain.height(footholds[:, 0], footholds[:, 1])
        if fixed is not None:
            footholds[0] = fixed
        horizon_end = tau + N * self.dt
        terminal = self.plan.sample(min(horizon_end, self.plan.duration))[0][:2]
        return ProblemSpec(
            robot=sc.robot,
            weights=sc.costs,
            terrain=self.terrain,
            schedule=schedule,
            headings=headings,
            obstacles=self.obstacles,
            initial_position=c0,
            initial_velocity=v0,
            previous_foothold=None
            if fixed is not None
            else (
                np.asarray(state.previous_foothold, dtype=float)
                if state.previous_foothold is not None
                else None
            ),
            reference_velocity=ref,
            fixed_first_foothold=None if fixed is None else np.asarray(fixed, dtype=float),
            guess_positions=None,
            guess_accelerations=acc,
            guess_footholds=footholds,
            terminal_position=terminal,
            terminal_weight=sc.mpc.terminal_weight,
            # The strip of Eq. (13) is the foot's (scenario.MpcSupportLine).
            support_line_half_width=sc.mpc.support_line.half_width,
            first_sample_half_width=sc.mpc.support_line.current_sample_half_width,
            external_acceleration=self._predicted_push(state, N),
            name="mpc",
        )

    def _regions(self, spec: ProblemSpec):
        """The terrain pieces each foot is assigned to (part of a program's structure
        on a step terrain, see constraints.add_terrain_eq15)."""
        if self.terrain.kind != "step":
            return ()
        return tuple((a.z0, b.z0) for a, b in pair_pieces(spec))

    def failure(
        self,
        state: MpcState,
        status: str,
        elapsed: float,
        reference_time: float,
        t: float,
        com_velocity=None,
        com_position=None,
    ) -> tuple[MpcState, MpcSolution]:
        """A failed solve (or one that raised, reported by the caller): the clock
        advances, the failure is counted, and the robot keeps following the last
        solution shifted to now (see `_fallback`)."""
        solution = self._fallback(
            state, status, elapsed, reference_time, t, com_velocity, com_position
        )
        solution.consecutive_failures = state.consecutive_failures + 1
        return self._advance(state, solution, False, com_velocity), solution

    def _fallback(
        self,
        state: MpcState,
        status: str,
        elapsed: float,
        tau: float,
        t: float,
        com_velocity=None,
        com_position=None,
    ) -> MpcSolution:
        """Keep following the last solution, shifted to now, for at most
        `mpc.max_consecutive_failures` periods in a row (an open-loop plan made from a
        state the robot has left is not followed further); without one, or after
        them, brake."""
        last = state.last
        fresh = state.consecutive_failures < self.scenario.mpc.max_consecutive_failures
        if last is not None and t < last.horizon.times[-1] and fresh:
            acceleration = last.horizon.sample(t)[2]
            horizon = last.horizon
            k = int(
                np.clip(np.floor((t - horizon.times[0]) / horizon.dt), 0, horizon.num_samples - 1)
            )
            in_stance = bool(horizon.step_of_sample[k] >= 0)
        else:
            # Nothing to follow. The contact schedule still holds: in flight no force
            # (c̈ = g); in stance brake the CoM within the friction pyramid and bring it
            # back to the nominal height.
            n_st, _n_ae, *_ = self._step_layout(state.step)
            in_stance = state.sample_in_step < n_st
            acceleration = (
                self._braking_acceleration(com_velocity, com_position)
                if in_stance
                else GRAVITY.copy()
            )
            horizon = last.horizon if last is not None else self.plan
        return MpcSolution(
            success=False,
            status=status,
            solve_time_s=elapsed,
            acceleration=np.asarray(acceleration, dtype=float),
            horizon=horizon,
            current_foothold=state.foothold,
            in_stance=in_stance,
            step=state.step,
            first_step=last.first_step if last is not None else state.step,
            time=t,
            clock=last.clock
            if last is not None and last.clock is not None and last.clock.step == state.step
            else self._clock(state, None),
        )

    def _clock(self, state: MpcState, next_foothold) -> StepClock:
        n_st, n_ae, _kind, support, pair = self._step_layout(state.step)
        previous = (
            self._step_layout(state.step - 1) if state.step > 0 else (0, 0, "", support, 1 - pair)
        )
        nxt = self._step_layout(state.step + 1)
        return StepClock(
            step=state.step,
            sample_in_step=state.sample_in_step,
            stance_samples=n_st,
            aerial_samples=n_ae,
            support=support,
            parity=pair,
            heading=float(self.plan.headings[min(state.step, len(self.plan.headings) - 1)]),
            previous_foothold=None
            if state.previous_foothold is None
            else np.asarray(state.previous_foothold, dtype=float),
            next_foothold=None
            if next_foothold is None
            else np.asarray(next_foothold, dtype=float).copy(),
            previous_support=previous[3],
            next_support=nxt[3],
        )

    def _planned_foothold(self, state: MpcState):
        last = state.last
        if last is not None and 0 <= state.step - last.first_step < len(last.horizon.footholds):
            return last.horizon.footholds[state.step - last.first_step].copy()
        return state.previous_foothold

    def _braking_acceleration(self, com_velocity, com_position=None) -> np.ndarray:
        """The brake [m/s²]: vertically a critically damped pull (2 rad/s) to the nominal
        height over the ground, within ±g/2, when the position is known (else no vertical
        acceleration); horizontally -2 ċ_xy within half the friction pyramid of that
        normal force. Zero without a measured velocity."""
        if com_velocity is None:
            return np.zeros(3)
        g = float(-GRAVITY[2])
        v = np.asarray(com_velocity, dtype=float)
        a = np.zeros(3)
        if com_position is not None:
            c = np.asarray(com_position, dtype=float)
            ground = float(self.terrain.height(c[0], c[1]))
            height_error = c[2] - ground - self.scenario.robot.nominal_com_height
            a[2] = np.clip(-4.0 * height_error - 4.0 * v[2], -0.5 * g, 0.5 * g)
        limit = 0.5 * (self.scenario.robot.friction_coefficient or 0.5) * (a[2] + g)
        a[:2] = np.clip(-2.0 * v[:2], -limit, limit)
        return a

    def _advance(
        self, state: MpcState, solution: MpcSolution, ok: bool, com_velocity=None
    ) -> MpcState:
        n_st, n_ae, *_ = self._step_layout(state.step)
        foothold = state.foothold
        if state.sample_in_step == 0 and ok:
            foothold = solution.horizon.footholds[0].copy()
        elif foothold is None and solution.current_foothold is not None:
            foothold = solution.current_foothold
        s = state.sample_in_step + 1
        step = state.step
        previous = state.previous_foothold
        if s >= n_st + n_ae:
            step += 1
            s = 0
            # The step's foothold; when no solve of the step chose one, the one the last
            # applied solution planned for it, or else the one before.
            previous = foothold if foothold is not None else self._planned_foothold(state)
            foothold = None
        return replace(
            state,
            step=step,
            sample_in_step=s,
            foothold=foothold,
            previous_foothold=previous,
            last=solution if ok else state.last,
            iterate=None if ok else state.iterate,
            consecutive_failures=0 if ok else state.consecutive_failures + 1,
            total_failures=state.total_failures + (0 if ok else 1),
            measured=None
            if com_velocity is None
            else (
                solution.time,
                np.asarray(com_velocity, dtype=float).copy(),
                np.asarray(solution.acceleration, dtype=float).copy(),
            ),
        )
