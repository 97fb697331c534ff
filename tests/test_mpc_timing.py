"""Online timing adaptation of the MPC (scenario.MpcTiming, issue 13): the step in
progress is shortened or lengthened by whole samples within its bounds, the clock
advances by 0, 1 or 2 samples, and an adapted horizon is kept only when it costs less
than the unadapted one from the same state."""

from __future__ import annotations

import dataclasses

import numpy as np
from helpers import WALK_FLAT

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario


def test_adapted_steps_stay_in_bounds_and_cost_less():
    scenario = load_scenario(
        WALK_FLAT,
        scenario_text=(
            "{gait: {segments: [{kind: walking_trot, steps: 4, stance_duration: 0.5}]},"
            " task: {target: [0.8, 0.0]},"
            " mpc: {timing: {max_shorten_samples: 1, max_lengthen_samples: 1}}}"
        ),
    )
    plan = plan_long_term(scenario).plan
    adaptive = Mpc(scenario, plan)
    # The reference: the same solver (timing puts a real-time sqp in the converged mode).
    plain = Mpc(
        dataclasses.replace(
            scenario,
            mpc=dataclasses.replace(scenario.mpc, timing=None, solver=adaptive.solver),
        ),
        plan,
    )
    assert not adaptive.solver.sqp.real_time
    state = adaptive.initial_state()
    c, v, _ = plan.sample(0.0)
    dt = adaptive.dt
    shifts = []
    for i in range(16):
        t = i * dt
        desired = np.tile(plan.sample(t)[1], (adaptive.horizon_samples, 1))
        args = (c, v, desired, t)
        _, reference = plain.solve(state, *args, t=t)
        before = state
        state, solution = adaptive.solve_adapting_timing(state, *args, t=t)
        assert -1 <= state.timing_shift <= 1
        if state.step == before.step:
            assert state.sample_in_step - before.sample_in_step in (0, 1, 2)
        if solution.success and reference.success:
            assert solution.horizon.metadata["cost"] <= reference.horizon.metadata["cost"] + 1e-9
        shifts.append(state.timing_shift)
        # The point mass under the applied c̈ and a lateral push in periods 4-7 [m/s²].
        a = solution.acceleration + (np.array([0.0, 1.0, 0.0]) if 4 <= i < 8 else 0.0)
        c, v = c + v * dt + 0.5 * a * dt * dt, v + a * dt
    assert any(s != 0 for s in shifts), "the timing never changed"
