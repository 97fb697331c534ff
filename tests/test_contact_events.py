"""The contact-corrected stance of the whole-body controller (`control.contact_events`):
touchdown from contact around a flight, not only from the clock, and a take-off that
leaves together."""

from __future__ import annotations

import numpy as np

from drake_locomotion.control.contact_events import (
    CONTACT_GAP,
    effective_stance,
    foot_in_contact,
)

NONE = np.zeros(4, dtype=bool)
PAIR_A = np.array([True, False, False, True])  # front_left + hind_right
PAIR_B = ~PAIR_A


def _stance(planned, was, contact, *, early=NONE, phase=None, took=NONE, end=False, landing=None):
    phase = np.zeros(4) if phase is None else np.asarray(phase, dtype=float)
    return effective_stance(planned, was, contact, early, phase, took, end, landing)


def test_foot_in_contact_needs_a_small_gap_and_no_lift_off_speed():
    gap = np.array([0.0, CONTACT_GAP * 2, 0.001, -0.001])
    speed = np.array([0.0, 0.0, 1.0, -0.5])
    np.testing.assert_array_equal(foot_in_contact(gap, speed), [True, False, False, True])


def test_early_touchdown_in_a_flight_stands_and_holds():
    # A flight (nothing planned): pair A touches in the second half of its swing.
    stance, early = _stance(NONE, NONE, PAIR_A, phase=[0.8, 0.8, 0.8, 0.8])
    np.testing.assert_array_equal(stance, PAIR_A)
    np.testing.assert_array_equal(early, PAIR_A)
    # Next tick it holds even if the contact test flickers.
    stance, early = _stance(NONE, stance, NONE, early=early, phase=[0.85] * 4)
    np.testing.assert_array_equal(stance, PAIR_A)
    # A foot in the first half of its swing near the ground (just lifted) does not.
    stance, _ = _stance(NONE, NONE, PAIR_A, phase=[0.1] * 4)
    np.testing.assert_array_equal(stance, NONE)


def test_late_touchdown_from_a_flight_waits_for_contact():
    only_front_left = np.array([True, False, False, False])
    stance, _ = _stance(PAIR_A, NONE, only_front_left, landing=np.ones(4, dtype=bool))
    np.testing.assert_array_equal(stance, only_front_left)
    # In a walk (no flight before) the planned stance begins on the clock.
    stance, _ = _stance(PAIR_A, NONE, only_front_left, landing=NONE)
    np.testing.assert_array_equal(stance, PAIR_A)


def test_take_off_leaves_together():
    # Pair B stands before a flight; its hind foot has left the ground.
    contact = np.array([False, True, False, False])
    stance, _ = _stance(PAIR_B, PAIR_B, contact, end=True)
    np.testing.assert_array_equal(stance, NONE)
    # Not at the end of a pre-flight stance: a lost contact keeps the foot in stance.
    stance, _ = _stance(PAIR_B, PAIR_B, contact, end=False)
    np.testing.assert_array_equal(stance, PAIR_B)
    # A foot that took off early in its planned stance does not stand again in it.
    stance, _ = _stance(PAIR_B, NONE, PAIR_B, took=PAIR_B)
    np.testing.assert_array_equal(stance, NONE)
