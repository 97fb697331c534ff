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

from drake_locomotion.planning.leg_rows import foothold_leg_shift, leg_vector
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


def landing_leg_length_min(c0, v0, fixed, robot: Robot, shift: float = 0.0) -> float | None:
    """Eq. (9)'s r_low on the step the feet stand on (`fixed`, None: not standing):
    robot.leg_length_min, or less when the measured CoM (c0, v0) cannot keep it. A
    CoM falling at v_z < 0 sinks at least v_z² / (2 a_max) before the largest upward
    acceleration a_max (Eq. 8) stops it, so its leg shortens to about
    ||c0 - p|| - v_z² / (2 a_max); the bound is that less LANDING_LEG_MARGIN [m].
    `shift`: d of a pair on two levels, the leg then measured from d below `fixed`
    (`planning.leg_rows`) [m].
    (Under full physics a landing lower or faster than the plan's, on a pair straddling
    the step's edge in step_transition, started at 0.40 m against r_low 0.45 m, and no
    MPC solve was accepted from then on.) The MPC asks for it only in the stance
    right after a planned flight: in every stance it relaxed the walking legs after
    push_recovery_3x's pushes under full physics, and that run then halted and gave
    up where it reaches the target without."""
    if fixed is None:
        return None
    reach = float(np.linalg.norm(leg_vector(c0, fixed, shift)))
    sink = max(0.0, -float(v0[2])) ** 2 / (2.0 * float(robot.com_acceleration_max))
    return min(float(robot.leg_length_min), reach - sink - LANDING_LEG_MARGIN)


def plan_step_footholds(plan, step: int, count: int) -> np.ndarray:
    """The long-term plan's footholds of its steps `step` .. `step` + `count` - 1, the
    last one repeated past the plan's end (count x 3) [m]."""
    footholds = np.asarray(plan.footholds, dtype=float)
    return footholds[np.clip(np.arange(step, step + count), 0, len(footholds) - 1)]


def _pieces(x: float, half_x: float, edge: float) -> tuple[bool, bool]:
    """Whether each foot of a pair at x ± half_x stands above the step's edge."""
    return (x + half_x > edge, x - half_x > edge)


def plan_pieces_guess(footholds, planned, halves, previous, headings, robot, terrain, first_fixed):
    """`footholds` (steps x 3) [m] with each guess whose pair stands on other terrain
    pieces than the long-term plan's foothold of the same step (`planned`, steps x 3)
    moved the least along x that puts both feet on the plan's pieces, `step_edge_margin`
    off the edge, when that stays in Eq. (10)'s step box of the step before (the
    guess's own pieces kept otherwise). Eq. (15)'s pieces follow the guess
    (`constraints.pair_pieces`), and the MPC's warm start keeps its own footholds: a
    pair that straddled the edge in one solve is guessed straddling in the next, and
    no solve can put it on the top, however far the step box reaches (step_transition
    under full physics: the third flight planned 1.55 -> 1.78 m landed at 1.43, its
    hind feet still below the edge). Arguments as in `reachable_step_guess`."""
    out = np.array(footholds, dtype=float)
    edge = float(terrain.step_x)
    band = float(terrain.step_edge_margin) + 1e-3
    for j in range(len(out)):
        if j == 0 and first_fixed:
            continue
        half = float(halves[j, 0])
        want = _pieces(float(planned[j, 0]), half, edge)
        if _pieces(float(out[j, 0]), half, edge) == want:
            continue
        lo, hi = -np.inf, np.inf
        for foot_x, top in zip((out[j, 0] + half, out[j, 0] - half), want):
            if top:
                lo = max(lo, edge + band - foot_x)
            else:
                hi = min(hi, edge - band - foot_x)
        if lo > hi:
            continue
        q = out[j, :2] + (float(np.clip(0.0, lo, hi)), 0.0)
        base = out[j - 1, :2] if j > 0 else previous
        if base is None or _in_step_box_eq10(
            q, np.asarray(base, dtype=float)[:2], headings[j], robot
        ):
            out[j, :2] = q
    return out


