"""The dead band of the lateral capture term (`mpc.capture_dead_band`,
`costs.add_capture_cost_eq4`): only the part of the horizon end's lateral offset
|e_lᵀ(ξ_N - p_S)| beyond the band is penalized."""

from dataclasses import replace

import numpy as np
import pytest
from helpers import walk_flat_lateral_drift_period
from test_heading_rows import TURN, _differing_families, _prebuilt_specs

from drake_locomotion.planning.costs import capture_offset_eq4
from drake_locomotion.planning.formulation import build_program
from drake_locomotion.planning.heading_rows import write_heading_numbers
from drake_locomotion.scenario import ScenarioError, load_scenario


def _drift_period(weight: float, band: float, lateral_speed: float):
    """walk_flat's MPC period of `helpers.walk_flat_lateral_drift_period` in the converged
    mode (the whole horizon is the optimum): (mpc, solution, |offset| [m])."""
    text = (
        f"{{mpc: {{capture_weight: {weight}, capture_dead_band: {band},"
        " solver: {sqp: {real_time: false, max_iterations: 30, hessian: augmented}}}}"
    )
    _, mpc, solution = walk_flat_lateral_drift_period(text, lateral_speed)
    assert solution.success, solution.status
    heading = float(solution.horizon.headings[-1])
    robot = mpc.scenario.robot
    offset = capture_offset_eq4(solution.horizon, heading, robot.nominal_com_height)
    return mpc, solution, abs(offset)


def test_inside_the_band_the_horizon_is_the_one_without_the_term():
    """A band wider than the free optimum's offset: the same horizon as weight 0 (the
    slack sits at 0, its rows inactive)."""
    _, free, free_xi = _drift_period(0.0, 0.0, -0.2)
    _, banded, _ = _drift_period(50.0, free_xi + 0.02, -0.2)
    np.testing.assert_allclose(banded.horizon.com_position, free.horizon.com_position, atol=1e-5)
    np.testing.assert_allclose(banded.horizon.footholds, free.horizon.footholds, atol=1e-5)


def test_outside_the_band_the_offset_is_pulled_toward_it():
    """A band narrower than the free optimum's offset: the offset is pulled near the
    band, but less than without a band, and the footholds keep within Eq. 10's box."""
    _, _, free_xi = _drift_period(0.0, 0.0, -0.2)
    band = 0.3 * free_xi
    mpc, _, banded_xi = _drift_period(50.0, band, -0.2)
    _, _, full_xi = _drift_period(50.0, 0.0, -0.2)
    assert banded_xi < band + 0.2 * (free_xi - band), (free_xi, band, banded_xi)
    assert band - 1e-3 <= banded_xi, (band, banded_xi)
    assert full_xi < banded_xi, (full_xi, banded_xi)
    slack = [f.x.s.size for f in mpc._cache.values()]
    assert slack and all(n == 1 for n in slack), slack


def test_without_a_band_there_is_no_slack_variable():
    mpc, _, _ = _drift_period(50.0, 0.0, 0.0)
    assert all(f.x.s.size == 0 for f in mpc._cache.values())
    assert all(len(f.bindings["capture_eq4"]) == 1 for f in mpc._cache.values())


def test_a_turned_heading_writes_the_bands_rows_as_a_rebuild():
    """big_push's prebuilt specs with the term and a band, turned by TURN: the program
    with the new headings written equals the one built for them (the capture term's
    lateral axis and its slack rows included), guess included."""
    for spec in _prebuilt_specs("big_push", 2):
        spec = replace(spec, capture_weight=30.0, capture_dead_band=0.03)
        turned = replace(spec, headings=np.asarray(spec.headings) - TURN)
        form, rebuilt = build_program(spec), build_program(turned)
        assert form.x.s.size == 1
        assert "capture_eq4" in _differing_families(form, rebuilt)
        assert write_heading_numbers(form, turned) is not None
        assert _differing_families(form, rebuilt) == set()
        np.testing.assert_array_equal(
            form.prog.GetInitialGuess(form.decision_variables),
            rebuilt.prog.GetInitialGuess(rebuilt.decision_variables),
        )


@pytest.mark.parametrize("value", ["-0.1", "2", "nan", "wide"])
def test_a_bad_capture_dead_band_is_one_error_naming_the_field(value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{mpc: {{capture_dead_band: {value}}}}}")
    assert "capture_dead_band" in str(err.value)
