"""The take-off rows (`planner.takeoff_rows`, opt-in, beyond the paper): keep each
take-off of the long-term plan within what the stance legs can give.

Eq. (9) bounds ||c - p^f|| from the pair's foothold, the midpoint of its two feet. Under
full physics the controller takes a stance off as soon as one stance leg's hip-to-foot
distance reaches `takeoff_reach` of the leg (a foot about to leave alone), and on a
pair straddling a step's edge that is the lower (hind) leg, 8-9 cm of CoM height before
the plan's take-off at Eq. (9)'s r_upp: step_transition's and step_emergent's straddling
take-offs leave early, low and slow, and the flight falls short of the top
(docs/notes/full_physics.md, round 17). Two rows, per stance that ends in a flight (with
`straddle_only`, only those whose pair stands on two levels):

1. Eq. (9) at the take-off knot k_to for each stance leg from its own hip
   (`add_takeoff_reach_eq9`). With the torso pitched θ nose-up toward the rise Δz of
   the support line (front foot over hind foot), θ = min(atan(|Δz| / 2L),
   `torso_pitch_deg`) signed as Δz (L the hips' half length), the hip of the leg on
   side s (+1 front, -1 hind) sits at c + s (r_xy / 2 - R_ψ L (1 - cos θ) e_x + L sin θ
   e_z) and its foot at p^f + s (r_xy / 2 + Δz / 2 e_z), so

       ||c_{k_to} - p^f_j + w_s||² <= ρ²,
       w_s = s (-R_ψ L (1 - cos θ) e_x + (L sin θ - Δz / 2) e_z),

   ρ = `reach`, the controller's `takeoff_reach` of the leg to the foot's ground point.
   Δz is a constant of the program on the flat and affine pieces the feet are assigned
   to (Eq. 15), so w_s is too: one quadratic row per leg, of Eq. (9)'s form.
2. The take-off energy row: from the stance's lowest CoM, v_z,to² <= v_z,low² + 2 a_leg
   (c_z,to - c_z,low), with a_leg the upward acceleration the legs can give at the
   push (`acceleration`). With c̈ constant over each sample, v_{k+1}² - v_k² = 2 c̈_z,k
   (c_{k+1} - c_k) exactly, so the bound holds from whichever knot is lowest when c̈_z,k
   <= a_leg on the stance's samples: the row is written in that per-sample form
   (`add_takeoff_energy`, linear; the braking after a landing draws on the same legs).
   Eq. (8)'s |c̈| <= a_max already bounds every stance sample, so with a_leg >= a_max
   (the defaults: 29 against 15 m/s²) the energy row does not bind and row 1 does the
   work: with the take-off within reach, the energy the stroke gives is the plan's own.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.solvers import MathematicalProgram

from drake_locomotion.gait import aerial_spans
from drake_locomotion.planning.constraints import support_line_rises, supporting_feet

# The room above the predicted legs' distance a relaxed row 1 keeps [m]
# (`measured_takeoff_rows`; step_guess.TAKEOFF_LEG_MARGIN's for Eq. 9).
TAKEOFF_REACH_MARGIN = 0.01


@dataclass(frozen=True)
class TakeoffStance:
    """A stance that ends in a flight, with what its rows need."""

    # Step index j [-], take-off knot k_to [-] and the stance's samples [first, end).
    step: int
    knot: int
    first_sample: int
    end_sample: int
    # Rise Δz of the support line (front foot over hind foot) [m] and the torso pitch θ
    # nose-up the hips are placed with [rad].
    rise: float
    pitch: float


def straddle_pitch(rise: float, hip_half_length: float, largest: float) -> float:
    """θ of the module docstring: atan(|Δz| / 2L) at most `largest` [rad], signed as Δz
    (nose-up toward a rise ahead)."""
    if rise == 0.0 or hip_half_length <= 0.0:
        return 0.0
    theta = min(float(np.arctan2(abs(rise), 2.0 * hip_half_length)), float(largest))
    return float(np.copysign(theta, rise))


def _on_rows(spec, rise: float, rows=None) -> bool:
    """Whether a take-off stance whose support line rises `rise` gets the rows."""
    if not (spec.takeoff_rows if rows is None else rows).straddle_only:
        return True
    return spec.terrain.kind == "step" and abs(rise) > 1e-9


def takeoff_stances(spec, rows=None) -> list[TakeoffStance]:
    """Every stance of `spec`'s schedule with an aerial phase after it (free timing: one
    that may fly) that gets the rows (`rows`, by default `spec.takeoff_rows`), with its
    rise from the guessed footholds (the pieces Eq. 15 assigns from them); empty
    without rows."""
    rows = spec.takeoff_rows if rows is None else rows
    if rows is None or spec.guess_footholds is None:
        return []
    rises = support_line_rises(spec, spec.guess_footholds)
    largest = np.radians(rows.torso_pitch_deg)
    L = spec.robot.hip_half_length
    out = []
    for step in spec.schedule.steps:
        if step.aerial_end <= step.stance_end or step.stance_end <= step.stance_begin:
            continue
        rise = float(rises[step.index])
        if not _on_rows(spec, rise, rows):
            continue
        out.append(
            TakeoffStance(
                step.index,
                step.stance_end,
                step.stance_begin,
                step.stance_end,
                rise,
                straddle_pitch(rise, L, largest),
            )
        )
    return out


def hip_offsets_eq9(rise: float, pitch: float, heading: float, hip_half_length: float):
    """(w₊, w₋) of the module docstring: hip-to-foot minus c - p^f for the front and the
    hind leg of a pair whose line rises `rise`, torso pitched `pitch` nose-up, at
    `heading`, shape (2, 3) [m]."""
    L = float(hip_half_length)
    u = np.array(
        [
            -L * (1.0 - np.cos(pitch)) * np.cos(heading),
            -L * (1.0 - np.cos(pitch)) * np.sin(heading),
            L * np.sin(pitch) - 0.5 * rise,
        ]
    )
    return np.stack([u, -u])


def add_takeoff_reach_eq9(prog: MathematicalProgram, x, spec):
    """Row 1 of the module docstring: ||c_{k_to} - p^f_j + w_s||² <= ρ² for both legs of
    every take-off stance (quadratic rows over (c_{k_to}, p^f_j))."""
    out = []
    stances = takeoff_stances(spec)
    if not stances:
        return out
    rho2 = float(spec.takeoff_rows.reach) ** 2
    Q = np.zeros((6, 6))
    Q[:3, :3] = Q[3:, 3:] = 2 * np.eye(3)
    Q[:3, 3:] = Q[3:, :3] = -2 * np.eye(3)
    for s in stances:
        heading = float(spec.headings[s.step])
        z = np.concatenate([x.c[s.knot], x.p[s.step]])
        for w in hip_offsets_eq9(s.rise, s.pitch, heading, spec.robot.hip_half_length):
            b = np.concatenate([2.0 * w, -2.0 * w])
            out.append(prog.AddQuadraticConstraint(Q, b, -np.inf, rho2 - float(w @ w), z))
    return out


def measured_takeoff_rows(spec, rows, time_left: float = 0.0, takeoff_vz: float = 0.0):
    """The rows of `spec`, an MPC horizon from the measured state (`rows.in_mpc`): `rows`
    with row 1's ρ relaxed when the horizon's first step is a take-off stance in
    progress whose legs would be past it at the take-off, as `measured_leg_bounds`
    relaxes Eq. (9)'s r_upp (`takeoff_leg_length_max`): from the measured (c_0, v_0)
    the CoM reaching the plan's take-off v_z,to in the `time_left` τ rises 0.5 (v_z,0⁺ +
    v_z,to) τ while moving v_xy τ to ĉ, and ρ' = max_s ||ĉ - p^f_0 + w_s|| +
    TAKEOFF_REACH_MARGIN (row 1's model, the horizon's foothold), when above ρ: else
    the take-off knot has no point within ρ and the program no solution. The relaxed ρ'
    holds for every take-off stance of that horizon (one value per program)."""
    spec.takeoff_rows = rows
    stances = takeoff_stances(spec)
    if not stances or stances[0].step != 0 or stances[0].first_sample != 0:
        return rows
    s = stances[0]
    v0 = np.asarray(spec.initial_velocity, dtype=float)
    rise = 0.5 * (max(float(v0[2]), 0.0) + float(takeoff_vz)) * time_left
    c = np.asarray(spec.initial_position, dtype=float) + (
        v0[0] * time_left,
        v0[1] * time_left,
        rise,
    )
    p = np.asarray(spec.guess_footholds[0], dtype=float)
    ws = hip_offsets_eq9(s.rise, s.pitch, float(spec.headings[0]), spec.robot.hip_half_length)
    reach = max(float(np.linalg.norm(c - p + w)) for w in ws) + TAKEOFF_REACH_MARGIN
    if reach <= rows.reach:
        return rows
    return dataclasses.replace(rows, reach=round(reach, 3))


def add_takeoff_energy(prog: MathematicalProgram, x, spec):
    """Row 2 of the module docstring in its per-sample form: c̈_z,k <= a_leg on every
    sample of every take-off stance (one bounding box)."""
    stances = takeoff_stances(spec)
    if not stances:
        return []
    ks = [k for s in stances for k in range(s.first_sample, s.end_sample)]
    a = float(spec.takeoff_rows.acceleration)
    return [prog.AddBoundingBoxConstraint(-np.inf, a, x.a[ks, 2])]


def takeoff_upper_eq8(spec):
    """Eq. (8) per phase (`ProblemSpec.takeoff_eq8`, the rows' acceleration_eq8):

        c̈_z,k <= a_leg on every sample k of a take-off stance, a_max elsewhere,

    as an (N,) array of c̈_z's upper bound, NaN where a_max holds (for
    `constraints.acceleration_bounds_eq8`), or None without it. The legs give
    26-28 m/s² upward at the straddle's push against Eq. (8)'s 15 (full_physics.md,
    round 19): with a_max there, a take-off within the legs' reach (row 1) has a
    stroke too short for a flight onto the step's top, and the energy row (row 2,
    the same bound) never binds."""
    rows = spec.takeoff_eq8
    if rows is None:
        return None
    stances = takeoff_stances(spec, rows)
    if not stances:
        return None
    out = np.full(spec.schedule.num_samples, np.nan)
    for s in stances:
        out[s.first_sample : s.end_sample] = float(rows.acceleration)
    return out


@dataclass(frozen=True)
class PlanTakeoff:
    """A take-off of a solved plan, read from its own arrays."""

    step: int
    knot: int
    # The stance's knots (its samples' start knots and the take-off knot) [-].
    knots: tuple
    rise: float
    pitch: float
    # Hip-to-foot distance of the front and the hind leg at the take-off knot [m].
    legs: tuple
    # v_z at take-off, and the stance's lowest CoM height and v_z there [m/s, m].
    v_takeoff: float
    c_low: float
    v_low: float
    c_takeoff: float


def plan_takeoffs(plan, spec, every: bool = False) -> list[PlanTakeoff]:
    """Every take-off of `plan` that gets the rows (`every`: every take-off), with its
    legs as row 1 measures them (the rise from the plan's own feet on the terrain)."""
    rows = spec.takeoff_rows
    largest = np.radians(rows.torso_pitch_deg if rows is not None else 0.0)
    sos = np.asarray(plan.step_of_sample, dtype=int)
    c, v = plan.com_position, plan.com_velocity
    feet = supporting_feet(plan.footholds, plan.support_lines)
    z = spec.terrain.height(feet[..., 0], feet[..., 1])
    out = []
    for a, _b in aerial_spans(sos):
        if a == 0:
            continue
        j = int(sos[a - 1])
        rise = float(z[j, 0] - z[j, 1])
        if not every and (rows is None or not _on_rows(spec, rise)):
            continue
        pitch = straddle_pitch(rise, spec.robot.hip_half_length, largest)
        ws = hip_offsets_eq9(rise, pitch, float(plan.headings[j]), spec.robot.hip_half_length)
        legs = tuple(float(np.linalg.norm(c[a] - plan.footholds[j] + w)) for w in ws)
        knots = tuple(int(k) for k in np.flatnonzero(sos == j)) + (a,)
        low = min(knots, key=lambda k: c[k, 2])
        out.append(
            PlanTakeoff(
                j,
                a,
                knots,
                rise,
                pitch,
                legs,
                float(v[a, 2]),
                float(c[low, 2]),
                float(v[low, 2]),
                float(c[a, 2]),
            )
        )
    return out


def takeoff_energy_margin(t: PlanTakeoff, acceleration: float) -> float:
    """v_z,low² + 2 a_leg (c_z,to - c_z,low) - v_z,to² of a plan's take-off [m²/s²]:
    negative when the take-off asks more than the stroke from its lowest CoM gives."""
    return t.v_low**2 + 2.0 * acceleration * (t.c_takeoff - t.c_low) - t.v_takeoff**2


def takeoff_violations(plan, spec) -> dict[str, float]:
    """The two rows' largest violations on `plan` (check.check_plan's families):
    "takeoff_reach_eq9" [m] over row 1's legs, "takeoff_energy" [m/s²] the largest
    c̈_z beyond a_leg on the take-off stances' samples."""
    rows = spec.takeoff_rows
    takeoffs = plan_takeoffs(plan, spec)
    reach = [max(leg - rows.reach, 0.0) for t in takeoffs for leg in t.legs]
    a = np.asarray(plan.com_acceleration, dtype=float)
    over = [max(a[k, 2] - rows.acceleration, 0.0) for t in takeoffs for k in t.knots[:-1]]
    return {
        "takeoff_reach_eq9": float(max(reach, default=0.0)),
        "takeoff_energy": float(max(over, default=0.0)),
    }
