"""The MPC's guessed footholds on a step terrain, moved so that the terrain pieces
assigned from them can be reached (pure numpy).

On a step the program assigns each foot of a pair to the low or the high piece from the
guessed foothold (`constraints.add_terrain_eq15`) and keeps it `step_edge_margin` off
the edge. A guess taken from the long-term plan assumes the robot stands where the plan
does. After a foothold short of the plan's, the plan's next foothold may lie beyond
Eq. (10)'s step box of the one the robot stands on, or a foot of the pair may fall
inside the margin on the step's top, whose piece then asks the pair past the step box;
no iterate can satisfy both rows. Measured in step_transition under full physics: the
take-off stance's foothold 4.3 cm short of the plan's put the hind foot of the
straddling pair 0.6 cm past the edge (its piece needs the foothold 4.2 cm beyond the
step box), and a landing 5 cm short left the first foothold on the top 0.40 m ahead
against a 0.35 m bound; every MPC solve failed from then until the robot fell.

`reachable_step_guess` moves each guess into the step box of the one before it, and a
foot inside the band around the edge (±`step_edge_margin`) out of it on the side the
step box can reach, the nearer one first (the pair straddles the edge one step longer
rather than stepping too far)."""

from __future__ import annotations

import numpy as np

from drake_locomotion.point_mass import heading_frame
from drake_locomotion.scenario import Robot, Terrain


def _into_step_box_eq10(p, base, heading, robot: Robot) -> np.ndarray:
    """p (x, y) moved into l_low <= R(ψ)ᵀ (p - base) <= l_upp (forward, lateral) [m]."""
    bounds = (
        (robot.step_forward_min, robot.step_forward_max),
        (robot.step_lateral_min, robot.step_lateral_max),
    )
    moved = np.zeros(2)
    for e, (lo, hi) in zip(heading_frame(float(heading)), bounds):
        moved += float(np.clip(e @ (p - base), lo, hi)) * np.asarray(e, dtype=float)
    return base + moved


def _in_step_box_eq10(p, base, heading, robot: Robot) -> bool:
    return bool(np.allclose(_into_step_box_eq10(p, base, heading, robot), p, atol=1e-9))


def reachable_step_guess(
    footholds: np.ndarray,
    halves: np.ndarray,
    previous: np.ndarray | None,
    headings: np.ndarray,
    robot: Robot,
    terrain: Terrain,
    first_fixed: bool,
) -> np.ndarray:
    """`footholds` (steps x 3) [m] moved as the module says: `halves` (steps x 3) the
    half support lines (the pair's feet at p ± half) [m], `previous` the foothold before
    the first step (None: the first is not bounded), `first_fixed`: the first foothold
    is where the feet stand (left as it is). The x-y are moved; z is the caller's."""
    out = np.array(footholds, dtype=float)
    edge, margin = float(terrain.step_x), float(terrain.step_edge_margin)
    for j in range(len(out)):
        base = out[j - 1, :2] if j > 0 else previous
        if j == 0 and first_fixed:
            continue
        p = out[j, :2].copy()
        if base is not None:
            base = np.asarray(base, dtype=float)[:2]
            p = _into_step_box_eq10(p, base, headings[j], robot)
        for sign in (1.0, -1.0):
            foot_x = p[0] + sign * float(halves[j, 0])
            if abs(foot_x - edge) >= margin:
                continue
            # The foot just off the band on either side, the nearer one first.
            shifts = sorted((edge - margin - foot_x, edge + margin - foot_x), key=abs)
            for dx in shifts:
                q = p + (dx + np.sign(dx) * 1e-3, 0.0)
                if base is None or _in_step_box_eq10(q, base, headings[j], robot):
                    p = q
                    break
        out[j, :2] = p
    return out


# What the relaxed r_low keeps below the lowest leg length the measured state reaches [m].
LANDING_LEG_MARGIN = 0.01


def landing_leg_length_min(c0, v0, fixed, robot: Robot) -> float | None:
    """Eq. (9)'s r_low on the step the feet stand on (`fixed`, None: not standing):
    robot.leg_length_min, or less when the measured CoM (c0, v0) cannot keep it. A
    CoM falling at v_z < 0 sinks at least v_z² / (2 a_max) before the largest upward
    acceleration a_max (Eq. 8) stops it, so its leg shortens to about
    ||c0 - p|| - v_z² / (2 a_max); the bound is that less LANDING_LEG_MARGIN [m].
    (Under full physics a landing lower or faster than the plan's, on a pair straddling
    the step's edge in step_transition, started at 0.40 m against r_low 0.45 m, and no
    MPC solve was accepted from then on.) The MPC asks for it only in the stance
    right after a planned flight: in every stance it relaxed the walking legs after
    push_recovery_3x's pushes under full physics, and that run then halted and gave
    up where it reaches the target without."""
    if fixed is None:
        return None
    reach = float(np.linalg.norm(np.asarray(c0, dtype=float) - np.asarray(fixed, dtype=float)))
    sink = max(0.0, -float(v0[2])) ** 2 / (2.0 * float(robot.com_acceleration_max))
    return min(float(robot.leg_length_min), reach - sink - LANDING_LEG_MARGIN)


def step_spec_guess(spec, fixed, previous) -> np.ndarray:
    """`spec.guess_footholds` moved by `reachable_step_guess` (the MPC's horizon on a
    step terrain): `fixed` the measured first foothold or None, `previous` the foothold
    before the first step; z on the terrain, the fixed foothold kept as it is [m]."""
    p = reachable_step_guess(
        spec.guess_footholds,
        0.5 * spec.support_lines,
        fixed if fixed is not None else previous,
        spec.headings,
        spec.robot,
        spec.terrain.config,
        fixed is not None,
    )
    p[:, 2] = spec.terrain.height(p[:, 0], p[:, 1])
    if fixed is not None:
        p[0] = fixed
    return p
