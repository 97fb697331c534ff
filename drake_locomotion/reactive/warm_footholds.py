"""The warm start's foothold of the horizon's last step (`Mpc._spec`).

When the last horizon ended in the step the new horizon ends in, that step's foothold
in the warm start is the long-term plan's, offset to the measured CoM (main's rule
since round 5), or the iterate's own (`mpc.keep_last_foothold`). After a push the two
are far apart (point-mass big_push: 0.78 m), and the moment rows μ = (c - p) × (c̈ - g)
linearized at a foothold that jumped by that much need 3-4 real-time SQP iterations per
period for 15 periods. `mpc.reseed_last_foothold_within` D is the middle way: the
foothold moves from the iterate's toward the plan's by at most D in x-y per period (the
plan's itself when it is within D), so a walk, whose two stay within a few centimetres,
warm-starts as before, and after a push the guess walks over to the plan's.
"""

from __future__ import annotations

import numpy as np


def reseeded_last_foothold(iterate, planned, within: float | None) -> np.ndarray:
    """The warm start's last foothold: `planned` (the plan's, offset to the measured
    CoM) when `within` is None or it lies within `within` [m] of `iterate` in x-y;
    else `iterate` moved toward it by `within` in x-y."""
    planned = np.array(planned, dtype=float)
    if within is None:
        return planned
    iterate = np.asarray(iterate, dtype=float)
    gap = planned[:2] - iterate[:2]
    distance = float(np.hypot(gap[0], gap[1]))
    if distance <= within:
        return planned
    out = iterate.copy()
    out[:2] += gap * (within / distance)
    return out