def step_spec_guess(spec, fixed, previous, planned=None) -> np.ndarray:
    """`spec.guess_footholds` moved by `reachable_step_guess` (the MPC's horizon on a
    step terrain): `fixed` the measured first foothold or None, `previous` the foothold
    before the first step; z on the terrain, the fixed foothold kept as it is [m].
    `planned`: (the long-term plan, its step the horizon's first step takes), whose
    footholds' terrain pieces the guesses take first where reachable
    (`plan_pieces_guess`, `scenario.Mpc.step_pieces_from_plan`); None: not."""
    guess = spec.guess_footholds
    # The step box's and the terrain's arguments both moves take.
    reach = (
        0.5 * spec.support_lines,
        fixed if fixed is not None else previous,
        spec.headings,
        spec.robot,
        spec.terrain.config,
        fixed is not None,
    )
    if planned is not None:
        guess = plan_pieces_guess(guess, plan_step_footholds(*planned, len(guess)), *reach)
    p = reachable_step_guess(guess, *reach)
    p[:, 2] = spec.terrain.height(p[:, 0], p[:, 1])
    if fixed is not None:
        p[0] = fixed
    return p


# What the relaxed r_upp keeps above the leg length the take-off from the measured state
# reaches [m], and the most it relaxes robot.leg_length_max by [m].
TAKEOFF_LEG_MARGIN = 0.01
TAKEOFF_LEG_EXTRA = 0.05
# The take-off stance's samples (the last ones before its flight) where r_upp is relaxed.
TAKEOFF_LEG_SAMPLES = 2


def takeoff_leg_length_max(
    c0, v0, fixed, robot: Robot, steps, dt, takeoff_vz, shift: float = 0.0
) -> float | None:
    """Eq. (9)'s r_upp in the last TAKEOFF_LEG_SAMPLES samples of a stance a flight
    follows (`steps[0]` = (stance samples left, aerial samples, ...), `fixed` the
    foothold, None: not standing): robot.leg_length_max, or more when the measured CoM
    (c0, v0) reaches farther from the foothold by the take-off. A stance that must
    reach the plan's vertical take-off velocity `takeoff_vz` [m/s] in the τ = n dt it has
    left, at the MPC's constant acceleration per sample, rises 0.5 (v_z + v_to) τ while
    moving v_xy τ; the bound is that leg length plus TAKEOFF_LEG_MARGIN, at most
    TAKEOFF_LEG_EXTRA above robot.leg_length_max. (Under full physics in
    step_transition the take-off stance came to its last sample at v_z = 1.23 m/s
    against the plan's 1.62 at take-off, whose CoM the plan puts at r_upp: reaching it
    took the leg to 0.603 m against 0.60, the MPC's real-time iterations and its
    converged solve failed from then on, through the flight and the landing; relaxed to
    0.65 m the converged solve plans the take-off at (0.47, 0.07, 1.59) m/s.)
    `shift`: as in `landing_leg_length_min`."""
    n_left, n_aerial = int(steps[0][0]), int(steps[0][1])
    if fixed is None or n_aerial == 0 or not 0 < n_left <= TAKEOFF_LEG_SAMPLES:
        return None
    tau = n_left * dt
    v0 = np.asarray(v0, dtype=float)
    rise = 0.5 * (max(float(v0[2]), 0.0) + float(takeoff_vz)) * tau
    c = np.asarray(c0, dtype=float) + (v0[0] * tau, v0[1] * tau, rise)
    reach = float(np.linalg.norm(leg_vector(c, fixed, shift))) + TAKEOFF_LEG_MARGIN
    r_upp = float(robot.leg_length_max)
    return float(np.clip(reach, r_upp, r_upp + TAKEOFF_LEG_EXTRA))


def plan_takeoff_vz(plan, step: int) -> float:
    """The long-term plan's vertical CoM velocity at the take-off that ends its step
    `step` (the first aerial knot after it), 0 when no flight follows it [m/s]."""
    sos = plan.step_of_sample
    idx = np.flatnonzero(sos == min(step, len(plan.footholds) - 1))
    k = int(idx[-1]) + 1 if idx.size else len(sos)
    return float(plan.com_velocity[k, 2]) if k < len(sos) and sos[k] < 0 else 0.0


