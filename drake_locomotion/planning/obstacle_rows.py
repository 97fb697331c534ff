"""The obstacle rows of the program (Eq. 16-17): the CoM point and the footholds out of
each cylinder grown by its security radius, and (beyond the paper) the body envelope's
sample points (`torso.py`). Each row is the nonconvex quadratic inequality
||z - P||² >= R² in the cylinder's cross-section plane, added to a MathematicalProgram
over the lifted variables of `formulation.Variables` like the rows of `constraints`.
"""

from __future__ import annotations

import numpy as np
from pydrake.solvers import MathematicalProgram

from drake_locomotion.obstacles import clearance_radius
from drake_locomotion.torso import sample_offsets, torso_radius, tube_margins


def add_obstacles_eq16_17(prog: MathematicalProgram, x, spec):
    """Eq. (16) at every knot: (r_obs + r_sec)² <= (c_x - P_x)² + (c_y - P_y)² for a
    vertical cylinder, (c_x - P_x)² + (c_z - P_z)² for a horizontal one; Eq. (17) for
    every foothold and vertical cylinder, and (beyond the paper, which keeps only the
    point-mass foothold out) for each of the two feet of the supporting pair, at
    p^f ± r_trot / 2: the same quadratic row about the shifted center P ∓ r_trot / 2.
    Nonconvex quadratic inequalities."""
    out = []
    Q = 2 * np.eye(2)
    lines = spec.support_lines
    for ob in spec.obstacles:
        R2 = clearance_radius(ob) ** 2
        P = np.asarray(ob.center, dtype=float)
        axes = [0, 1] if ob.kind == "vertical" else [0, 2]
        for k in range(1, x.num_samples + 1):
            out.append(_outside_circle(prog, Q, P, R2, x.c[k, axes]))
        if ob.kind != "vertical":
            continue
        for j in range(x.num_steps):
            out.append(_outside_circle(prog, Q, P, R2, x.p[j, :2]))
            half = 0.5 * lines[j, :2]
            if np.linalg.norm(half) > 0:
                for sign in (1.0, -1.0):
                    out.append(_outside_circle(prog, Q, P - sign * half, R2, x.p[j, :2]))
    return out


def knot_headings(spec) -> np.ndarray:
    """The heading at each knot k = 1..N: that of the step (or, in flight, the last
    step) of the interval ending there [rad]."""
    return np.asarray(spec.headings, dtype=float)[spec.schedule.last_step_of_sample]


def add_torso_clearance_eq16(prog: MathematicalProgram, x, spec):
    """Eq. (16) for the torso box (beyond the paper; `torso.py`), when
    `spec.torso` is set: at every knot k = 1..N and for every cylinder, each sample
    point c_k + d_i of the box's cross-section stays out of the enlarged radius R',

        ||c_k,plane - (P - d_i)||² >= R'²,

    the CoM row's own quadratic about the shifted centre P - d_i (d_i constant per
    knot: the heading is fixed per step). With the MPC's tube (`torso.tube_margins`),
    the knot at prediction time t keeps the box e(t) farther: R' is that of the
    radius R + e(t)."""
    if spec.torso is None:
        return []
    out = []
    Q = 2 * np.eye(2)
    headings = knot_headings(spec)
    for ob in spec.obstacles:
        P = np.asarray(ob.center, dtype=float)
        axes = [0, 1] if ob.kind == "vertical" else [0, 2]
        R0 = torso_radius(spec.torso, ob)
        tube = tube_margins(spec.torso, ob, spec.schedule.times[1 : x.num_samples + 1])
        cache = {}
        for k in range(1, x.num_samples + 1):
            psi = float(headings[k - 1])
            if psi not in cache:
                cache[psi] = sample_offsets(spec.torso, ob, psi)
            offsets, R = cache[psi]
            # R'² = R0² + (s/2)²: the sagitta's part kept, the radius R0 grown by e.
            R2 = R * R + ((R0 + tube[k - 1]) ** 2 - R0 * R0 if tube[k - 1] > 0 else 0.0)
            for d in offsets:
                out.append(_outside_circle(prog, Q, P - d, R2, x.c[k, axes]))
    return out


def _outside_circle(prog, Q, center, R2, z):
    """||z - center||² >= R², as ½ zᵀQz + bᵀz >= R² - ||center||²."""
    return prog.AddQuadraticConstraint(Q, -2 * center, R2 - center @ center, np.inf, z)
