"""The lateral capture term at the MPC horizon's end (`mpc.capture_weight`,
`costs.add_capture_cost_eq4`): the horizon's lateral divergent component of motion
ξ = c + ċ/ω against its last foothold."""

from pathlib import Path

import numpy as np
import pytest
from helpers import walk_flat_lateral_drift_period

from drake_locomotion.planning.costs import capture_offset_eq4
from drake_locomotion.scenario import ScenarioError, load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _drift_period(weight: float, lateral_speed: float):
    """walk_flat's MPC in step 3, sample 2, on the plan but with `lateral_speed` [m/s]
    added to the measured CoM velocity, in the converged mode (so the whole horizon,
    not only its applied sample, is the optimum): (mpc, solution)."""
    text = (
        f"{{mpc: {{capture_weight: {weight}, solver: {{sqp: {{real_time: false,"
        " max_iterations: 30, hessian: augmented}}}}"
    )
    _, mpc, solution = walk_flat_lateral_drift_period(text, lateral_speed)
    return mpc, solution


def test_the_capture_term_pulls_the_horizons_end_divergence_onto_its_last_foothold():
    """0.2 m/s sideways (within what the step box can follow): without the term the
    horizon ends with its lateral ξ off its last foothold; with it, the offset and the
    end's lateral speed are smaller, and the footholds keep within Eq. 10's box."""
    mpc0, free = _drift_period(0.0, -0.2)
    mpc1, held = _drift_period(50.0, -0.2)
    assert free.success and held.success, (free.status, held.status)
    robot = mpc1.scenario.robot

    def offset(sol):
        heading = float(sol.horizon.headings[-1])
        return abs(capture_offset_eq4(sol.horizon, heading, robot.nominal_com_height))

    free_xi, held_xi = offset(free), offset(held)
    assert held_xi < 0.5 * free_xi, (free_xi, held_xi)
    assert abs(held.horizon.com_velocity[-1, 1]) < abs(free.horizon.com_velocity[-1, 1])
    lateral = np.diff(held.horizon.footholds[:, 1])
    tol = mpc1.scenario.mpc.accept_violation
    assert robot.step_lateral_min - tol <= lateral.min()
    assert lateral.max() <= robot.step_lateral_max + tol


def test_without_a_weight_the_program_has_no_capture_term():
    mpc, _ = _drift_period(0.0, 0.0)
    assert all(not form.bindings["capture_eq4"] for form in mpc._cache.values())
    mpc, _ = _drift_period(1.0, 0.0)
    assert all(len(form.bindings["capture_eq4"]) == 1 for form in mpc._cache.values())


@pytest.mark.parametrize("value", ["-1", "2e6", "nan", "heavy"])
def test_a_bad_capture_weight_is_one_error_naming_the_field(value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{mpc: {{capture_weight: {value}}}}}")
    assert "capture_weight" in str(err.value)
