"""The contact schedule: which samples are in stance, on which step, on which support.

A step j is a stance phase on foothold p^f_j (fixed for the step, Eq. 11), optionally
followed by an aerial phase (flying trot, Table 1); the last step of a plan has no
aerial phase, so that every plan ends standing. Sample k covers the interval
[k T, (k+1) T); its acceleration c̈_k is constant over it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_locomotion.point_mass import rotate_xy
from drake_locomotion.scenario import Gait, Robot

# Support kinds.
DIAGONAL = "diagonal"  # trot: the line between diagonal feet (Eq. 13)
SAME_SIDE = "same_side"  # pace: the line between same-side feet
POINT = "point"  # biped: no line constraint (Eq. 13 dropped)


@dataclass(frozen=True)
class Step:
    """One step of the schedule."""

    # Index of the step [-].
    index: int
    # Gait kind of the segment it belongs to.
    kind: str
    # First stance sample and one past the last stance sample [-].
    stance_begin: int
    stance_end: int
    # One past the last aerial sample (== stance_end without an aerial phase) [-].
    aerial_end: int
    # Which pair of feet supports: DIAGONAL, SAME_SIDE or POINT.
    support: str
    # Which of the two pairs (0 or 1): alternates from step to step.
    pair: int


# A free flight the solver left shorter than this is not a flight: planning/timing.py
# solves the program again with it held at zero [s]. (Local optima keep flights of
# 0.2-2 ms at walking exchanges, worth about 1e-4 of the cost; a step of the 0.05 s
# grid lasts 50 ms.)
SNAP_FLIGHT = 0.005


@dataclass(frozen=True)
class FreePhase:
    """The stance or the aerial part of one step whose sample interval h is a decision
    variable (free timing, scenario.StepTiming): its samples all share h, so the phase
    lasts n h, n its sample count."""

    # Step index [-].
    step: int
    # True for the aerial part of the step, False for its stance part.
    aerial: bool
    # First sample and one past the last sample of the phase [-].
    first: int
    end: int
    # Bounds on the sample interval h [s] (the phase's duration bounds over n).
    interval_min: float
    interval_max: float
    # The interval the initial guess uses [s].
    interval_guess: float
    # Weight ω_T of the phase's duration n h in the cost [1/s].
    duration_weight: float
    # An aerial phase that flies lasts at least this [s] (StepTiming.flight_duration_min;
    # 0: none).
    flight_min: float = 0.0

    @property
    def num_samples(self) -> int:
        return self.end - self.first


@dataclass(frozen=True)
class Schedule:
    """The sampled contact schedule of a whole plan or horizon."""

    # Sampling interval T [s].
    dt: float
    # The steps in order.
    steps: tuple[Step, ...]
    # Per sample: index of the supporting step, or -1 in an aerial phase [-].
    step_of_sample: np.ndarray
    # Per sample: index of the step last in stance (for aerial samples, the step before
    # the flight) [-].
    last_step_of_sample: np.ndarray
    # The phases whose sample interval is a decision variable (none: fixed timing, every
    # sample lasts dt).
    free_phases: tuple[FreePhase, ...] = ()

    @property
    def num_samples(self) -> int:
        return len(self.step_of_sample)

    @property
    def is_timed(self) -> bool:
        """Some phase's duration is a decision variable."""
        return bool(self.free_phases)

    @property
    def phase_of_sample(self) -> np.ndarray:
        """Per sample: the index of its free phase, or -1 where the interval is dt [-]."""
        out = np.full(self.num_samples, -1, dtype=int)
        for f, phase in enumerate(self.free_phases):
            out[phase.first : phase.end] = f
        return out

    @property
    def intervals(self) -> np.ndarray:
        """Per sample: its interval, dt or its free phase's guess [s]."""
        out = np.full(self.num_samples, self.dt)
        for phase in self.free_phases:
            out[phase.first : phase.end] = phase.interval_guess
        return out

    @property
    def duration(self) -> float:
        if self.free_phases:
            return float(np.sum(self.intervals))
        return self.num_samples * self.dt

    @property
    def stance(self) -> np.ndarray:
        return self.step_of_sample >= 0

    def stance_knots(self) -> list[tuple[int, int]]:
        """(knot k, step j) for every knot at which step j supports: its stance knots
        stance_begin..stance_end (both steps at a support exchange)."""
        return [
            (k, step.index)
            for step in self.steps
            if step.stance_end > step.stance_begin
            for k in range(step.stance_begin, step.stance_end + 1)
        ]

    @property
    def times(self) -> np.ndarray:
        """Knot times t_0 .. t_N [s] (with free phases, at their guessed intervals)."""
        if self.free_phases:
            return np.concatenate([[0.0], np.cumsum(self.intervals)])
        return np.arange(self.num_samples + 1) * self.dt


_SUPPORT_OF_KIND = {
    "walking_trot": DIAGONAL,
    "flying_trot": DIAGONAL,
    "pace": SAME_SIDE,
    "biped": POINT,
}


