"""Eq. (9) for a pair of feet on two levels (a pair straddling a step's edge).

The point-mass foothold of a pair is the midpoint of its two feet, and on a step its
height is the mean of the two levels (Eq. 15's pair rule). Eq. (9) bounds ||c - p^f||
from that midpoint, so it does not see that the foot on the lower level is half the
level difference Δ farther from its hip, nor that the one on the upper level is as
much nearer. (Under full physics in step_transition the plan's take-off from the pair
straddling the edge put the lower hip 0.679 m from its foot, 1.13 times the straight
leg, and the robot left 8 cm low: `benchmarks/straddle_takeoff_check.py`.)

The controller pitches the torso toward the rise under the hips (at most
STRADDLE_TORSO_PITCH), which lowers the lower foot's hip by L sin θ (L the hips' half
length). Per foot, with a level foothold row's vertical leg c_z - p_z, the lower foot's
leg is about (c_z - p_z) + d and the upper one's (c_z - p_z) - d, with

    d = |Δ| / 2 - L sin θ,   θ = min(atan(|Δ| / 2L), STRADDLE_TORSO_PITCH),

so Eq. (9) for the pair on two levels is measured from the point d below the foothold:

    r_low² <= ||c_k - p^f_j + d_j e_z||² <= r_upp²,

r_upp from the lower foot (the one that runs out of reach first), r_low from it too,
which leaves the upper foot's leg, the one that folds, r_low - 2d. One row per knot, as
for a pair on one level (d = 0: the row is the level one, the same numbers): the
MPC's relaxations of the first step's r_low and r_upp (`step_guess`) write the same
bounds less d², `row_constants`.

Opt-in (`terrain.straddle_leg_rows`, off: the paper's row from the foothold). With it
step_transition's straddling take-off comes within the lower leg's reach in the plan
(c_z 0.645 against 0.695 m), but under full physics the runs fall at the first
landing on the straddling pair (mean 3.41 s over 5 start offsets against 4.81 s;
docs/notes/full_physics.md, round 9).
"""

from __future__ import annotations

import numpy as np

# The controller's largest torso pitch toward the terrain's rise under the hips [rad]
# (the default of systems.controller_gains.ControllerGains.max_terrain_pitch, which
# takes it from here: the planner does not read the controller's gains).
STRADDLE_TORSO_PITCH = 0.17


def straddle_rows_on(terrain) -> bool:
    """Whether Eq. (9) measures a straddling pair's legs from below its foothold: a
    step terrain (a TerrainModel) with `terrain.straddle_leg_rows` on."""
    return terrain.kind == "step" and bool(terrain.config.straddle_leg_rows)


def level_leg_shift(rise: float, hip_half_length: float) -> float:
    """d of the module docstring for a pair whose feet are `rise` apart in height
    (either sign) [m]: 0 for a pair on one level, never negative."""
    half = 0.5 * abs(float(rise))
    if half == 0.0:
        return 0.0
    L = float(hip_half_length)
    pitch = min(float(np.arctan2(half, L)), STRADDLE_TORSO_PITCH) if L > 0 else 0.0
    return max(0.0, half - L * float(np.sin(pitch)))


def pair_leg_shifts(spec, pair_pieces) -> np.ndarray:
    """Per step, d [m] (module docstring) of its pair from the terrain pieces its feet are
    assigned to (`pair_pieces(spec)`: `constraints.pair_pieces`), at the feet
    p^f ± r_trot / 2 of the guessed foothold, on a step terrain with
    `straddle_leg_rows`; zeros elsewhere (one affine piece, or a height map, a smooth
    surface: Eq. 9 as the paper's)."""
    S = len(spec.schedule.steps)
    out = np.zeros(S)
    if not straddle_rows_on(spec.terrain):
        return out
    pieces = pair_pieces(spec)
    guess = spec.guess_footholds
    halves = 0.5 * np.asarray(spec.support_lines, dtype=float)
    for j, (plus, minus) in enumerate(pieces):
        g = np.asarray(guess[j], dtype=float)[:2] if guess is not None else np.zeros(2)
        h = halves[j, :2]
        a, b = g + h, g - h
        rise = (plus.z0 + plus.gx * a[0] + plus.gy * a[1]) - (
            minus.z0 + minus.gx * b[0] + minus.gy * b[1]
        )
        out[j] = level_leg_shift(rise, spec.robot.hip_half_length)
    return out


def foothold_leg_shift(terrain, foothold, half, hip_half_length: float) -> float:
    """d [m] of a pair at `foothold` with its feet at ± `half` (x, y) [m] on `terrain`
    (a TerrainModel): the shift of the pair the MPC's first step stands on or lands on,
    from the terrain under its feet (0 unless `straddle_rows_on`)."""
    if not straddle_rows_on(terrain):
        return 0.0
    p = np.asarray(foothold, dtype=float)[:2]
    h = np.asarray(half, dtype=float)[:2]
    rise = float(terrain.height(*(p + h))) - float(terrain.height(*(p - h)))
    return level_leg_shift(rise, hip_half_length)


def leg_vector(c, p, d) -> np.ndarray:
    """c - p^f + d e_z (the leg of Eq. 9 for the pair, module docstring) [m]; c, p of
    shape (..., 3), d broadcast over the leading axes."""
    out = np.asarray(c, dtype=float) - np.asarray(p, dtype=float)
    out[..., 2] += d
    return out


def leg_row_terms(d: float) -> tuple[np.ndarray, np.ndarray, float]:
    """(Q, b, κ) of ||c - p + d e_z||² = ½ zᵀQz + bᵀz + κ over z = (c, p^f) [m²]."""
    Q = np.zeros((6, 6))
    Q[:3, :3] = 2 * np.eye(3)
    Q[3:, 3:] = 2 * np.eye(3)
    Q[:3, 3:] = Q[3:, :3] = -2 * np.eye(3)
    b = np.zeros(6)
    if d != 0.0:
        b[2], b[5] = 2.0 * d, -2.0 * d
    return Q, b, float(d) * float(d)


def row_constants(shifts, knots) -> np.ndarray:
    """Per Eq. (9) row (one per stance knot (k, j) of `knots`), the constant d_j² its
    bounds carry [m²] (`shifts`: `pair_leg_shifts`): a bound r² is written r² - d_j²."""
    d = np.asarray(shifts, dtype=float)
    return np.array([d[j] ** 2 for _k, j in knots], dtype=float)
