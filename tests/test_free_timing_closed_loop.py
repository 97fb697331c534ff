"""A plan whose step durations were decisions (scenario.StepTiming) in closed loop
(planning/solved_timing.py, simulation.closed_loop_timing): the robot steps at the
plan's solved durations, on the MPC's sample grid, and reaches the target."""

from __future__ import annotations

import numpy as np
from helpers import SCENARIOS

from drake_locomotion.planning.check import step_durations
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run


def stance_runs(support) -> list[int]:
    """Consecutive log samples (control periods) on each foothold, in order."""
    runs, last = [], None
    for s in np.asarray(support):
        if s >= 0 and s == last:
            runs[-1] += 1
        elif s >= 0:
            runs.append(1)
        last = s
    return runs


def test_walk_flat_free_runs_its_solved_durations_to_the_target():
    scenario = load_scenario(SCENARIOS / "walk_flat_free.yaml", "walk_flat_free")
    free = plan_long_term(scenario).plan
    solved, _ = step_durations(free)
    dt = free.dt
    # The optimizer moved the durations off the scenario's 0.5 s guess.
    assert np.max(np.abs(solved - 0.5)) > 0.5 * dt
    result = run(scenario, free, meshcat=None, progress=False)
    assert result.success, result.termination
    # The plan the loop tracked is the fixed-timing plan at the solved durations.
    executed, aerial = step_durations(result.long_term)
    assert np.all(aerial == 0.0)
    np.testing.assert_allclose(executed, solved, atol=0.5 * dt + 1e-9)
    # Every step between the first and the last (start and stop stand longer) stood on
    # its foothold for its solved stance duration, in control periods.
    runs = stance_runs(result.support)[1 : len(solved) - 1]
    assert len(runs) == len(solved) - 2, runs
    np.testing.assert_array_equal(runs, np.round(executed[1 : len(runs) + 1] / dt).astype(int))
