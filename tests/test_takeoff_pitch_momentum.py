"""The take-off's angular momentum that pre-compensates the legs' sweep in a flight:
`simulation.takeoff_pitch_momentum` κ (the gain `ControllerGains.
takeoff_pitch_momentum`) aims the stance's angular-momentum damping in the take-off
window at L_d = I_yy κ v_to about the heading's y axis (nose-down for a forward take-off).
"""

import math

import numpy as np
import pytest
from helpers import jump_slope_first_flight
from pydrake.systems.framework import DiagramBuilder

from drake_locomotion.diagrams.multibody import add_multibody_loop
from drake_locomotion.scenario import load_scenario
from drake_locomotion.systems.controller_gains import robot_scale
from drake_locomotion.terrain import TerrainModel

# The field's loading and its bad values: tests/test_flight_swing_height.py.


def _controller(kappa: float):
    scenario = load_scenario(scenario_text=f"{{simulation: {{takeoff_pitch_momentum: {kappa}}}}}")
    loop = add_multibody_loop(DiagramBuilder(), scenario, TerrainModel(scenario.terrain))
    return loop


@pytest.mark.parametrize("heading", [0.0, 0.7, -2.5])
def test_the_target_turns_the_robot_nose_down_by_kappa_per_metre_of_flight(heading):
    loop = _controller(0.5)
    ctrl = loop.controller
    inertia = robot_scale(loop.plant).inertia[1]
    assert inertia > 0.0
    forward = np.array([math.cos(heading), math.sin(heading), 0.0])
    ctrl._takeoff_time = 1.0
    ctrl._takeoff_velocity = 0.6 * forward + (0.0, 0.0, 1.5)
    L = ctrl._takeoff_momentum_target(heading)
    # About the heading's y axis: horizontal and across the travel (no roll, no yaw).
    assert abs(L @ forward) < 1e-12 and L[2] == 0.0
    # Nose-down for a forward take-off: ω = L / I_yy about ŷ_h = ẑ × x̂_h; the nose
    # x̂_h then moves down (ω × x̂_h points along -ẑ).
    assert np.cross(L, forward)[2] < 0.0
    # A flight of T turns the whole robot by |L| T / I_yy = κ v_to T: κ per metre.
    T = 0.3
    assert np.linalg.norm(L) * T / inertia == pytest.approx(0.5 * 0.6 * T, rel=1e-12)
    # A take-off backwards turns it the other way; a vertical one not at all.
    ctrl._takeoff_velocity = -0.6 * forward
    assert np.cross(ctrl._takeoff_momentum_target(heading), forward)[2] > 0.0
    ctrl._takeoff_velocity = np.array([0.0, 0.0, 1.5])
    np.testing.assert_allclose(ctrl._takeoff_momentum_target(heading), 0.0, atol=1e-15)


def test_off_or_outside_a_take_off_window_there_is_no_target():
    ctrl = _controller(0.5).controller
    ctrl._takeoff_time = None  # not in a take-off window
    assert ctrl._takeoff_momentum_target(0.0) is None
    off = _controller(0.0).controller
    off._takeoff_time, off._takeoff_velocity = 1.0, np.array([0.6, 0.0, 1.5])
    assert off._takeoff_momentum_target(0.0) is None


@pytest.mark.slow
def test_the_take_off_momentum_lands_jump_slope_first_flight_less_nose_up():
    """jump_slope's first flight under full physics: with κ = 0.3 rad/m the stance
    leaves with more nose-down angular momentum about the CoM than without (which
    holds through the flight: only gravity acts), and the torso touches down less
    nose-up."""
    rows = {}
    for kappa in (0.0, 0.3):
        # With the carry at 0 too, κ = 0 is the carry test's run without the carry.
        row = jump_slope_first_flight(flight_carry_free_feet=0.0, takeoff_pitch_momentum=kappa)
        rows[kappa] = row
        assert abs(row["L_td"][1] - row["L_to"][1]) < 0.05  # L_y [N m s] conserved
    assert rows[0.3]["L_to"][1] > rows[0.0]["L_to"][1] + 0.2
    assert rows[0.0]["rpy_td"][1] < np.radians(-10.0)  # nose-up without it
    assert rows[0.3]["rpy_td"][1] > rows[0.0]["rpy_td"][1] + np.radians(4.0)