def build_schedule(gait: Gait, dt: float, first_pair: int = 0) -> Schedule:
    """Samples the gait's segments at interval `dt`; the first step is on pair
    `first_pair` (0 or 1; a plan of the remaining task keeps the pairs alternating as
    in the whole plan)."""
    steps = []
    step_of_sample: list[int] = []
    last: list[int] = []
    free: list[FreePhase] = []
    k = 0
    total = sum(seg.steps for seg in gait.segments)
    for seg in gait.segments:
        n_stance = int(round(seg.stance_duration / dt))
        for _ in range(seg.steps):
            j = len(steps)
            # The plan ends in stance: no flight after the very last step (there would
            # be no foothold to land on).
            n_aerial = int(round(seg.aerial_duration / dt)) if j < total - 1 else 0
            if seg.timing is not None:
                n_aerial, phases = _free_phases(seg, j, k, n_stance, n_aerial, dt, j < total - 1)
                free += phases
            steps.append(
                Step(
                    index=j,
                    kind=seg.kind,
                    stance_begin=k,
                    stance_end=k + n_stance,
                    aerial_end=k + n_stance + n_aerial,
                    support=_SUPPORT_OF_KIND[seg.kind],
                    pair=(j + first_pair) % 2,
                )
            )
            step_of_sample += [j] * n_stance + [-1] * n_aerial
            last += [j] * (n_stance + n_aerial)
            k += n_stance + n_aerial
    return Schedule(
        dt=dt,
        steps=tuple(steps),
        step_of_sample=np.array(step_of_sample, dtype=int),
        last_step_of_sample=np.array(last, dtype=int),
        free_phases=tuple(free),
    )


def _free_phases(seg, j: int, k: int, n_stance: int, n_aerial: int, dt: float, flies: bool):
    """The free phases of step j of a timed segment starting at sample k: its stance part
    (n_stance samples of h in [min, max] / n_stance) if its stance is free, and its
    aerial part if its aerial duration is free and the step is not the last: as many
    samples as the bound's maximum takes at dt (at least one), each of h in
    [min, max] / n. Returns (aerial samples, phases)."""
    timing = seg.timing
    w = float(timing.duration_weight)
    phases = []
    if timing.stance_duration:
        lo, hi = timing.stance_duration
        n = n_stance
        phases.append(FreePhase(j, False, k, k + n, lo / n, hi / n, seg.stance_duration / n, w))
    if timing.aerial_duration and flies:
        lo, hi = timing.aerial_duration
        n_aerial = max(1, int(np.ceil(hi / dt - 1e-9))) if hi > 0 else 0
        if n_aerial:
            first = k + n_stance
            guess = seg.aerial_duration / n_aerial
            phases.append(
                FreePhase(
                    j,
                    True,
                    first,
                    first + n_aerial,
                    lo / n_aerial,
                    hi / n_aerial,
                    guess,
                    w,
                    float(timing.flight_duration_min or 0.0),
                )
            )
    return n_aerial, phases


def support_line(step: Step, robot: Robot, heading: float) -> np.ndarray:
    """r_trot of Eq. (13-14): the horizontal vector from the hind to the front support
    foot of the step's pair, at the robot's heading ψ [m]; zeros for a point support.

    Diagonal pair 0 is hind-left -> front-right (p_HL p_FR in Fig. 4), pair 1 hind-right
    -> front-left; a pace's line runs along the body on either side.
    """
    L, W = robot.hip_half_length, robot.hip_half_width
    if step.support == DIAGONAL:
        body = np.array([2 * L, -2 * W if step.pair == 0 else 2 * W])
    elif step.support == SAME_SIDE:
        body = np.array([2 * L, 0.0])
    else:
        return np.zeros(3)
    return np.array([*rotate_xy(heading, body), 0.0])


def schedule_from_steps(steps: list[tuple[int, int, str, str, int]], dt: float) -> Schedule:
    """A schedule from explicit steps (stance samples, aerial samples, gait kind, support,
    pair), in order; a step may have no stance samples left (an MPC horizon that starts
    in flight)."""
    out = []
    step_of_sample: list[int] = []
    last: list[int] = []
    k = 0
    for j, (n_stance, n_aerial, kind, support, pair) in enumerate(steps):
        out.append(Step(j, kind, k, k + n_stance, k + n_stance + n_aerial, support, pair))
        step_of_sample += [j] * n_stance + [-1] * n_aerial
        last += [j] * (n_stance + n_aerial)
        k += n_stance + n_aerial
    return Schedule(dt, tuple(out), np.array(step_of_sample, dtype=int), np.array(last, dtype=int))


def aerial_spans(step_of_sample) -> list[tuple[int, int]]:
    """(first aerial sample, first sample of the next stance) of each flight, from a
    plan's `step_of_sample` (negative on aerial samples)."""
    aerial = np.asarray(step_of_sample) < 0
    edges = np.diff(np.concatenate(([False], aerial, [False])).astype(int))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()))
