"""The MPC's program of one control period (a mixin of `reactive.mpc.Mpc`): the
`ProblemSpec` of the horizon from the measured CoM state, the vector field's velocity
sequence (Eq. 25) and the long-term plan, with its warm start (the previous solution or
real-time iterate shifted by one period; for steps it did not cover, the long-term
footholds at the matching reference time, as the paper warm-starts from them)."""

from __future__ import annotations

import numpy as np

from drake_locomotion.planning import takeoff_rows
from drake_locomotion.planning.problem import ProblemSpec, takeoff_eq8_rows
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.reactive import landing
from drake_locomotion.reactive.flight_guess import landing_accelerations_eq1
from drake_locomotion.reactive.mpc_state import MpcState
from drake_locomotion.reactive.step_guess import (
    measured_leg_bounds,
    plan_takeoff_vz,
    step_spec_guess,
)
from drake_locomotion.reactive.warm_footholds import (
    at_predicted_com_when_halting,
    nearer_foothold,
    plan_foothold_of_step,
    reference_foothold,
    reseeded_last_foothold,
)
from drake_locomotion.reactive.warm_footholds import xy_gap as _gap


class HorizonSpec:
    """`Mpc`'s period program and warm start (it reads the MPC's scenario, plan, clock,
    terrain, obstacles, torso and push estimate)."""

    def _spec(self, state, steps, c0, v0, desired_velocity, tau, fixed, halt=False) -> ProblemSpec:
        sc = self.scenario
        schedule = self._schedule_of(steps)
        N, stance = schedule.num_samples, schedule.stance
        headings = np.full(
            len(steps),
            float(self.plan.headings[min(state.plan_step, len(self.plan.headings) - 1)]),
        )
        ref = np.zeros((N, 3))
        dv = np.atleast_2d(np.asarray(desired_velocity, dtype=float))
        m = min(N, len(dv))
        ref[:m, : dv.shape[1]] = dv[:m]
        if m < N:
            ref[m:] = ref[m - 1] if m else 0.0
        if self.clock_phase_reference and not stance.all():
            ref[:, :2] += self._clock_phase_shift_xy(state, tau, N)
        # Warm start: the previous solution shifted one period, else the plan at τ offset to
        # the measured CoM; c̈ integrated from the measured state (dynamics rows met), g aloft.
        times = np.arange(N) * self.dt
        last = state.iterate if state.iterate is not None else state.last
        offset = c0 - self.plan.sample(tau)[0]
        if last is not None:
            acc = last.horizon.accelerations_at(last.time + self.dt + times + 0.5 * self.dt)
        else:
            acc = self.plan.accelerations_at(tau + times + 0.5 * self.dt)
        if (flight := sc.mpc.flight_warm_start and not stance.all()) and last is not None:
            acc = landing_accelerations_eq1(acc, last, state.step, steps, self.dt)  # Eq. 1
        acc[~stance] = GRAVITY
        acc[stance, 2] = np.maximum(acc[stance, 2], GRAVITY[2] + 0.5)
        footholds, on_steps = np.zeros((len(steps), 3)), self.terrain.kind == "step"

        at_com = halt and at_predicted_com_when_halting(sc.mpc, last, state)

        by_step = sc.mpc.guess_foothold_of_step and not stance.all()
        # mpc.guess_step_after_flight_from_plan: the horizon step after its first flight.
        after_flight = (
            first_step_after_flight(steps) if sc.mpc.guess_step_after_flight_from_plan else None
        )

        def planned(mid, g, of_step=False):
            """The plan's foothold as the guess takes it (`warm_footholds`): offset to the
            measured CoM, or halting with mpc.halt_foothold_at_com(_after_first), about
            the CoM the horizon's reference predicts at the step's middle; with
            mpc.guess_foothold_of_step in a horizon with a flight, the plan's step
            `g` (a long-term step index)."""
            if at_com:
                return self.predicted_com_foothold(tau + mid, c0, ref, mid, N)
            if by_step or of_step:
                p = plan_foothold_of_step(self.plan, g, tau + mid)
            else:
                p = reference_foothold(self.plan, tau + mid)
            p[:2] += offset[:2]
            return p

        k0 = 0
        for i, (n_st, n_ae, *_rest) in enumerate(steps):
            g, plan_g = state.step + i, state.plan_step + i
            mid = (k0 + self._guessed_stance(state, i, steps) / 2.0) * self.dt
            if i == 0 and fixed is not None:
                footholds[i] = fixed
            elif last is not None and 0 <= g - last.first_step < len(last.horizon.footholds):
                footholds[i] = last.horizon.footholds[g - last.first_step]
                if i == len(steps) - 1 and g == last.first_step + len(last.horizon.footholds) - 1:
                    if not (sc.mpc.keep_last_foothold or flight and not on_steps):
                        p = planned(mid, plan_g)
                        beyond = sc.mpc.reseed_at_predicted_com
                        if beyond is not None and _gap(footholds[i], p) > beyond:
                            q = self.predicted_com_foothold(tau + mid, c0, ref, mid, N)
                            p = nearer_foothold(footholds[i], p, q)
                        within = sc.mpc.reseed_last_foothold_within
                        footholds[i] = reseeded_last_foothold(footholds[i], p, within)
            else:
                footholds[i] = planned(mid, plan_g)
            if i == after_flight:
                footholds[i] = planned(mid, plan_g, of_step=True)
            k0 += n_st + n_ae
        footholds[:, 2] = self.terrain.height(footholds[:, 0], footholds[:, 1])
        if fixed is not None:
            footholds[0] = fixed
        horizon_end = tau + N * self.dt
        phase = self.takeoff_phase
        if phase is not None and phase.terminal_at_clock and not stance.all():
            horizon_end = self._clock_time(state) + N * self.dt
        terminal = self.plan.sample(min(horizon_end, self.plan.duration))[0][:2]
        spec = ProblemSpec(
            robot=self._body_robot(),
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
            capture_weight=sc.mpc.capture_weight,
            capture_dead_band=sc.mpc.capture_dead_band,
            torso=self.torso,
            # The strip of Eq. (13) is the foot's (scenario.MpcSupportLine).
            support_line_half_width=sc.mpc.support_line.half_width,
            first_sample_half_width=sc.mpc.support_line.current_sample_half_width,
            flight_mean_half_width=sc.mpc.support_line.mean_half_width(),
            external_acceleration=self._predicted_push(state, N),
            name="mpc",
        )
        # Eq. (9) from the measured state at a take-off or a landing (walking: unchanged).
        measured_leg_bounds(spec, self, state, steps, fixed, footholds)
        if self.terrain.kind == "step":  # its pieces follow the guess: keep them reachable
            planned = (self.plan, state.plan_step) if sc.mpc.step_pieces_from_plan else None
            spec.guess_footholds = step_spec_guess(spec, fixed, state.previous_foothold, planned)
        rows = sc.planner.takeoff_rows
        spec.takeoff_eq8 = takeoff_eq8_rows(rows, in_mpc=True)
        if rows is not None and rows.in_mpc:  # beyond the paper: the plan's take-off rows
            left = steps[0][0] * self.dt if fixed is not None and steps[0][1] > 0 else 0.0
            vz = plan_takeoff_vz(self.plan, state.plan_step)
            spec.takeoff_rows = takeoff_rows.measured_takeoff_rows(spec, rows, left, vz)
        return landing.with_predicted_landings(spec, self, state, steps)  # Eq. (8) on those

    def _guessed_stance(self, state: MpcState, i: int, steps) -> int:
        """The stance samples of horizon step i at whose middle the guess takes the
        plan's foothold: the horizon's, or with mpc.last_step_guess_full_middle, for the
        last step of a flightless horizon among vertical cylinders (Eq. 17), the whole step's."""
        n_st, last = steps[i][0], i == len(steps) - 1
        if not (self.scenario.mpc.last_step_guess_full_middle and last):
            return n_st  # (the option's test first: the steps' and obstacles' go unread)
        walking = all(n_ae == 0 for _n, n_ae, *_ in steps)
        vertical = any(ob.kind == "vertical" for ob in self.obstacles)
        if not (walking and vertical):
            return n_st
        full = self._step_layout(state.step + i, state.plan_step + i)[0]
        return max(n_st, full - (state.next_cut if i == 1 else 0)) if i > 0 else n_st


def first_step_after_flight(steps) -> int | None:
    """The index of the horizon step that follows its first flight (`steps`: (stance
    samples, aerial samples, ...) per step), None without one: the landing's foothold,
    whose guess the take-off and flight periods take from the long-term plan's p_j with
    mpc.guess_step_after_flight_from_plan (the paper warm-starts p_j from the plan's)."""
    for i, (_n_st, n_ae, *_rest) in enumerate(steps[:-1]):
        if n_ae > 0:
            return i + 1
    return None
