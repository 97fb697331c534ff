"""The free feet carried through a flight: `simulation.flight_carry_free_feet` (the
gain `ControllerGains.flight_carry_free_feet`) moves the lift-off points of the feet
that do not land next with the flying CoM, and leaves the landing pair's alone."""

import types

import numpy as np
import pytest
from helpers import jump_slope_first_flight
from pydrake.systems.framework import DiagramBuilder

from drake_locomotion.diagrams.multibody import add_multibody_loop
from drake_locomotion.scenario import load_scenario
from drake_locomotion.terrain import TerrainModel

# The field's loading and its bad values: tests/test_flight_swing_height.py.


def _controller(carry: float):
    scenario = load_scenario(scenario_text=f"{{simulation: {{flight_carry_free_feet: {carry}}}}}")
    loop = add_multibody_loop(DiagramBuilder(), scenario, TerrainModel(scenario.terrain))
    ctrl = loop.controller
    # Samples 0-3 a flight, 4 on: legs 0 and 3 land at 4, legs 1 and 2 at 8.
    any_stance = np.array([False] * 4 + [True] * 6)
    ctrl._schedule_lists = types.SimpleNamespace(any_stance=any_stance)
    ctrl._swing_next[:] = [4, 8, 8, 4]
    return ctrl


@pytest.mark.parametrize("carry", [1.0, 2.0])
def test_a_flight_moves_the_free_feet_with_the_com_and_not_the_landing_pair(carry):
    ctrl = _controller(carry)
    start = np.arange(12.0).reshape(4, 3)
    liftoff = start.copy()
    c0, c1, c2 = np.array([0.0, 0.0, 0.6]), np.array([0.01, 0.002, 0.61]), [0.025, 0.0, 0.6]
    swing = [0, 1, 2, 3]
    ctrl._carry_free_feet([], swing, liftoff, c0, 1)  # the flight's first tick
    np.testing.assert_array_equal(liftoff, start)
    ctrl._carry_free_feet([], swing, liftoff, c1, 2)
    ctrl._carry_free_feet([], swing, liftoff, np.array(c2), 3)
    moved = liftoff - start
    # The free pair (1, 2): carry times the CoM's horizontal motion, never vertically.
    for leg in (1, 2):
        np.testing.assert_allclose(moved[leg, :2], carry * (np.array(c2[:2]) - c0[:2]), atol=1e-12)
        assert moved[leg, 2] == 0.0
    # The landing pair (0, 3) lands on its foothold: not moved.
    np.testing.assert_array_equal(moved[[0, 3]], 0.0)


def test_a_stance_neither_moves_the_feet_nor_carries_the_flight_over():
    ctrl = _controller(1.0)
    liftoff = np.zeros((4, 3))
    ctrl._carry_free_feet([], [1, 2], liftoff, np.zeros(3), 2)
    # A foot stands (a touchdown): nothing moves, and the next flight starts afresh.
    ctrl._carry_free_feet([0, 3], [1, 2], liftoff, np.array([0.1, 0.0, 0.6]), 4)
    ctrl._carry_free_feet([], [1, 2], liftoff, np.array([0.3, 0.0, 0.6]), 2)
    np.testing.assert_array_equal(liftoff, 0.0)
    # A planned stance sample with no foot down (an early take-off) neither.
    ctrl._carry_free_feet([], [1, 2], liftoff, np.array([0.4, 0.0, 0.6]), 5)
    ctrl._carry_free_feet([], [1, 2], liftoff, np.array([0.5, 0.0, 0.6]), 6)
    np.testing.assert_array_equal(liftoff, 0.0)


@pytest.mark.slow
def test_carried_free_feet_turn_the_flying_torso_less_at_the_same_momentum():
    """jump_slope's first flight under full physics: the whole robot's angular momentum
    about its CoM holds through the flight either way (nothing but gravity acts), so
    the torso turns only against the legs; with the free pair carried twice the CoM's
    motion, its forward swing offsets the landing pair's sweep back, and the torso's
    nose-up turn in the flight is less than half of the one without."""
    turns = {}
    for carry in (0.0, 2.0):
        # The take-off's pitch momentum off: the carry's own turn.
        row = jump_slope_first_flight(flight_carry_free_feet=carry, takeoff_pitch_momentum=0.0)
        assert abs(row["L_td"][1] - row["L_to"][1]) < 0.05  # L_y [N m s] conserved
        turns[carry] = row["rpy_td"][1] - row["rpy_to"][1]
    assert turns[0.0] < np.radians(-5.0)  # nose-up without the carry
    assert abs(turns[2.0]) < 0.5 * abs(turns[0.0])
