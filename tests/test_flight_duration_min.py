"""StepTiming.flight_duration_min (issue 12, step_emergent): once the optimizer makes
a step fly, its aerial phase lasts at least the minimum; the steps that walk still
walk, and every row of the plan holds at its own intervals."""

from __future__ import annotations

import numpy as np
from helpers import SCENARIOS

from drake_locomotion.planning.check import TOLERANCE, step_durations
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.timing import SNAP_FLIGHT
from drake_locomotion.scenario import load_scenario

EMERGENT = SCENARIOS / "step_emergent.yaml"


def _emergent(flight_min: str = "") -> object:
    node = f", flight_duration_min: {flight_min}" if flight_min else ""
    return load_scenario(
        EMERGENT,
        scenario_text=(
            "{gait: {segments: [{kind: walking_trot, steps: 11, stance_duration: 0.5,"
            " timing: {stance_duration: [0.3, 0.6], aerial_duration: [0.0, 0.3]"
            f"{node}}}}}]}}}}"
        ),
    )


def test_a_step_that_flies_lasts_at_least_the_minimum():
    """step_emergent's band makes the steps at the edge fly (walking cannot climb the
    step); with a 0.2 s minimum each flying step's flight lasts 0.2-0.3 s, its
    ballistic rise (v_z²/2g at the take-off) is that of a jump, the plan's rows hold,
    and the steps the optimizer leaves on the ground keep no flight. Without the
    minimum the same plan's flights are shorter (the premise)."""
    least = 0.2
    base = plan_long_term(_emergent()).plan
    _, base_aerial = step_durations(base)
    flying = base_aerial > SNAP_FLIGHT
    assert flying.any() and base_aerial[flying].min() < least

    res = plan_long_term(_emergent(str(least)))
    assert res.success, res.violations
    assert max(res.violations.values()) <= TOLERANCE
    _, aerial = step_durations(res.plan)
    flies = aerial > SNAP_FLIGHT
    assert flies.any()
    assert aerial[flies].min() >= least - 1e-6 and aerial[flies].max() <= 0.3 + 1e-6
    # The walk before the edge keeps walking (the optimizer still decides).
    assert np.all(aerial[:3] <= SNAP_FLIGHT)
    plan = res.plan
    for j in np.flatnonzero(flies):
        k = int(np.flatnonzero(plan.step_of_sample == j)[-1]) + 1  # the take-off knot
        land = int(np.flatnonzero(plan.step_of_sample == j + 1)[0])  # the touchdown knot
        assert abs(plan.times[land] - plan.times[k] - aerial[j]) <= 1e-6
        # A flight of T s that lands no lower than it left needs v_z >= g T / 2.
        assert plan.com_position[land, 2] >= plan.com_position[k, 2] - 1e-6
        assert plan.com_velocity[k, 2] >= 9.81 * aerial[j] / 2 - 1e-3
