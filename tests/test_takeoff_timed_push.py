"""The timed take-off push (`ControllerGains.takeoff_timed_push`,
`simulation.takeoff_timed_push`): the stroke's time, the start rule, the hold of the
stance's height at its low, and the scenario field."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from drake_locomotion.control.takeoff import stroke_time, timed_push_starts
from drake_locomotion.scenario import load_scenario
from drake_locomotion.scenario.tree import ScenarioError
from drake_locomotion.systems.controller_flight import FlightPhases
from drake_locomotion.systems.controller_gains import ControllerGains, scenario_gains


@pytest.mark.parametrize("v0, v1, h", [(0.0, 2.1, 0.08), (0.3, 1.67, 0.04), (-0.1, 2.0, 0.1)])
def test_stroke_time_is_the_constant_acceleration_strokes(v0, v1, h):
    # Integrate a constant-acceleration stroke from max(v0, 0) to v1 over h.
    u0 = max(v0, 0.0)
    a = (v1 * v1 - u0 * u0) / (2.0 * h)
    dt, z, v, t = 1e-6, 0.0, u0, 0.0
    while z < h:
        v += a * dt
        z += v * dt
        t += dt
    assert v == pytest.approx(v1, rel=1e-3)
    assert stroke_time(h, v0, v1) == pytest.approx(t, rel=1e-3)


def test_the_push_starts_when_the_time_left_is_the_strokes():
    need = stroke_time(0.08, 0.0, 2.1)
    assert not timed_push_starts(need + 0.01, 0.08, 0.0, 2.1)
    assert timed_push_starts(need - 0.001, 0.08, 0.0, 2.1)
    # No rise left to the reach: the push starts at once.
    assert timed_push_starts(0.2, 0.0, 0.0, 2.1)


def _hold(ref_z, pushing_at=None):
    """The held reference heights of a window whose reference heights are `ref_z`."""
    ctl = SimpleNamespace(_takeoff_time=1.0, _timed_low=None, _timed_pushing=False)
    out = []
    for i, z in enumerate(ref_z):
        if pushing_at is not None and i >= pushing_at:
            ctl._timed_pushing = True
        c, v, a = FlightPhases._timed_push_hold(
            ctl, np.array([0.0, 0.0, z]), np.array([0.0, 0.0, 0.5]), np.array([0.0, 0.0, 3.0])
        )
        out.append((c[2], v[2], a[2]))
    return np.array(out), ctl


def test_the_window_holds_the_stance_at_its_lowest_reference():
    ref = [0.56, 0.54, 0.52, 0.53, 0.55, 0.58]
    held, _ = _hold(ref)
    assert np.allclose(held[:3, 0], ref[:3])  # follows the reference down
    assert np.allclose(held[3:, 0], 0.52)  # not up: held at the low, at rest
    assert np.allclose(held[3:, 1:], 0.0)
    # Once the push starts the reference is the MPC's again.
    pushed, _ = _hold(ref, pushing_at=4)
    assert np.allclose(pushed[4:, 0], ref[4:])


def test_the_hold_resets_out_of_a_window():
    _, ctl = _hold([0.52, 0.55], pushing_at=1)
    ctl._takeoff_time = None
    FlightPhases._timed_push_hold(ctl, np.zeros(3), np.zeros(3), np.zeros(3))
    assert ctl._timed_low is None and not ctl._timed_pushing


def test_the_scenario_field_sets_the_gain_and_is_off_by_default():
    gains = ControllerGains()
    assert not gains.takeoff_timed_push
    assert not scenario_gains(load_scenario(), gains).takeoff_timed_push
    text = "{simulation: {takeoff_timed_push: true}}"
    assert scenario_gains(load_scenario(scenario_text=text), gains).takeoff_timed_push


@pytest.mark.parametrize("value", ["3", "maybe", "[true]"])
def test_a_bad_value_is_one_error_line(value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{simulation: {{takeoff_timed_push: {value}}}}}")
    message = str(err.value)
    assert "\n" not in message and "simulation.takeoff_timed_push" in message


def test_the_window_and_crouch_fields_set_their_gains():
    text = "{simulation: {takeoff_window: 0.25, takeoff_crouch: 0.08}}"
    chosen = scenario_gains(load_scenario(scenario_text=text), ControllerGains())
    assert (chosen.takeoff_window, chosen.takeoff_crouch) == (0.25, 0.08)


@pytest.mark.parametrize("text", ["takeoff_window: -0.1", "takeoff_crouch: 0.5"])
def test_a_window_or_crouch_out_of_range_is_one_error_line(text):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{simulation: {{{text}}}}}")
    message = str(err.value)
    assert "\n" not in message and text.split(":")[0] in message
