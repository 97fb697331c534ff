"""Online step timing of the MPC (scenario.MpcTiming, issue 13 "Online"; beyond the
paper, whose durations are inputs): the stance of the step in progress and of the next
step may be shortened or lengthened by whole samples within the scenario's bounds.

Method: candidate enumeration around the timing in use. At each control period the
horizon as timed now is solved, and so are its neighbours in timing, each one sample
apart: the step in progress one sample shorter or longer, the next step one sample
shorter or longer. Every candidate horizon has the same number of samples (the MPC's
horizon_samples; the step after the last adapted one takes what is left), and every
candidate is solved to convergence from the same measured state with the same reference,
so their costs compare; each is scored by its cost plus a price per sample of timing
change against the plan (`timing_score`). The lowest-scored successful one is kept if it
beats the horizon as timed now by `min_improvement` (any successful one when the
horizon as timed now does not solve: stepping earlier may be what saves the robot).
Its timing is kept in the MPC's state, so a change made in one period is the starting
point of the next (a local search over the two steps'
sample counts that moves at most one sample per step per period).

Why candidates and not the interval variable h of the long-term planner
(planning/constraints.add_dynamics_free_timing): a variable interval makes the MPC's
dynamics rows bilinear and changes the knot times the vector field's reference and
the push timing are sampled at, so every period's QP would change structure with the
timing; whole samples keep the MPC's structures the prebuilt ones (the step in
progress) or a handful built once (the next step), and the control period T stays the
sample interval the plant is driven at.

Where the timing lives: `MpcState.stance_cut` (samples the step in progress is shorter
than its long-term step, < 0 longer) and `MpcState.next_cut` (the same for the next
step); when the step in progress ends the next step's cut becomes the new step's.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from drake_locomotion.scenario import MpcTakeoffPhase, MpcTiming


@dataclass(frozen=True)
class TimingCandidate:
    """One timing of the two adaptable steps, as cuts in samples (> 0 shorter)."""

    # Samples the step in progress is shorter than its long-term step [-].
    stance_cut: int
    # Samples the next step is shorter than its long-term step [-].
    next_cut: int


def timing_candidates(
    timing: MpcTiming,
    stance_cut: int,
    next_cut: int,
    sample_in_step: int,
    stance_samples: int,
    next_stance_samples: int,
) -> list[TimingCandidate]:
    """The neighbours of the timing in use (`stance_cut`, `next_cut`) one sample apart,
    within the bounds: a step is never shortened by more than
    `timing.max_shorten_samples` nor lengthened by more than
    `timing.max_lengthen_samples` against its long-term step, and keeps at least one
    stance sample. The step in progress adapts only once its foothold is fixed (from its
    second sample) and while it is in stance: it must still be in stance after the
    sample now applied (`sample_in_step` < its stance samples after the cut).
    `stance_samples` and `next_stance_samples` are the long-term steps' stance samples
    (without cuts). The timing in use itself is not among them."""
    out = []

    def allowed(cut: int, n: int) -> bool:
        return -timing.max_lengthen_samples <= cut <= timing.max_shorten_samples and n - cut >= 1

    in_stance = sample_in_step < stance_samples - stance_cut
    if 1 <= sample_in_step and in_stance:
        for d in (1, -1):
            cut = stance_cut + d
            if allowed(cut, stance_samples) and sample_in_step < stance_samples - cut:
                out.append(TimingCandidate(cut, next_cut))
    for d in (1, -1):
        cut = next_cut + d
        if next_stance_samples > 0 and allowed(cut, next_stance_samples):
            out.append(TimingCandidate(stance_cut, cut))
    return out


def timing_score(timing: MpcTiming, cost: float, stance_cut: int, next_cut: int) -> float:
    """What a solved horizon of `cost` with these cuts is compared by: its cost plus
    `timing.cut_cost` per sample the two steps' stance differs from the long-term
    steps'. The MPC's own cost alone is not neutral in timing: without any push a
    walk's horizons cost up to 17 % less with the step in progress shortened (measured on
    walk_flat), so the price keeps the plan's timing unless a push makes another one
    worth it."""
    return cost + timing.cut_cost * (abs(stance_cut) + abs(next_cut))


def keeps_candidate(timing: MpcTiming, score: float, best: float, unadapted: float) -> bool:
    """A candidate of `score` (`timing_score`) replaces the best so far (`best`) when it
    is lower and below (1 - min_improvement) times the horizon as timed now
    (`unadapted`, infinite when that one failed: then any candidate that solves)."""
    return score < best and score < (1.0 - timing.min_improvement) * unadapted


def takeoff_hold(phase: MpcTakeoffPhase | None, mpc, state, reference_time: float | None):
    """`state` with the stance in progress held one sample longer (stance_cut - 1,
    held + 1) when the take-off runs ahead of the CoM along the path
    (scenario.MpcTakeoffPhase; beyond the paper, whose Eq. 2-4 durations are inputs):

        t_phase - tau > min_lag,   t_phase = t_start(j) + (s - held) T

    with t_start(j) the long-term start of the step's stance, s the sample within it, T
    the sample interval and tau the long-term time of the CoM's projection on the path
    (the vector field's reference time). Held only in a stance a flight follows, or one
    of the `lead_stances` before it; from the stance's second sample (its foothold
    fixed), before its last `push_samples` long-term samples, at most
    `max_hold_samples` per stance. A held sample keeps t_phase where it is while the CoM
    moves on, so the push-off starts once tau reaches the clock: where the plan's push
    starts, with the plan's reference (`clock_phase_shift_xy` reads t_phase). The
    horizon that follows has its take-off one sample later, and the controller's
    contact schedule, read from the horizon, with it. `state` unchanged otherwise (and
    always with `phase` None)."""
    if phase is None or reference_time is None or state.held >= phase.max_hold_samples:
        return state
    n_st, *_ = mpc._step_layout(state.step, state.plan_step)
    flight_ahead = any(
        mpc._step_layout(state.step + j, state.plan_step + j)[1] > 0
        for j in range(phase.lead_stances + 1)
    )
    s = state.sample_in_step
    phase_sample = s - state.held
    if not flight_ahead or s < 1 or phase_sample >= n_st - phase.push_samples:
        return state
    if s >= n_st - state.stance_cut - 1:  # the stance's last sample, or a flight
        return state
    start = mpc._step_starts[min(state.plan_step, len(mpc._step_starts) - 1)]
    if float(start) + phase_sample * mpc.dt - float(reference_time) <= phase.min_lag:
        return state
    return replace(state, stance_cut=state.stance_cut - 1, held=state.held + 1)


def clock_phase_shift_xy(plan, t_clock: float, tau: float, num_samples: int, dt: float):
    """Per horizon sample, v_plan(t_clock + t_k) - v_plan(τ + t_k) in x-y [m/s]: what
    moves the vector field's reference velocity (the plan's velocity at the
    projection's time τ, plus the convergence part) to the phase of the MPC's own
    contact clock, t_clock = the long-term start of the step in progress plus the
    samples taken in it, less those held (`takeoff_hold`). With flights the plan's
    speed dips in every stance (landing brakes, push-off accelerates); a robot behind
    the path has τ < t_clock, and unshifted the reference asks for the stance dip at the
    push-off, so each take-off is slower and the lag grows. (`Mpc._clock_phase_shift_xy`;
    t_k = (k + 1) dt, the horizon's knots after the first.)"""
    t_k = (np.arange(num_samples) + 1) * dt
    end = plan.duration

    def velocity_xy(times):
        return np.array([plan.sample(min(max(s, 0.0), end))[1][:2] for s in times])

    return velocity_xy(t_clock + t_k) - velocity_xy(float(tau) + t_k)
