"""The flight swing's arc height as a scenario choice: `simulation.flight_swing_height`
replaces `ControllerGains.flight_swing_height` in the multibody loop's controller (and,
in the same two tests, `simulation.flight_carry_free_feet` its gain)."""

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


# The controller gains a scenario's `simulation` fields replace: (field, a value, bad
# values). Unset, the gain's own value stays and the gains object is the same.
SIMULATION_GAINS = [
    ("flight_swing_height", 0.05, [-0.01, 1.5, "high"]),
    ("flight_carry_free_feet", 2.0, [-0.5, 5.0, "far"]),
    ("takeoff_pitch_momentum", 0.6, [-0.1, 6.0, "nose"]),
    ("straddle_pitch_time", 0.2, [-0.1, 3.0, "soon"]),
    ("landing_low_flight_margin", 0.03, [-0.01, 0.5, "low"]),
]


@pytest.mark.parametrize("field, value, bad", SIMULATION_GAINS)
def test_unset_keeps_the_gain_and_a_value_replaces_it(field, value, bad):
    gains = ControllerGains(flight_swing_height=0.14)
    assert scenario_gains(load_scenario(), gains) is gains
    chosen = scenario_gains(
        load_scenario(scenario_text=f"{{simulation: {{{field}: {value}}}}}"), gains
    )
    assert getattr(chosen, field) == pytest.approx(value)
    others = [f for f, *_ in SIMULATION_GAINS if f != field] + ["swing_kp"]
    for other in others:
        assert getattr(chosen, other) == getattr(gains, other)


@pytest.mark.parametrize(
    "field, value", [(field, v) for field, _, bad in SIMULATION_GAINS for v in bad]
)
def test_a_bad_value_is_one_error_naming_the_field(field, value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{simulation: {{{field}: {value}}}}}")
    assert field in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("height", [0.0, 0.2])
def test_the_loop_controller_arcs_at_the_scenario_height(height):
    scenario = load_scenario(scenario_text=f"{{simulation: {{flight_swing_height: {height}}}}}")
    loop = add_multibody_loop(DiagramBuilder(), scenario, TerrainModel(scenario.terrain))
    apex = loop.controller._swing_apex(_flying_schedule(), 0, 8)
    # 0: the scenario's own swing height in a flight too; else the chosen arc.
    assert apex == pytest.approx(height if height > 0 else scenario.simulation.swing_height)
