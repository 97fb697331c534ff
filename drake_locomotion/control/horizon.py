"""The contact schedule of a horizon as the whole-body controller reads it: which feet
stand at each sample and where, where each swing foot lands next, and the CoM reference
between the MPC's solves (pure numpy)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from drake_locomotion.planning.plan import Plan
from drake_locomotion.point_mass import rotate_xy
from drake_locomotion.quadruped import hip_xy, step_layout
from drake_locomotion.scenario import Robot


@dataclass
class HorizonSchedule:
    """Per-sample data of a horizon (an MPC solution's, or a plan played back) that the
    controller reads at every update, computed once per new horizon."""

    t0: float
    dt: float
    # Sample count [-].
    n: int
    # Feet in stance per sample, (n, 4).
    stance: np.ndarray
    # Heading per sample [rad].
    heading: np.ndarray
    # Per sample and foot: the first sample >= k where the foot stands (-1: none), (n, 4).
    next_stance: np.ndarray
    # Contact point of each foot at each stance sample, (n, 4, 3) [m].
    foot: np.ndarray
    # Where a foot with no stance left in the horizon goes: under its hip around the
    # final c, (4, 3) [m], at time t_end [s].
    final_foot: np.ndarray
    t_end: float
    # The horizon's knots: CoM position, velocity (n+1, 3), acceleration (n, 3).
    com_position: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray

    def sample(self, k: int, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """c, ċ, c̈ at time t in interval k (`Plan.sample` without its checks)."""
        tau = t - self.t0 - k * self.dt
        a = self.com_acceleration[k]
        v = self.com_velocity[k]
        return self.com_position[k] + v * tau + (0.5 * tau * tau) * a, v + a * tau, a


def horizon_schedule(
    plan: Plan, first: int, robot: Robot, terrain_height: Callable
) -> HorizonSchedule:
    """The HorizonSchedule of `plan`, whose step j is step `first + j` of the run (pair
    parity (first + j) % 2, `quadruped.step_layout`); feet on the terrain
    `terrain_height(x, y)` [m]. A foot with no stance left goes under its hip around the
    plan's final CoM."""
    hips = hip_xy(robot)
    n = plan.num_samples
    sos = np.asarray(plan.step_of_sample, dtype=int)
    stance = np.zeros((n, 4), dtype=bool)
    foot = np.full((n, 4, 3), np.nan)
    heading = np.zeros(n)
    last_step = 0
    # Per step: its heading and its feet (leg, contact point), the same at each of its
    # samples.
    steps: dict[int, tuple] = {}
    for k, j in enumerate(sos.tolist()):
        if j < 0:
            heading[k] = plan.headings[last_step]
            continue
        last_step = j
        step = steps.get(j)
        if step is None:
            psi = float(plan.headings[j])
            layout = step_layout(plan.supports[j], (first + j) % 2, robot)
            xys = layout.feet_xy(plan.footholds[j], psi)
            step = steps[j] = (
                psi,
                [
                    (leg, (xy[0], xy[1], float(terrain_height(xy[0], xy[1]))))
                    for leg, xy in zip((layout.front, layout.hind), xys)
                ],
            )
        heading[k] = step[0]
        for leg, point in step[1]:
            foot[k, leg] = point
            stance[k, leg] = True
    # The first stance sample >= k per foot, from the end.
    rows = stance.tolist()
    nxt = [-1, -1, -1, -1]
    next_rows = [None] * n
    for k in range(n - 1, -1, -1):
        nxt = [k if st else later for st, later in zip(rows[k], nxt)]
        next_rows[k] = nxt
    next_stance = np.array(next_rows, dtype=int).reshape(n, 4)
    c_end = np.asarray(plan.com_position[-1], dtype=float)
    psi_end = heading[-1] if n else 0.0
    final_foot = np.zeros((4, 3))
    for leg in range(4):
        xy = c_end[:2] + rotate_xy(psi_end, hips[leg])
        final_foot[leg] = (xy[0], xy[1], float(terrain_height(xy[0], xy[1])))
    return HorizonSchedule(
        t0=float(plan.times[0]),
        dt=float(plan.dt),
        n=n,
        stance=stance,
        heading=heading,
        next_stance=next_stance,
        foot=foot,
        final_foot=final_foot,
        t_end=float(plan.times[-1]),
        com_position=np.asarray(plan.com_position, dtype=float),
        com_velocity=np.asarray(plan.com_velocity, dtype=float),
        com_acceleration=np.asarray(plan.com_acceleration, dtype=float),
    )


class ScheduleLists(NamedTuple):
    """A HorizonSchedule's per-sample tables as Python lists, read at every tick (a
    numpy element read costs more than the arithmetic done with it)."""

    # Whether any foot stands at sample k [-].
    any_stance: list
    # Per sample and foot: the last sample of the stance run foot i is in at k (its
    # stance ends after it; -1 where the foot swings), (n, 4).
    run_end: list
    # HorizonSchedule.next_stance, (n, 4).
    next_stance: list
    # The horizon's step of each sample (-1: aerial).
    step_of_sample: list


def schedule_lists(info: HorizonSchedule, step_of_sample) -> ScheduleLists:
    """The ScheduleLists of `info` (`step_of_sample`: its horizon's)."""
    rows = info.stance.tolist()
    n = info.n
    run_end = [None] * n
    after = [-1, -1, -1, -1]  # run_end at k + 1
    for k in range(n - 1, -1, -1):
        if k + 1 >= n:  # the horizon's last sample ends every stance run in it
            ends = [k if st else -1 for st in rows[k]]
        else:
            ends = [
                (later if nxt else k) if st else -1
                for st, nxt, later in zip(rows[k], rows[k + 1], after)
            ]
        run_end[k] = after = ends
    return ScheduleLists(
        any_stance=[any(row) for row in rows],
        run_end=run_end,
        next_stance=info.next_stance.tolist(),
        step_of_sample=np.asarray(step_of_sample, dtype=int).tolist(),
    )
