"""Which feet the whole-body controller treats as stance at a tick: the plan's contact
schedule corrected by the contact the robot actually has (pure numpy). The clock alone
is wrong around a flight: a robot that left the ground slower than planned lands
early, one that left faster lands late, and a leg at the end of its reach leaves the
ground before the stance ends.

Rules, per foot (planned: the horizon's stance at this tick; was: the controller's
stance at the last tick; contact: the foot on the ground, `foot_in_contact`):

- Early touchdown: a foot planned in swing (or flight) that touches the ground in the
  second half of its swing (phase s > `touchdown_phase`) stands from then on, until its
  planned stance takes over (flag `early`).
- Late touchdown: a foot landing from a flight (`landing`), planned in stance, stands
  only once it touches the ground; until then it keeps reaching down toward its
  foothold. Out of a flight a planned stance begins on the clock (in a walk the other
  foot of the pair would otherwise carry the robot alone for a few ticks).
- Early take-off: in the last part of a stance that a flight follows, once any stance
  foot has left the ground (the leg at the end of its reach), every foot of that stance
  takes off at once: one foot pushing alone would spin the body before the flight.
  A foot that took off in its current planned stance does not stand again in it.
"""

from __future__ import annotations

import numpy as np

# Gap below which a foot counts as on the ground [m] ...
CONTACT_GAP = 0.004
# ... unless it moves away from the ground faster than this [m/s].
LIFTOFF_SPEED = 0.2


def foot_in_contact(gap: np.ndarray, normal_speed: np.ndarray) -> np.ndarray:
    """Per foot, on the ground: the sphere's gap to the terrain (along the normal) below
    CONTACT_GAP [m] and its speed away from the terrain below LIFTOFF_SPEED [m/s]."""
    return (np.asarray(gap) < CONTACT_GAP) & (np.asarray(normal_speed) < LIFTOFF_SPEED)


def effective_stance(
    planned: np.ndarray,
    was: np.ndarray,
    contact: np.ndarray,
    early: np.ndarray,
    swing_phase: np.ndarray,
    took_off_in_stance: np.ndarray,
    pre_flight_end: bool,
    landing: np.ndarray | None = None,
    *,
    touchdown_phase: float = 0.5,
) -> tuple[np.ndarray, np.ndarray]:
    """(stance, early) per foot (bool arrays of 4) by the rules of the module docstring.
    `swing_phase`: each swinging foot's phase s in [0, 1] (anything for stance feet);
    `took_off_in_stance`: the foot left the ground after its current planned stance
    began; `pre_flight_end`: the tick is in the last part of a stance a flight follows;
    `landing`: the feet coming down from a flight (default: all)."""
    planned = np.asarray(planned, dtype=bool)
    contact = np.asarray(contact, dtype=bool)
    early = np.asarray(early, dtype=bool) & ~planned
    # The per-foot rules on Python bools (a numpy element read costs more than the rule).
    planned_of, was_of, contact_of = (
        planned.tolist(),
        np.asarray(was, dtype=bool).tolist(),
        contact.tolist(),
    )
    early_of = early.tolist()
    landing_of = [True] * 4 if landing is None else np.asarray(landing, dtype=bool).tolist()
    stance_of = [False] * 4
    for i in range(4):
        if planned_of[i]:
            if was_of[i]:
                stance_of[i] = True
            elif not took_off_in_stance[i]:
                # Touchdown: on the clock, or out of a flight on contact (late).
                stance_of[i] = contact_of[i] or not landing_of[i]
        elif early_of[i] and was_of[i]:
            stance_of[i] = True  # an early touchdown holds
        elif not was_of[i] and contact_of[i] and swing_phase[i] > touchdown_phase:
            stance_of[i] = True
            early_of[i] = True
    stance = np.array(stance_of)
    early = np.array(early_of)
    if pre_flight_end and np.any(stance & planned & ~contact):
        stance &= ~planned
    return stance, early
