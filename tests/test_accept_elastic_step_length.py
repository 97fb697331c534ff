"""A period whose regular QP is infeasible, applied when only Eq. 10 is exceeded
(`mpc.accept_elastic_step_length`): the elastic SQP's iterate, stopped at its iteration
limit, takes the wider step a lateral drift beyond Eq. 10's box needs, while every other
row passes the real-time test of any applied iterate (Eq. 9's reach, the CoP and
support-line rows, the dynamics)."""

import numpy as np
import pytest
from helpers import MPC_SOLVER_WITHOUT_CARRY, walk_flat_lateral_drift_period

from drake_locomotion.scenario import ScenarioError, load_scenario


def _period(on: bool, lateral_speed: float):
    text = f"{{mpc: {{accept_elastic_step_length: {str(on).lower()}, {MPC_SOLVER_WITHOUT_CARRY}}}}}"
    scenario, mpc, solution = walk_flat_lateral_drift_period(text, lateral_speed)
    return scenario, mpc, solution


def test_a_drift_past_the_step_box_is_applied_with_only_eq10_exceeded():
    """0.3 m/s sideways: off, the period fails (the elastic SQP stops at its iteration
    limit with Eq. 10 violated); on, that iterate is applied: its step is wider than the
    box toward the drift, and Eq. 9 (leg length) holds at every later stance knot."""
    _, _, off = _period(False, -0.3)
    assert not off.success and off.status.startswith("iteration limit"), off.status
    scenario, _, on = _period(True, -0.3)
    assert on.success and on.status.startswith("elastic Eq. 10"), on.status
    robot, tol = scenario.robot, scenario.mpc.accept_violation
    lateral = np.diff(on.horizon.footholds[:, 1])
    assert lateral.min() < robot.step_lateral_min - 0.05  # wider than the box, toward -y
    h = on.horizon
    first = h.step_of_sample[0]
    for k in np.flatnonzero(h.step_of_sample > first):
        r2 = float(np.sum((h.com_position[k] - h.footholds[h.step_of_sample[k]]) ** 2))
        assert robot.leg_length_min**2 - tol <= r2 <= robot.leg_length_max**2 + tol, k
    # The applied acceleration is the horizon's first sample: a stance with a contact
    # force (unilateral), not a free fall.
    assert on.acceleration[2] > -9.81 + 1.0


def test_within_the_box_nothing_changes():
    """0.2 m/s sideways: the regular QP is feasible; the same applied control."""
    _, _, off = _period(False, -0.2)
    _, _, on = _period(True, -0.2)
    assert off.success and on.success
    np.testing.assert_array_equal(off.acceleration, on.acceleration)
    np.testing.assert_array_equal(off.horizon.footholds, on.horizon.footholds)


@pytest.mark.parametrize("value", ["yes please", 3, "[true]"])
def test_a_bad_accept_elastic_step_length_is_one_error_naming_the_field(value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{mpc: {{accept_elastic_step_length: {value}}}}}")
    assert "accept_elastic_step_length" in str(err.value)
