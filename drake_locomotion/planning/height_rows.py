"""Eq. (8)'s lower CoM height bound h_min per stance knot (`constraints.add_com_bounds_eq8`
and the MPC's per-period writes, `reactive.qp_writer`): the robot's, or less on a
landing the measured or predicted sink cannot stop above it."""

from __future__ import annotations

import numpy as np


def first_step_height_min(spec) -> float:
    """Eq. (8)'s h_min at the knots of the first step in stance [m]: the smaller of
    robot.com_height_min and `spec.first_step_height_min` (None: the robot's)."""
    low = float(spec.robot.com_height_min)
    return low if spec.first_step_height_min is None else min(low, spec.first_step_height_min)


def height_mins_eq8(spec, steps) -> np.ndarray:
    """Eq. (8)'s h_min of each stance knot on step `steps[i]` (the step indices of the
    knots, the first step's first) [m]: `first_step_height_min` on the first step,
    robot.com_height_min elsewhere, each at most `spec.step_height_mins[j]` when that is
    set and not NaN."""
    steps = np.asarray(steps, dtype=int)
    low = np.full(steps.shape, float(spec.robot.com_height_min))
    if steps.size:
        low[steps == steps[0]] = first_step_height_min(spec)
    if spec.step_height_mins is not None and steps.size:
        per_step = np.asarray(spec.step_height_mins, dtype=float)[steps]
        low = np.where(np.isnan(per_step), low, np.minimum(low, per_step))
    return low
