"""The foothold feedback on a failed MPC period (`ControllerGains.
failed_foothold_max_shift`, the scenario's `simulation.failed_foothold_max_shift`):
while the controller follows a horizon made from a state the robot has left, the swing
may land as far as the measured capture point error asks, so that the linear inverted
pendulum over the landing stops the CoM instead of letting it diverge."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_locomotion.diagrams.multibody import add_multibody_loop
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.scenario import ScenarioError, load_scenario
from drake_locomotion.systems.controller_gains import ControllerGains, scenario_gains
from drake_locomotion.terrain import TerrainModel

G = -float(GRAVITY[2])


def _controller(text: str = "{}"):
    scenario = load_scenario(
        scenario_text=f"{{simulation: {{plant: multibody, {text}}}}}" if text else None
    )
    loop = add_multibody_loop(DiagramBuilder(), scenario, TerrainModel(scenario.terrain))
    return loop.controller, scenario


def _pendulum(d0, v0, omega, T):
    """The linear inverted pendulum (d, ḋ) after T from (d0, ḋ0), d the CoM's offset
    from the foot."""
    ch, sh = np.cosh(omega * T), np.sinh(omega * T)
    return d0 * ch + v0 / omega * sh, d0 * omega * sh + v0 * ch


@pytest.mark.parametrize("vy", [0.8, -0.9])
def test_a_failed_period_s_landing_catches_a_drift_the_capped_one_does_not(vy):
    ctrl, scenario = _controller("failed_foothold_max_shift: 0.3")
    h = float(scenario.robot.nominal_com_height)
    omega = np.sqrt(G / h)
    c = np.array([0.0, 0.0, h])
    c_dot = np.array([0.0, vy, 0.0])
    zero = np.zeros(3)
    # The reference (the stale horizon) at rest on the CoM: the error is the drift.
    caught = ctrl._foothold_feedback_shift(c, c, c_dot, zero, failed=True)
    capped = ctrl._foothold_feedback_shift(c, c, c_dot, zero, failed=False)
    assert np.hypot(*capped[:2]) == pytest.approx(ctrl._gains.foothold_max_shift)
    for shift, stops in ((caught, True), (capped, False)):
        # The landing foot at the shift; the CoM over it from -shift with the drift.
        d0, v0 = -float(shift[1]), vy
        # Orbital energy ḋ² - ω² d²: negative, the CoM turns back before the foot.
        energy = v0**2 - (omega * d0) ** 2
        d_end, v_end = _pendulum(d0, v0, omega, 0.5)
        if stops:
            assert energy < 0.0
            assert np.sign(v_end) == -np.sign(vy)  # turned back within the stance
            assert abs(d_end) < abs(d0)
        else:
            assert energy > 0.0
            # Past the foot and still moving away from it: the pendulum runs off.
            assert np.sign(d_end) == np.sign(vy)
            assert np.sign(v_end) == np.sign(vy)
            assert abs(v_end) > np.sqrt(energy)
    # The shift never exceeds the field.
    far = ctrl._foothold_feedback_shift(c, c, 10.0 * c_dot, zero, failed=True)
    assert np.hypot(*far[:2]) == pytest.approx(0.3)


def test_an_applied_period_and_the_option_off_keep_the_capped_feedback():
    on, _ = _controller("failed_foothold_max_shift: 0.3")
    off, _ = _controller("")
    rng = np.random.default_rng(3)
    for _ in range(20):
        c, c_d, c_dot, v_d = (rng.normal(scale=0.3, size=3) for _ in range(4))
        want = off._foothold_feedback_shift(c, c_d, c_dot, v_d, failed=False)
        assert np.array_equal(on._foothold_feedback_shift(c, c_d, c_dot, v_d, False), want)
        assert np.hypot(*want[:2]) <= off._gains.foothold_max_shift + 1e-12


def test_the_default_is_off_and_the_scenario_field_replaces_it():
    gains = ControllerGains()
    assert gains.failed_foothold_max_shift == 0.0
    assert scenario_gains(load_scenario(), gains) is gains
    chosen = scenario_gains(
        load_scenario(scenario_text="{simulation: {failed_foothold_max_shift: 0.25}}"), gains
    )
    assert chosen.failed_foothold_max_shift == pytest.approx(0.25)


@pytest.mark.parametrize("value", [-0.01, 0.5, "far"])
def test_a_bad_value_is_one_error_naming_the_field(value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{simulation: {{failed_foothold_max_shift: {value}}}}}")
    assert "failed_foothold_max_shift" in str(err.value)
    assert "\n" not in str(err.value)
