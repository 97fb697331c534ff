"""The warm start's foothold of the horizon's last step (`Mpc._spec`).

When the last horizon ended in the step the new horizon ends in, that step's foothold
in the warm start is the long-term plan's, offset to the measured CoM (main's rule
since round 5), or the iterate's own (`mpc.keep_last_foothold`). After a push the two
are far apart (point-mass big_push: 0.78 m), and the moment rows μ = (c - p) × (c̈ - g)
linearized at a foothold that jumped by that much need 3-4 real-time SQP iterations per
period for 15 periods. `mpc.reseed_last_foothold_within` D is the middle way: the
foothold moves from the iterate's toward the plan's by at most D in x-y per period (the
plan's itself when it is within D), so a walk, whose two stay within a few centimetres,
warm-starts as before, and after a push the guess walks over to the plan's.
`mpc.reseed_at_predicted_com` D offers a second guess from the plan when the first is
more than D from the iterate's: its foothold placed about the CoM the reference velocity
predicts at that step (`foothold_at_predicted_com`); of the two, the one nearer the
iterate's is taken (`nearer_foothold`). `mpc.halt_foothold_at_com`: while the MPC
halts (zero desired velocity, the terminal pull at the measured CoM) every foothold the
guess takes from the plan is that predicted-CoM one (about the measured CoM, since a
halted reference predicts no motion): after big_push's push the robot halts for 0.75 s
and the default guess is 0.7-0.8 m ahead of the solved foothold in each of those periods.
`mpc.halt_foothold_at_com_after_first` gives that guess from a halt's second period on
only: the first halting period's guess is the tracking horizon's, which the default
solves in one or two QPs, and there the applied sample is weakly determined (round 14:
the option moved it by 0.41 m/s²); later periods start from the halting horizon.
`mpc.halt_foothold_at_com_after_applied` narrows that to periods after an applied
halting solve: after a failed period (a carried iterate or an older solution) the guess
is the default one again.
"""

from __future__ import annotations

import math

import numpy as np


def reseeded_last_foothold(iterate, planned, within: float | None) -> np.ndarray:
    """The warm start's last foothold: `planned` (the plan's, offset to the measured
    CoM) when `within` is None or it lies within `within` [m] of `iterate` in x-y;
    else `iterate` moved toward it by `within` in x-y."""
    planned = np.array(planned, dtype=float)
    if within is None:
        return planned
    iterate = np.asarray(iterate, dtype=float)
    gap = planned[:2] - iterate[:2]
    distance = float(np.hypot(gap[0], gap[1]))
    if distance <= within:
        return planned
    out = iterate.copy()
    out[:2] += gap * (within / distance)
    return out


def foothold_at_predicted_com(
    planned_foothold, planned_com, com_xy, reference_velocity, dt: float, samples: int
) -> np.ndarray:
    """The plan's foothold placed, in x-y, where it stands relative to the plan's CoM
    (`planned_com`, both at the step's middle), about the CoM the horizon's reference
    velocity (Eq. 4: the vector field's, one row per sample) carries the measured CoM
    `com_xy` to in `samples` samples of `dt`. After big_push the robot is slower than
    the plan, and the measured-CoM offset puts the last step's foothold 0.7-0.8 m ahead
    of where the MPC's iterate has it; this guess is 3-6 cm off it."""
    out = np.array(planned_foothold, dtype=float)
    v = np.asarray(reference_velocity, dtype=float)[: max(int(samples), 0), :2]
    predicted = np.asarray(com_xy, dtype=float)[:2] + v.sum(axis=0) * dt
    out[:2] += predicted - np.asarray(planned_com, dtype=float)[:2]
    return out


def at_predicted_com_when_halting(options, last, state) -> bool:
    """Whether a halting period's plan-made footholds take the predicted-CoM guess of
    `foothold_at_predicted_com` (the warm start of the Eq. 22-25 horizon): with
    `options.halt_foothold_at_com` always; with `halt_foothold_at_com_after_first` when
    `last` (the solution or iterate the warm start shifts) was itself a halting one;
    with `halt_foothold_at_com_after_applied` when it was moreover the last period's
    applied solution (`state`, the MPC's: no failure and no carried iterate since)."""
    if options.halt_foothold_at_com:
        return True
    halting = last is not None and last.horizon.metadata.get("halt", False)
    if options.halt_foothold_at_com_after_first:
        return bool(halting)
    return bool(
        options.halt_foothold_at_com_after_applied
        and halting
        and state.iterate is None
        and state.consecutive_failures == 0
    )


def reference_foothold(plan, t: float) -> np.ndarray:
    """The long-term foothold in use (or last used) at long-term time t [s] of `plan`."""
    k = min(max(math.floor(t / plan.dt), 0), plan.num_samples - 1)
    sos = plan.step_of_sample
    while k > 0 and sos[k] < 0:
        k -= 1
    return plan.footholds[max(sos[k], 0)].copy()


def plan_foothold_of_step(plan, step: int, t: float) -> np.ndarray:
    """The long-term foothold of the horizon's step at reference time t [s] of `plan`:
    the plan's foothold p_j of its step j = `step` (the step the MPC's clock says the
    horizon step is), the last one past the plan's end, instead of
    `reference_foothold`'s at t, which is the step before when t falls in the flight
    before step j (the paper warm-starts each p_j from the long-term p_j). Under full
    physics in step_transition the reference time lagged 0.15 s behind the clock at
    the straddling landing, the middle of the horizon's last step fell in the plan's
    flight before it, and that step was guessed on the step before's foothold, 0.10 m
    ahead of its own step's guess instead of 0.35 m."""
    if 0 <= step < len(plan.footholds):
        return np.array(plan.footholds[step], dtype=float)
    return reference_foothold(plan, t)


def xy_gap(a, b) -> float:
    """The x-y distance between two footholds [m]."""
    d = np.asarray(a, dtype=float)[:2] - np.asarray(b, dtype=float)[:2]
    return float(np.hypot(d[0], d[1]))


def nearer_foothold(iterate, *candidates) -> np.ndarray:
    """The candidate nearest `iterate` in x-y (the first one on a tie)."""
    gaps = [xy_gap(c, iterate) for c in candidates]
    return np.array(candidates[int(np.argmin(gaps))], dtype=float)
