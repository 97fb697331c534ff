"""The flight swing's arc height as a scenario choice: `simulation.flight_swing_height`
replaces `ControllerGains.flight_swing_height` in the multibody loop's controller."""

import types

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_locomotion.diagrams.multibody import add_multibody_loop
from drake_locomotion.scenario import ScenarioError, load_scenario
from drake_locomotion.systems.controller_gains import ControllerGains, scenario_gains
from drake_locomotion.terrain import TerrainModel


def _flying_schedule():
    """Legs 0-1 swing from sample 0 to their touchdown at 8, a flight at samples 4-5."""
    stance = np.ones((10, 4), dtype=bool)
    stance[:, :2] = False
    stance[4:6] = False
    return types.SimpleNamespace(stance=stance)


def test_unset_keeps_the_gain_and_a_value_replaces_it():
    gains = ControllerGains(flight_swing_height=0.14)
    assert scenario_gains(load_scenario(), gains) is gains
    chosen = load_scenario(scenario_text="{simulation: {flight_swing_height: 0.05}}")
    assert scenario_gains(chosen, gains).flight_swing_height == pytest.approx(0.05)
    assert scenario_gains(chosen, gains).swing_kp == gains.swing_kp


@pytest.mark.parametrize("value", [-0.01, 1.5, "high"])
def test_a_bad_value_is_one_error_naming_the_field(value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{simulation: {{flight_swing_height: {value}}}}}")
    assert "flight_swing_height" in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("height", [0.0, 0.2])
def test_the_loop_controller_arcs_at_the_scenario_height(height):
    scenario = load_scenario(scenario_text=f"{{simulation: {{flight_swing_height: {height}}}}}")
    loop = add_multibody_loop(DiagramBuilder(), scenario, TerrainModel(scenario.terrain))
    apex = loop.controller._swing_apex(_flying_schedule(), 0, 8)
    # 0: the scenario's own swing height in a flight too; else the chosen arc.
    assert apex == pytest.approx(height if height > 0 else scenario.simulation.swing_height)
