"""The warm start of a horizon with a flight at its end (`mpc.flight_warm_start`, opt-in).

In a flying trot (jump_slope: 3 steps of 8 stance + 6 aerial samples) the horizon's last
step enters one sample per period, right after the last flight: its landing. The default
warm start then guesses, for the samples the last horizon did not reach, c̈ = 0 (the
last plan holds no acceleration past its end), re-seeds that step's foothold from the
long-term plan every period, and gives the new knots' moment rows no multiplier. The
first QP's step there moves the foothold by 0.06-0.29 m and c̈ by 5-9 m/s², and the
lifted moment rows of Eq. (7), μ = (c - p) × (c̈ - g), keep the product of the two as
their linearization error (up to 3.25 against real_time_lifted_tolerance 0.1): 38 of
jump_slope's 130 periods solve a second QP (`benchmarks/flight_solve_probe.py`).

With the option, in a horizon with a flight only (walking horizons stay as they are):
the last step's foothold is the iterate's (as `mpc.keep_last_foothold`; not on a step
terrain, where the guessed footholds choose the terrain pieces and point-mass
step_transition, with the iterate's, repeats a flying step), the samples
past the last horizon's end take their c̈ by phase (`landing_accelerations_eq1`), and
the multipliers of the rows at knots the last horizon did not reach are those of its
rows at the same knot (`HorizonStructures._shifted_multipliers`), so that their
curvature (ν Q of Eq. 7's bilinear rows) is in the first QP's Hessian.
"""

from __future__ import annotations

import numpy as np


def landing_accelerations_eq1(acc: np.ndarray, last, first_step: int, steps, dt: float):
    """The guess's c̈ per sample (`acc`: the last horizon's at the same times, shape
    (N, 3)), which Eq. (1)'s exact integration turns into the guessed CoM path, with
    the stance samples the last horizon did not reach (zero in `acc`) guessed by phase:
    a step's first sample as the last horizon's step before at its first sample (the
    same phase, a landing after a flight in a flying trot), each later one as the
    sample before (zero-order hold). `last`: the last MpcSolution (horizon with
    absolute times, first_step); `first_step`: this horizon's first step; `steps`: its
    layout, (stance, aerial, ...) per step. Returns a new array (`acc` is kept)."""
    prev = last.horizon
    N = acc.shape[0]
    mid = last.time + dt + (np.arange(N) + 0.5) * dt  # as `Mpc._spec` reads `acc`
    uncovered = mid - prev.times[0] >= prev.duration
    if not uncovered.any():
        return acc
    sos = np.asarray(prev.step_of_sample)
    out = acc.copy()
    k0 = 0
    for i, (n_st, n_ae, *_rest) in enumerate(steps):
        for s in range(n_st if i > 0 else 0):
            k = k0 + s
            if not uncovered[k]:
                continue
            if s > 0:
                out[k] = out[k - 1]
                continue
            # The step before, in the last horizon's numbering; whole there (not its
            # step in progress, whose first samples were already behind it).
            before = np.flatnonzero(sos == first_step + i - 1 - last.first_step)
            if first_step + i - 1 - last.first_step >= 1 and before.size:
                out[k] = prev.com_acceleration[before[0]]
        k0 += n_st + n_ae
    return out
