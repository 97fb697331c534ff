"""Online timing adaptation of the MPC (scenario.MpcTiming, reactive/timing.py, issue 13
"Online"): the step in progress and the next step are shortened or lengthened by whole
samples within their bounds, a candidate is kept only when it costs less than the
horizon as timed now from the same state, a push makes the MPC step earlier with the
foothold toward the push, and without a push the timing is the plan's."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import WALK_FLAT

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.reactive.timing import timing_candidates, timing_score
from drake_locomotion.scenario import MpcTiming, load_scenario

BOUND = 2


@pytest.fixture(scope="module")
def walk():
    scenario = load_scenario(
        WALK_FLAT,
        scenario_text=(
            "{gait: {segments: [{kind: walking_trot, steps: 5, stance_duration: 0.5}]},"
            " task: {target: [1.0, 0.0]},"
            f" mpc: {{timing: {{max_shorten_samples: {BOUND}, max_lengthen_samples: {BOUND}}}}}}}"
        ),
    )
    return scenario, plan_long_term(scenario).plan


def closed_loop(scenario, plan, push, periods):
    """The point mass under the MPC's c̈ plus `push(i)` [m/s²] in period i, the MPC
    tracking the plan's velocity at its own time. Returns per period the state before
    the solve and after it, the solution and the solution of the horizon as timed
    before the period (no candidate tried) from the same state."""
    mpc = Mpc(scenario, plan)
    state = mpc.initial_state()
    c, v, _ = plan.sample(0.0)
    dt = mpc.dt
    out = []
    for i in range(periods):
        t = i * dt
        desired = np.tile(plan.sample(t)[1], (mpc.horizon_samples, 1))
        args = (c, v, desired, t)
        reference = mpc.solve(state, *args, t=t)[1]
        before = state
        state, solution = mpc.solve_adapting_timing(state, *args, t=t)
        out.append((before, state, solution, reference))
        a = solution.acceleration + push(i)
        c, v = c + v * dt + 0.5 * a * dt * dt, v + a * dt
    return mpc, out


def executed_steps(records):
    """(stance samples run, foothold) of every step the loop finished."""
    steps, count = [], 0
    for before, after, _solution, _ in records:
        count += 1
        if after.step != before.step:
            steps.append((count, after.previous_foothold.copy()))
            count = 0
    return steps


def test_candidates_respect_the_bounds():
    timing = MpcTiming(max_shorten_samples=1, max_lengthen_samples=2)
    # Sample 0: the step in progress has no fixed foothold yet, only the next step adapts.
    got = timing_candidates(timing, 0, 0, 0, 10, 10)
    assert {(c.stance_cut, c.next_cut) for c in got} == {(0, 1), (0, -1)}
    got = timing_candidates(timing, 1, -2, 3, 10, 10)
    assert {(c.stance_cut, c.next_cut) for c in got} == {(0, -2), (1, -1)}
    # The sample now applied must stay in stance: 10 - 2 = 8 samples, sample 8 is not.
    got = timing_candidates(timing, 1, 0, 8, 10, 10)
    assert (2, 0) not in {(c.stance_cut, c.next_cut) for c in got}
    # A one-sample stance is never shortened to nothing.
    got = timing_candidates(MpcTiming(max_shorten_samples=5), 0, 0, 0, 10, 1)
    assert all(c.next_cut < 1 for c in got)


def test_push_makes_the_mpc_step_earlier_toward_it(walk):
    scenario, plan = walk
    mpc0 = Mpc(scenario, plan)
    # Timing puts a real-time sqp in the converged mode.
    assert not mpc0.solver.sqp.real_time
    timing = scenario.mpc.timing
    n_stance = int(mpc0._n_stance[1])
    lateral = np.array([0.0, 1.0, 0.0])  # [m/s²], in periods 12-19 (step 1)

    def push(i):
        return lateral if 12 <= i < 20 else np.zeros(3)

    _, pushed = closed_loop(scenario, plan, push, 40)
    for before, after, solution, reference in pushed:
        for cut in (after.stance_cut, after.next_cut):
            assert -BOUND <= cut <= BOUND
        if after.step == before.step and solution.success and reference.success:
            # What is kept scores no worse than the horizon as timed before.
            kept = timing_score(
                timing, solution.horizon.metadata["cost"], after.stance_cut, after.next_cut
            )
            now = timing_score(
                timing, reference.horizon.metadata["cost"], before.stance_cut, before.next_cut
            )
            assert kept <= now + 1e-9
    steps = executed_steps(pushed)
    assert any(n < n_stance for n, _ in steps), f"no step shortened: {steps}"
    assert all(n_stance - BOUND <= n <= n_stance + BOUND for n, _ in steps[1:]), steps

    _, calm = closed_loop(scenario, plan, lambda i: np.zeros(3), 40)
    calm_steps = executed_steps(calm)
    # Without a push the timing is the plan's.
    assert all(after.stance_cut == 0 and after.next_cut == 0 for _, after, *_ in calm)
    assert [n for n, _ in calm_steps[1:]] == [n_stance] * (len(calm_steps) - 1)
    # The footholds after the push moved toward it (+y) against the calm run's.
    k = next(i for i, (n, _) in enumerate(steps) if n < n_stance)
    dy = [p[1] - q[1] for (_, p), (_, q) in zip(steps[k:], calm_steps[k:])]
    assert max(dy) > 0.02, dy