def first_stance_leg_length_min(
    c0,
    v0,
    fixed,
    guess,
    robot: Robot,
    steps,
    dt,
    after_flight: bool,
    terrain,
    heading,
    halves=None,
) -> float | None:
    """`landing_leg_length_min` for the horizon's first stance when it is a landing:
    in the stance right after a planned flight (`after_flight`) on the foothold the
    feet stand on (`fixed`) or, before they touch (the stance's first sample), on the
    guessed one (`guess[0]`); in a flight (`steps[0]` has no stance samples left) on
    the guess of the landing step (`guess[1]`), from the CoM state the flight brings
    at touchdown (ballistic over its samples left). A guessed foothold's height is the
    mean ground under its pair's feet (Eq. 15's pair rule, at ± robot.hip_half_length
    along `heading`). None otherwise. (Under full physics in step_transition the
    landing's first sample, its foothold not yet measured, kept r_low = 0.45 m with the
    CoM 0.49 m above the straddling foothold falling at 1.47 m/s: every solve failed
    from the flight's last sample to the fall; relaxed, it solves.) `halves`: the
    steps' half support lines (x, y) [m], for the leg of a pair on two levels
    (`planning.leg_rows`; None: measured from the foothold)."""
    state = _landing_state(c0, v0, fixed, guess, robot, steps, dt, after_flight, terrain, heading)
    return _leg_length_min_at(state, robot, terrain, halves)


def _leg_length_min_at(state, robot: Robot, terrain, halves) -> float | None:
    """`first_stance_leg_length_min` at the landing `state` of `_landing_state`."""
    if state is None:
        return None
    c, v, p, j = state
    return landing_leg_length_min(c, v, p, robot, _shift(terrain, p, halves, j, robot))


def first_stance_height_min(
    c0, v0, fixed, guess, robot: Robot, steps, dt, after_flight: bool, terrain, heading
) -> float | None:
    """Eq. (8)'s lower CoM height above the foothold, c_z - p_z >= h_min, on the
    horizon's first stance when it is a landing (the state `first_stance_leg_length_min`
    reads): robot.com_height_min, or less when the measured CoM cannot keep it. Falling
    at v_z < 0 it sinks at least v_z² / (2 a_max) before Eq. (8)'s largest upward c̈
    stops it; the bound is c_z - p_z less that sink and LANDING_LEG_MARGIN. None
    otherwise. (Under full physics in step_transition the first landing, on the pair
    straddling the edge, came 0.444 m above its foothold falling at 1.33 m/s: its
    least height 0.385 m is below h_min = 0.40 with r_low already relaxed, and every MPC
    period failed from that touchdown to the fall; benchmarks/landing_sink_probe.py.)"""
    state = _landing_state(c0, v0, fixed, guess, robot, steps, dt, after_flight, terrain, heading)
    return _height_min_at(state, robot)


def _height_min_at(state, robot: Robot) -> float | None:
    """`first_stance_height_min` at the landing `state` of `_landing_state`."""
    if state is None:
        return None
    c, v, p, _j = state
    sink = max(0.0, -float(v[2])) ** 2 / (2.0 * float(robot.com_acceleration_max))
    height = float(c[2]) - float(p[2]) - sink - LANDING_LEG_MARGIN
    return min(float(robot.com_height_min), height)


def _landing_state(c0, v0, fixed, guess, robot, steps, dt, after_flight, terrain, heading):
    """(CoM position, velocity, foothold, step index) of the landing that
    `first_stance_leg_length_min` bounds, or None when the first stance is none."""
    c0, v0 = np.asarray(c0, dtype=float), np.asarray(v0, dtype=float)
    n_stance, n_aerial = int(steps[0][0]), int(steps[0][1])
    if n_stance == 0 and n_aerial > 0 and len(guess) > 1:
        t = n_aerial * dt
        gravity = np.array([0.0, 0.0, -9.81])
        c0, v0 = c0 + v0 * t + 0.5 * gravity * t * t, v0 + gravity * t
        p, j = np.asarray(guess[1], dtype=float).copy(), 1
    elif after_flight:
        if fixed is not None:
            return c0, v0, np.asarray(fixed, dtype=float), 0
        p, j = np.asarray(guess[0], dtype=float).copy(), 0
    else:
        return None
    e = robot.hip_half_length * np.array([np.cos(heading), np.sin(heading)])
    p[2] = 0.5 * float(terrain.height(p[0] + e[0], p[1] + e[1]))
    p[2] += 0.5 * float(terrain.height(p[0] - e[0], p[1] - e[1]))
    return c0, v0, p, j


