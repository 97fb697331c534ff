"""The receding-horizon program of the paper's Sec. 4: the long-term formulation over the
next `horizon_steps` step durations, from the measured CoM state, tracking the vector
field's velocity sequence (Eq. 25), with every constraint that applies (leg, step, CoP,
support line, terrain, obstacles including those the long-term plan did not know,
aerial phases).

The MPC keeps its own stepping clock (step index, sample within the step): the robot
keeps stepping with the long-term plan's gait, however late it runs, and takes as many
steps as it needs. A step's gait and durations are those of the long-term step where the
robot is along the plan, not of the step with the same count (`progress_step`): each new
step takes the long-term step after the last one, unless the robot's reference time
(its projection onto the long-term path) is nearer the start of the one it just took,
and then repeats that one's gait; a robot delayed by pushes walks on up to a planned
jump instead of jumping early. Pairs keep alternating by count. Beyond the plan's end
the robot steps like its last step. The foothold of a step
in contact stays fixed (Eq. 11 across solves): it is chosen by the solve at the step's
first sample and held from then on.

Programs are built once per horizon structure (the split of the horizon into steps,
which changes with the sample within the step), all of them when the MPC starts tracking
a plan (`prebuild`, in `mpc_structures`), so that no control period pays for a build;
between solves only the numbers change: with the sqp solver they are written straight
into the QP structure's arrays (`_QpWriter`, in `qp_writer`), else (and when a heading
changes) `formulation.update_program` writes them into the program and the SQP re-reads
the bindings that moved (`UPDATED_FAMILIES`). Warm start: the previous solution (or the
last real-time iterate) shifted by one period, its quadratic rows' multipliers shifted by
one knot, and for steps it did not cover, the long-term footholds at the matching
reference time (the time at the CoM's projection onto the long-term path), as the paper
warm-starts from the long-term footholds. With the default real-time iteration, the
iterate is accepted on the rows of the applied sample (`_first_stage`,
`SqpSolver.solve`). A failed period falls back as `mpc_fallback` says; the state kept
between periods is `mpc_state`'s, and the push estimate `push_estimate`'s.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from drake_locomotion.planning.constraints import pair_pieces
from drake_locomotion.planning.formulation import (
    initial_guess,
    solution_vector_to_plan,
    update_program,
)
from drake_locomotion.planning.plan import Plan
from drake_locomotion.planning.problem import ProblemSpec, mpc_torso
from drake_locomotion.planning.solve import solve
from drake_locomotion.reactive import landing
from drake_locomotion.reactive import timing as step_timing
from drake_locomotion.reactive.mpc_fallback import FallbackControl
from drake_locomotion.reactive.mpc_spec import HorizonSpec
from drake_locomotion.reactive.mpc_state import (  # noqa: F401 - re-exported
    MpcSolution,
    MpcState,
    StepClock,
)
from drake_locomotion.reactive.mpc_structures import HorizonStructures
from drake_locomotion.reactive.push_estimate import PushEstimate
from drake_locomotion.reactive.qp_writer import (  # noqa: F401 - re-exported
    SOFT_FAMILIES,
    UPDATED_FAMILIES,
    _first_stage,
    _flatten,
    _QpWriter,
)
from drake_locomotion.reactive.warm_footholds import (
    foothold_at_predicted_com,
    reference_foothold,
)
from drake_locomotion.scenario import Scenario
from drake_locomotion.terrain import TerrainModel


class Mpc(HorizonSpec, HorizonStructures, FallbackControl, PushEstimate):
    """Receding-horizon point-mass program, tracking the vector field."""

    def __init__(self, scenario: Scenario, long_term: Plan):
        self.scenario = scenario
        self.dt = long_term.dt
        self.terrain = TerrainModel(scenario.terrain)
        # Every obstacle, including those unknown to the long-term planner.
        self.obstacles = list(scenario.obstacles)
        # The torso box kept clear of them too, or None (obstacle_avoidance.torso).
        self.torso = mpc_torso(scenario)
        self._cache: dict = {}
        self.solver = scenario.mpc.solver
        if (
            scenario.mpc.timing is not None
            and self.solver.name == "sqp"
            and self.solver.sqp.real_time
        ):
            # Timing adaptation compares the costs of differently timed horizons, which
            # only means something between converged solves: a real-time iterate's cost
            # mostly says how far its warm start was.
            self.solver = replace(
                self.solver,
                sqp=replace(
                    self.solver.sqp, real_time=False, hessian="augmented", max_iterations=5
                ),
            )
        # The push estimate (scenario.MpcPushEstimate) on the point mass only: under full
        # physics the c̈ the whole-body controller realizes differs from the commanded one
        # by its tracking error, which the estimate takes for a push (walk_flat under
        # multibody falls with it, reaches the target 1.3 cm off without it).
        self.push_estimate = scenario.mpc.push_estimate
        if scenario.simulation.plant != "point_mass":
            self.push_estimate = replace(self.push_estimate, gain=0.0)
        # The reference velocity at the contact clock's phase in horizons with flights
        # (`_clock_phase_shift_xy`) under full physics only: there it keeps jump_slope's
        # take-off speeds at the plan's (0.58, 0.56, 0.58 m/s against 0.55; unshifted
        # 0.53, 0.36, 0.07), but on the point mass step_transition's loop falls with it
        # (at 3.7 s, 0.87 m short) and reaches the target 2.0 cm off without it.
        self.clock_phase_reference = scenario.simulation.plant == "multibody"
        self.takeoff_phase = scenario.mpc.takeoff_phase  # reactive/timing.takeoff_hold
        self._set_plan(long_term)
        first = self._step_layout(0)
        self.horizon_samples = scenario.mpc.horizon_steps * (first[0] + first[1])
        self.prebuild()

    def reset(self, long_term: Plan) -> None:
        """Tracks a new long-term plan (after a re-plan): the new plan's structures are
        prebuilt, each taken over from the old plan's when it has the same key (the
        key holds the heading, and a program's other numbers are written each period),
        so a re-plan on the same gait and heading builds nothing; the rest are
        dropped."""
        old = dict(self._cache)
        self._set_plan(long_term)
        self.prebuild(reuse=old)

    def _set_plan(self, long_term: Plan) -> None:
        self.plan = long_term
        self._cache.clear()
        self._layouts, self._horizons = {}, {}  # `_step_layout`, `_kept_horizon_steps`
        sos = long_term.step_of_sample
        S = len(long_term.footholds)
        self._n_stance = np.array([np.count_nonzero(sos == j) for j in range(S)])
        # Long-term time at which each step's stance begins (the time of the path the
        # vector field's reference time is on) [s].
        self._step_starts = np.array(
            [long_term.times[np.flatnonzero(sos == j)[0]] for j in range(S)], dtype=float
        )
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

    def stance_of(self, state: MpcState) -> tuple:
        """(support, pair, stance samples) of `state`'s step under the plan tracked now,
        for `carried_state` after a `reset`."""
        n_st, _n_ae, _kind, support, pair = self._step_layout(state.step, state.plan_step)
        return support, pair, n_st

    def carried_state(self, old: MpcState, old_stance: tuple) -> MpcState:
        """The state after a re-plan (`reset`) that keeps the stance in progress in `old`
        (`old_stance` = `stance_of(old)` under the plan before): when the new plan's
        first step stands on the same pair with the same support, its clock starts at
        `old`'s sample within the step, on `old`'s foothold, so that the stance ends
        when it would have and the next step catches the CoM, instead of a whole new
        stance from a CoM at rest off its support line, where it can only fall away from
        the line (the inverted pendulum about it). Else `initial_state`."""
        state0 = self.initial_state()
        n_st, _n_ae, _kind, support, pair = self._step_layout(0, 0)
        old_support, old_pair, _old_n = old_stance
        s = int(old.sample_in_step)
        if old.foothold is None or (support, pair) != (old_support, old_pair) or not 0 < s < n_st:
            return state0
        return replace(
            state0,
            sample_in_step=s,
            foothold=np.asarray(old.foothold, dtype=float).copy(),
            foothold_measured=old.foothold_measured,
            previous_foothold=old.previous_foothold,
        )

    # -- the horizon's structure ------------------------------------------------------
    def _step_layout(self, j: int, plan_step: int | None = None):
        """(stance samples, aerial samples, gait kind, support, pair) of the run's step
        `j` taking the layout of long-term step `plan_step` (default j), kept until
        the plan changes (`_set_plan`)."""
        hit = self._layouts.get((j, plan_step))
        if hit is None:
            hit = self._layouts[(j, plan_step)] = self._new_step_layout(j, plan_step)
        return hit

    def _new_step_layout(self, j: int, plan_step: int | None):
        S = len(self.plan.footholds)
        p = j if plan_step is None else plan_step
        i = min(p, S - 1)
        # Beyond the plan the robot keeps stepping like the last step (no flight).
        n_aerial = self._n_aerial[i] if p < S - 1 else 0
        return (
            int(self._n_stance[i]),
            int(n_aerial),
            self.plan.gait_kinds[i],
            self.plan.supports[i],
            # Pairs alternate as in the whole gait: a plan of the remaining task starts
            # at the gait's step plan.metadata["from_step"].
            (j + int(self.plan.metadata.get("from_step", 0))) % 2,
        )

    def touchdown(self, state: MpcState, foothold: np.ndarray) -> MpcState:
        """`state` for a robot that stands on the next step while the clock is still in
        the flight of the step in progress (an early touchdown): the clock moves to the
        next step's first sample, with `foothold` (measured) fixed. Unchanged when the
        clock is not in a flight."""
        n_st, n_ae, *_ = self._step_layout(state.step)
        n_st -= state.stance_cut
        if n_ae == 0 or state.sample_in_step < n_st:
            return state
        previous = state.foothold if state.foothold is not None else self._planned_foothold(state)
        return replace(
            state,
            step=state.step + 1,
            sample_in_step=0,
            foothold=np.asarray(foothold, dtype=float),
            foothold_measured=True,
            previous_foothold=previous,
            stance_cut=state.next_cut,
            next_cut=0,
            held=0,
        )

    def takeoff(self, state: MpcState) -> MpcState:
        """`state` for a robot that left the ground in the last stance sample of a step
        a flight follows (an early take-off): the clock moves to the flight's first
        sample. Unchanged otherwise."""
        n_st, n_ae, *_ = self._step_layout(state.step)
        n_st -= state.stance_cut
        if n_ae == 0 or state.sample_in_step != n_st - 1:
            return state
        return replace(state, sample_in_step=n_st)

    def _horizon_steps(self, state: MpcState):
        steps = []
        total = 0
        j = state.step
        i = state.plan_step
        s = state.sample_in_step
        n_st, n_ae, kind, support, pair = self._step_layout(j, i)
        n_st -= state.stance_cut
        first = (max(n_st - s, 0), n_ae - max(s - n_st, 0), kind, support, pair)
        steps.append(first)
        total += first[0] + first[1]
        while total < self.horizon_samples:
            j += 1
            i += 1
            n_st, n_ae, kind, support, pair = self._step_layout(j, i)
            if j == state.step + 1:
                n_st -= state.next_cut
            take_st = min(n_st, self.horizon_samples - total)
            take_ae = min(n_ae, self.horizon_samples - total - take_st)
            steps.append((take_st, take_ae, kind, support, pair))
            total += take_st + take_ae
        if total > self.horizon_samples:  # the first step alone is longer than the horizon
            n_st, n_ae = first[0], first[1]
            n_st = min(n_st, self.horizon_samples)
            steps[0] = (n_st, self.horizon_samples - n_st, *first[2:])
        return steps

    def progress_step(self, state: MpcState, reference_time: float | None) -> int:
        """The long-term step the run's next step takes its gait from, when the step in
        progress (long-term step `state.plan_step`) ends: the next one, unless the
        long-term time `reference_time` [s] one period ahead is nearer the start of the
        step in progress than of the next (the robot is more than half a step late),
        then the same one again. Never a step further (a robot ahead does not skip a
        planned step); the count's next step without a reference time."""
        nxt = state.plan_step + 1
        if reference_time is None or nxt >= len(self._step_starts):
            return nxt
        tau = float(reference_time) + self.dt
        here, there = self._step_starts[state.plan_step], self._step_starts[nxt]
        return nxt if abs(there - tau) <= abs(tau - here) else state.plan_step

    def predicted_com_foothold(self, t: float, c0, ref, mid: float, n: int) -> np.ndarray:
        """The long-term foothold in use at long-term time t, kept at its offset from the
        plan's CoM about the CoM that `ref` (n samples) predicts `mid` seconds from c0
        (`warm_footholds.foothold_at_predicted_com`; mpc.reseed_at_predicted_com)."""
        planned_com = self.plan.sample(min(t, self.plan.duration))[0]
        k = min(round(mid / self.dt), n)
        return foothold_at_predicted_com(
            reference_foothold(self.plan, t), planned_com, c0, ref, self.dt, k
        )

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
        solver=None,
    ) -> tuple[MpcState, MpcSolution]:
        """Solves the horizon from the measured CoM state, tracking `desired_velocity`
        (n, 3), with the long-term reference at `reference_time` (Eq. 22-25). With
        `halt`, the terminal pull holds the CoM where it is, so the robot stops.
        `solver`: the solver options of this solve (default the MPC's)."""
        t0 = time.perf_counter()
        c0 = np.asarray(com_position, dtype=float)
        v0 = np.asarray(com_velocity, dtype=float)
        state = state.replaced(push_estimate=self._push_estimate(state, t, v0))
        state = step_timing.takeoff_hold(self.takeoff_phase, self, state, reference_time)
        steps = self._kept_horizon_steps(state)
        fixed = state.foothold if state.sample_in_step > 0 or state.foothold_measured else None
        spec = self._spec(state, steps, c0, v0, desired_velocity, reference_time, fixed, halt)
        if halt:
            spec.terminal_position = c0[:2].copy()
        key = self._key(steps, fixed, spec)
        form = self._cache.get(key)
        z0 = None
        if form is None:  # a structure the plan did not foresee (a step terrain region)
            form = self._build(spec, key)
            self._cache[key] = form
        elif not self._write(form, spec):
            update_program(form, spec)
            if self.solver.name == "sqp":
                form.sqp_solver().refresh(self._updated_bindings(form))
        else:
            form.spec = spec
            z0 = initial_guess(form)
        duals = self._shifted_multipliers(form, state)
        solver, qp_mode = landing.landing_solver(self, state, solver or self.solver), state.qp_mode
        sc_mpc = self.scenario.mpc
        flight = any(n_ae > 0 for _n_st, n_ae, *_ in steps)
        if solver.sqp.elastic_start and flight:
            # A horizon with a flight starts its QPs at the hard rows: with the elastic
            # start, jump_slope under full physics falls at 2.8 s on average over 7
            # start offsets, without it at 5.3 s (benchmarks/jump_robustness.py).
            carry = solver.sqp.real_time_elastic_carry if sc_mpc.flight_elastic_carry else 0
            solver, qp_mode = self._without_elastic_start(solver, carry), "hard"
        sqp = getattr(solver, "sqp", None)
        if state.consecutive_failures and sqp is not None and sqp.real_time_elastic_carry:
            if not sqp.real_time_elastic_carry_after_failure:
                solver = self._without_carry(solver)
        result = solve(
            form,
            solver,
            initial_guess=z0,
            quad_multipliers=duals,
            first_stage=_first_stage(form),
            qp_mode=qp_mode,
        )
        kept = {"qp_mode": result.info.get("qp_mode", "hard")}
        if result.quad_multipliers is not None:
            kept["last_duals"] = (self._quad_row_keys(form), result.quad_multipliers)
        state = state.replaced(**kept)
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
        elastic_eq10 = not ok and self._elastic_step_length_holds(form, result)
        ok = ok or elastic_eq10
        # mpc.flight_elastic_iterate_warm_start: a flight horizon's elastic iterate too.
        elastic_kept = flight and sc_mpc.flight_elastic_iterate_warm_start
        if (
            not ok
            and result.status.startswith("iteration limit")
            and (info.get("elastic_steps", 1) == 0 or elastic_kept)
        ):
            # Not applied, but carried: the next period's warm start continues from this
            # iterate (real-time iteration), not from an older solution.
            meta = {"status": result.status, "halt": halt}  # `halt` for the next warm start
            carried = solution_vector_to_plan(form, result.z, meta)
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
            horizon = solution_vector_to_plan(
                form, result.z, {"status": result.status, "cost": result.cost, "halt": halt}
            )
            horizon.times = horizon.times + t
            solution = MpcSolution(
                success=True,
                status=("elastic Eq. 10: " if elastic_eq10 else "")
                + ("within accept_violation: " if within_tolerance else "")
                + result.status,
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
            return self._advance(state, solution, True, reference_time, v0), solution
        return self.failure(
            state, result.status, elapsed, reference_time, t, com_velocity=v0, com_position=c0
        )

    def _elastic_step_length_holds(self, form, result) -> bool:
        """`mpc.accept_elastic_step_length`: whether a real-time solve stopped at its
        iteration limit after elastic steps (its linearized rows infeasible, the ℓ1 QP
        taken) passes the real-time test of any applied iterate (`SqpSolver.
        _real_time_acceptable`: the first stage's rows within real_time_tolerance, the
        rest within the horizon's tolerances) with Eq. (10)'s step-length rows left out:
        a physical horizon whose only excess is a step wider than Eq. 10's box."""
        if not self.scenario.mpc.accept_elastic_step_length or self.solver.name != "sqp":
            return False
        info, opts = result.info, self.solver.sqp
        if not opts.real_time or not result.status.startswith("iteration limit"):
            return False
        bindings = list(form.bindings.get("step_length_eq10") or [])
        if info.get("elastic_steps", 0) == 0 or not bindings:
            return False
        sqp = form.sqp_solver()
        S = sqp.structure
        viol = S.violation(result.z).copy()
        viol[np.concatenate([S.rows_of(b) for b in bindings])] = 0.0
        return bool(sqp._real_time_acceptable(viol, sqp._stage_mask(_first_stage(form)), opts))

    def solve_adapting_timing(
        self, state: MpcState, *args, **kwargs
    ) -> tuple[MpcState, MpcSolution]:
        """`solve`, and with scenario.mpc.timing also the horizons whose step in
        progress or next step is one sample shorter or longer than as timed now
        (reactive/timing.py: the candidates, their bounds and the rule that keeps one);
        the kept candidate's timing stays in the state for the next periods."""
        timing = self.scenario.mpc.timing
        new_state, solution = self.solve(state, *args, **kwargs)
        if timing is None:
            return new_state, solution
        n_st, *_ = self._step_layout(state.step, state.plan_step)
        n_next = self._step_layout(state.step + 1, state.plan_step + 1)[0]

        def score(sol, cuts):
            cost = sol.horizon.metadata.get("cost", np.inf) if sol.success else np.inf
            return step_timing.timing_score(timing, cost, *cuts)

        unadapted = best_score = score(solution, (state.stance_cut, state.next_cut))
        best = (new_state, solution)
        for cand in step_timing.timing_candidates(
            timing, state.stance_cut, state.next_cut, state.sample_in_step, n_st, n_next
        ):
            cuts = (cand.stance_cut, cand.next_cut)
            trial = replace(state, stance_cut=cuts[0], next_cut=cuts[1])
            st, sol = self.solve(trial, *args, **kwargs)
            if step_timing.keeps_candidate(timing, score(sol, cuts), best_score, unadapted):
                best, best_score = (st, sol), score(sol, cuts)
        if not best[1].success and self.solver != self.scenario.mpc.solver:
            # Every timing failed in the converged mode: the horizon as timed now in the
            # scenario's own (real-time) mode, whose iterate is accepted on the applied
            # sample's rows, before a fallback (a converged solve stopped at 5
            # iterations fails where the real-time iteration holds the robot).
            st, sol = self.solve(state, *args, solver=self.scenario.mpc.solver, **kwargs)
            if sol.success:
                return st, sol
        if not best[1].success:
            # Every timing failed: the failure as timed now is the one counted.
            return new_state, solution
        return best

    def _clock_phase_shift_xy(self, state: MpcState, tau: float, num_samples: int) -> np.ndarray:
        """`timing.clock_phase_shift_xy` at this MPC's plan and clock time."""
        return step_timing.clock_phase_shift_xy(
            self.plan, self._clock_time(state), tau, num_samples, self.dt
        )

    def _clock_time(self, state: MpcState) -> float:
        """The clock's long-term time: its stance's start plus the samples taken, less held [s]."""
        step = min(state.plan_step, len(self._step_starts) - 1)
        return float(self._step_starts[step]) + (state.sample_in_step - state.held) * self.dt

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
        return self._advance(state, solution, False, reference_time, com_velocity), solution

    def _clock(self, state: MpcState, next_foothold) -> StepClock:
        j, i = state.step, state.plan_step
        n_st, n_ae, _kind, support, pair = self._step_layout(j, i)
        n_st -= state.stance_cut
        previous = (
            self._step_layout(j - 1, max(i - 1, 0)) if j > 0 else (0, 0, "", support, 1 - pair)
        )
        nxt = self._step_layout(j + 1, i + 1)
        return StepClock(
            step=state.step,
            sample_in_step=state.sample_in_step,
            stance_samples=n_st,
            aerial_samples=n_ae,
            support=support,
            parity=pair,
            heading=float(self.plan.headings[min(state.plan_step, len(self.plan.headings) - 1)]),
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

    def _advance(
        self,
        state: MpcState,
        solution: MpcSolution,
        ok: bool,
        reference_time: float | None = None,
        com_velocity=None,
    ) -> MpcState:
        n_st, n_ae, *_ = self._step_layout(state.step, state.plan_step)
        n_st -= state.stance_cut
        cuts = (state.stance_cut, state.next_cut)
        foothold = state.foothold
        measured = state.foothold_measured
        if state.sample_in_step == 0 and ok and not measured:
            foothold = solution.horizon.footholds[0].copy()
        elif foothold is None and solution.current_foothold is not None:
            foothold = solution.current_foothold
        s = state.sample_in_step + 1
        step = state.step
        plan_step = state.plan_step
        previous = state.previous_foothold
        if s >= n_st + n_ae:
            step += 1
            plan_step = self.progress_step(state, reference_time)
            s = 0
            # The step's foothold; when no solve of the step chose one, the one the last
            # applied solution planned for it, or else the one before.
            previous = foothold if foothold is not None else self._planned_foothold(state)
            foothold = None
            measured = False
            cuts = (state.next_cut, 0)
        return state.replaced(
            held=state.held if step == state.step else 0,
            stance_cut=cuts[0],
            next_cut=cuts[1],
            step=step,
            plan_step=plan_step,
            sample_in_step=s,
            foothold=foothold,
            foothold_measured=measured,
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
