"""The quadruped's feet along a point-mass plan: where each foot stands and how it swings
between its footholds (the targets of the whole-body IK and of the standing posture).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from drake_locomotion.planning.plan import Plan
from drake_locomotion.point_mass import rotate_xy
from drake_locomotion.quadruped import (
    LEG_NAMES,
    FootTrajectories,
    hip_xy,
    step_layout,
    swing_point,
)
from drake_locomotion.scenario import Robot

# A swinging foot stays within this fraction of `Robot.leg_length_max` of its hip (the
# legs tuck in flight, when the CoM rises above the reach of a foot on its way between
# footholds) [-]; 0.9 x 0.60 m on the built-in model, 0.9 of its 0.30 + 0.30 m legs.
SWING_REACH_RATIO = 0.9


def _tuck(
    foot: np.ndarray, torso_position: np.ndarray, yaw: float, hip: np.ndarray, reach: float
) -> np.ndarray:
    """Pulls a swing-foot target toward its hip until it is within `reach` [m]."""
    p_hip = np.asarray(torso_position, dtype=float).copy()
    p_hip[:2] += rotate_xy(yaw, hip)
    d = foot - p_hip
    dist = float(np.linalg.norm(d))
    if dist <= reach:
        return foot
    return p_hip + d * (reach / dist)


def feet_from_plan(
    plan: Plan,
    robot: Robot,
    swing_height: float,
    terrain_height_fn: Callable,
) -> FootTrajectories:
    """The four feet and the torso at each knot of `plan`.

    Step j's pair stands at p^f_j ± R_z(ψ_j) d (see `quadruped.step_layout`), each foot at the
    terrain height f_terr(x, y) of its own position. Before the first step all four feet
    stand under their hips around `plan.initial_foothold` (heading ψ_0); after the last
    step the feet not in the last stance land under their hips around the final CoM
    (heading of the last step). A foot out of stance (including every foot in an aerial
    interval) swings on `swing_point` from where it last stood to where it stands next,
    lifted `swing_height` [m]. The torso is at the CoM with the yaw of the current step.

    A foot in stance from knot 0 stands at its step-0 place from knot 0 on, and a foot in
    two consecutive steps (the shared foot at a trot-pace transition) moves to its new
    place at the transition knot: the plan leaves it no time to swing.
    """
    n = plan.num_samples
    times = np.asarray(plan.times, dtype=float)
    step_of_sample = np.asarray(plan.step_of_sample, dtype=int)
    num_steps = len(plan.footholds)
    if num_steps == 0:
        raise ValueError("the plan has no steps")

    def terrain_z(xy) -> float:
        return float(terrain_height_fn(xy[0], xy[1]))

    def on_ground(xy) -> np.ndarray:
        return np.array([xy[0], xy[1], terrain_z(xy)])

    # Step of each knot, for the torso yaw: the supporting step, or during an aerial
    # interval the step before it (step 0 before any stance); the last step at knot N.
    current = np.maximum.accumulate(step_of_sample)
    current = np.maximum(current, 0)
    current = np.append(current, current[-1] if n else 0)

    # Stance windows per leg: (first knot, last knot, contact point); the leg supports
    # on intervals first..last-1 and stands still at knots first..last.
    windows: list[list[tuple[int, int, np.ndarray]]] = [[] for _ in LEG_NAMES]
    for j in range(num_steps):
        samples = np.flatnonzero(step_of_sample == j)
        if len(samples) == 0:
            continue
        layout = step_layout(plan.supports[j], j % 2, robot)
        front_xy, hind_xy = layout.feet_xy(plan.footholds[j], float(plan.headings[j]))
        first, last = int(samples[0]), int(samples[-1]) + 1
        windows[layout.front].append((first, last, on_ground(front_xy)))
        windows[layout.hind].append((first, last, on_ground(hind_xy)))

    hips = hip_xy(robot)
    reach = SWING_REACH_RATIO * robot.leg_length_max
    psi_0 = float(plan.headings[0])
    psi_end = float(plan.headings[current[-1]])
    p_init = np.asarray(plan.initial_foothold, dtype=float)[:2]
    c_end = np.asarray(plan.com_position[-1], dtype=float)[:2]

    yaw = np.asarray(plan.headings, dtype=float)[current]
    feet = np.zeros((n + 1, 4, 3))
    in_stance = np.zeros((n + 1, 4), dtype=bool)
    for i in range(4):
        seq = list(windows[i])
        if not seq or seq[0][0] > 0:
            seq.insert(0, (0, 0, on_ground(p_init + rotate_xy(psi_0, hips[i]))))
        if seq[-1][1] < n:
            seq.append((n, n, on_ground(c_end + rotate_xy(psi_end, hips[i]))))
        for first, last, p in seq:
            feet[first : last + 1, i] = p
            in_stance[first:last, i] = True
        for (_, a, p_a), (b, _, p_b) in zip(seq[:-1], seq[1:], strict=True):
            for k in range(a + 1, b):
                s = (times[k] - times[a]) / (times[b] - times[a])
                foot = swing_point(p_a, p_b, s, swing_height, terrain_height_fn)
                feet[k, i] = _tuck(foot, plan.com_position[k], yaw[k], hips[i], reach)
    in_stance[n] = True

    return FootTrajectories(
        times=times.copy(),
        feet=feet,
        torso_position=np.asarray(plan.com_position, dtype=float).copy(),
        torso_yaw=yaw,
        in_stance=in_stance,
    )
