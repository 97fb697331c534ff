"""The MPC's landings after a flight (issue 12, step_transition under full physics): Eq.
(8)'s h_min on the stances that begin with a touchdown the horizon predicts
(`predicted_landing_height_mins`, scenario.Mpc.predicted_landing_height_min), and more
SQP iterations in the periods right after a measured touchdown (`landing_solver`,
scenario.Mpc.landing_sqp_iterations)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from drake_locomotion.reactive.step_guess import LANDING_LEG_MARGIN

# scenario.Mpc.landing_sqp_iterations acts while the landing stance's clock is at one
# of its first this many samples (a touchdown one sample late is measured at sample 1).
LANDING_SQP_SAMPLES = 3


def stopping_height_eq8(height: float, v_z: float, robot) -> float:
    """Eq. (8)'s h_min that a CoM `height` [m] above its foothold, falling at `v_z`
    [m/s], can still keep: stopped at Eq. (8)'s largest upward c̈ (robot.com_acceleration_max)
    it sinks v_z² / (2 a_max) first; that height less LANDING_LEG_MARGIN, at most
    robot.com_height_min (as `step_guess.first_stance_height_min` for a measured one)."""
    sink = max(0.0, -float(v_z)) ** 2 / (2.0 * float(robot.com_acceleration_max))
    return min(float(robot.com_height_min), float(height) - sink - LANDING_LEG_MARGIN)


def predicted_landing_height_mins(spec, steps, touchdown_vz) -> np.ndarray:
    """Eq. (8)'s h_min per step of the horizon (`ProblemSpec.step_height_mins`) [m]: on
    each step j >= 1 whose stance follows a flight of the horizon, robot.com_height_min
    less the stopping distance v_z² / (2 a_max) of its predicted touchdown
    (`touchdown_vz[j]`, the long-term plan's v_z where that step's stance begins) and
    LANDING_LEG_MARGIN; NaN elsewhere (the bound unchanged). `steps`: the horizon's
    (stance, aerial, ...) samples per step. (The warm start's own touchdown state is no
    prediction to use: integrated from the measured state by the shifted accelerations,
    step_transition's 2.75 s period guessed -2.9 and -4.1 m/s where the plan lands at
    -1.3.)"""
    robot = spec.robot
    out = np.full(len(steps), np.nan)
    for j in range(1, len(steps)):
        if int(steps[j - 1][1]) > 0 and int(steps[j][0]) > 0:
            out[j] = stopping_height_eq8(robot.com_height_min, float(touchdown_vz[j]), robot)
    return out


def with_predicted_landings(spec, mpc, state, steps):
    """`spec` (the MPC's period, `Mpc._spec`, at `state`) with `step_height_mins` by
    `predicted_landing_height_mins` when scenario.Mpc.predicted_landing_height_min is
    on, each touchdown's v_z the plan's at the start of its long-term step's stance;
    else `spec` unchanged."""
    if not mpc.scenario.mpc.predicted_landing_height_min:
        return spec
    starts = mpc._step_starts
    vz = [
        float(
            mpc.plan.sample(
                min(float(starts[min(state.plan_step + j, len(starts) - 1)]), mpc.plan.duration)
            )[1][2]
        )
        for j in range(len(steps))
    ]
    spec.step_height_mins = predicted_landing_height_mins(spec, steps, vz)
    return spec


def landing_solver(mpc, state, solver):
    """`solver` with scenario.Mpc.landing_sqp_iterations SQP iterations at most in a
    landing's first periods: the stance right after a planned flight, its foothold
    measured, the clock at one of its first LANDING_SQP_SAMPLES samples (from the warm
    start of the period before the touchdown the real-time SQP needed about 10
    iterations in step_transition under full physics, against the default 6). Else
    `solver` itself."""
    n = mpc.scenario.mpc.landing_sqp_iterations
    if n is None or solver.name != "sqp" or not state.foothold_measured:
        return solver
    after_flight = state.plan_step > 0 and mpc._step_layout(state.plan_step - 1)[1] > 0
    if not after_flight or state.sample_in_step >= LANDING_SQP_SAMPLES:
        return solver
    n = max(int(n), int(solver.sqp.max_iterations))
    return replace(solver, sqp=replace(solver.sqp, max_iterations=n))