def _shift(terrain, p, halves, j: int, robot: Robot) -> float:
    """d of `planning.leg_rows` for step j's pair at p (0 without `halves`) [m]."""
    if halves is None:
        return 0.0
    return foothold_leg_shift(terrain, p, halves[j], robot.hip_half_length)


def landing_leg_length_max(
    c0, v0, fixed, guess, robot: Robot, steps, dt, after_flight, terrain, heading, halves
) -> float | None:
    """Eq. (9)'s r_upp for the horizon's first stance when it is a landing (the
    landing of `first_stance_leg_length_min`): robot.leg_length_max, or, when the
    CoM at touchdown is farther than that from the foothold (measured for a pair on
    two levels from d below it, `planning.leg_rows`), that leg length plus
    TAKEOFF_LEG_MARGIN, at most TAKEOFF_LEG_EXTRA above it; None when it is within
    robot.leg_length_max (the bound unchanged) or the first stance is no landing."""
    state = _landing_state(c0, v0, fixed, guess, robot, steps, dt, after_flight, terrain, heading)
    return _leg_length_max_at(state, robot, terrain, halves)


def _leg_length_max_at(state, robot: Robot, terrain, halves) -> float | None:
    """`landing_leg_length_max` at the landing `state` of `_landing_state`."""
    if state is None:
        return None
    c, _v, p, j = state
    reach = float(np.linalg.norm(leg_vector(c, p, _shift(terrain, p, halves, j, robot))))
    r_upp = float(robot.leg_length_max)
    if reach <= r_upp:
        return None
    return min(reach + TAKEOFF_LEG_MARGIN, r_upp + TAKEOFF_LEG_EXTRA)


def measured_leg_bounds(spec, mpc, state, steps, fixed, guess) -> None:
    """Sets `spec`'s Eq. (9) bounds on the horizon's first stance from the measured
    state (the MPC's `_spec`: `mpc` the Mpc, `state` its MpcState, `steps` the
    horizon's steps, `fixed` the fixed foothold or None, `guess` the guessed
    footholds): r_low by `first_stance_leg_length_min` (a landing), r_upp by
    `takeoff_leg_length_max` (a take-off) or `landing_leg_length_max` (a landing
    farther than it from its foothold); None where neither applies, and then the
    robot's bounds hold (walking horizons are unchanged). A pair on two levels has
    its legs measured as its rows do (`planning.leg_rows`)."""
    after_flight = state.plan_step > 0 and mpc._step_layout(state.plan_step - 1)[1] > 0
    c0, v0, robot, terrain = spec.initial_position, spec.initial_velocity, spec.robot, mpc.terrain
    # The landing's state, found once for the three bounds that read it (the same
    # numbers as each bound's own `_landing_state`); None: the first stance is no landing.
    landing = _landing_state(
        c0, v0, fixed, guess, robot, steps, mpc.dt, after_flight, terrain, spec.headings[0]
    )
    n_left, n_aerial = int(steps[0][0]), int(steps[0][1])
    # A take-off stance (else `takeoff_leg_length_max` is None whatever its arguments,
    # and its leg shift and the plan's take-off velocity go unread).
    taking_off = fixed is not None and n_aerial > 0 and 0 < n_left <= TAKEOFF_LEG_SAMPLES
    # The half support lines only where a bound reads them (a landing or a take-off).
    halves = None
    if landing is not None or taking_off:
        halves = 0.5 * np.asarray(spec.support_lines, dtype=float)[:, :2]
    spec.first_step_leg_length_min = _leg_length_min_at(landing, robot, terrain, halves)
    if mpc.scenario.mpc.landing_height_min:
        spec.first_step_height_min = _height_min_at(landing, robot)
    takeoff = None
    if taking_off:
        shift = _shift(terrain, fixed, halves, 0, robot)
        vz = plan_takeoff_vz(mpc.plan, state.plan_step)
        takeoff = takeoff_leg_length_max(c0, v0, fixed, robot, steps, mpc.dt, vz, shift)
    landed = _leg_length_max_at(landing, robot, terrain, halves)
    uppers = [r for r in (takeoff, landed) if r is not None]
    spec.first_step_leg_length_max = max(uppers) if uppers else None
