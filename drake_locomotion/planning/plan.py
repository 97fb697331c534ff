"""A solved plan: sampled CoM trajectory, footholds, CoP, GRF and the solve's metadata.

Knot k is at time t_k = k T (with free timing, at the times the program chose: see
`times`); interval k is [t_k, t_{k+1}) with constant acceleration c̈_k. Arrays with N
rows are per interval, with N + 1 rows per knot. Aerial intervals
have step index -1 and NaN foothold, CoP and moment.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from drake_locomotion.point_mass import (
    center_of_pressure,
    grf_eq1,
    leg_vector,
)


@dataclass
class Plan:
    """A long-term (or MPC) plan of the point-mass model."""

    # Sampling interval T [s].
    dt: float
    # Robot mass m [kg].
    mass: float
    # Knot times, shape (N+1,) [s].
    times: np.ndarray
    # CoM position c_k, shape (N+1, 3) [m].
    com_position: np.ndarray
    # CoM velocity ċ_k, shape (N+1, 3) [m/s].
    com_velocity: np.ndarray
    # CoM acceleration c̈_k on interval k, shape (N, 3) [m/s²].
    com_acceleration: np.ndarray
    # Foothold p^f_j per step, shape (S, 3) [m].
    footholds: np.ndarray
    # Supporting step per interval, -1 when aerial, shape (N,) [-].
    step_of_sample: np.ndarray
    # Heading ψ_j per step, from the x axis, shape (S,) [rad].
    headings: np.ndarray
    # Support line r_trot per step (zeros for a point support), shape (S, 3) [m].
    support_lines: np.ndarray
    # Support kind per step ("diagonal", "same_side", "point").
    supports: list
    # Gait kind per step ("walking_trot", "flying_trot", "pace", "biped").
    gait_kinds: list
    # Foothold before the first step (the robot standing at the start), shape (3,) [m].
    initial_foothold: np.ndarray
    # Solve metadata: solver, success, solve_time_s, num_variables, num_constraints, cost,
    # status, scenario name.
    metadata: dict = field(default_factory=dict)

    @property
    def num_samples(self) -> int:
        return len(self.com_acceleration)

    @property
    def stance(self) -> np.ndarray:
        return self.step_of_sample >= 0

    def foothold_of_sample(self) -> np.ndarray:
        """p^f at each interval (NaN when aerial), shape (N, 3) [m]."""
        out = np.full((self.num_samples, 3), np.nan)
        s = self.stance
        out[s] = self.footholds[self.step_of_sample[s]]
        return out

    def grf(self) -> np.ndarray:
        """f_k = m (c̈_k - g) (Eq. 1), shape (N, 3) [N]; zero when aerial by Eq. 8."""
        return grf_eq1(self.mass, self.com_acceleration)

    def leg(self) -> np.ndarray:
        """r_k = c_k - p^f_k at the interval's first knot, shape (N, 3) [m]."""
        return leg_vector(self.com_position[:-1], self.foothold_of_sample())

    def cop(self) -> np.ndarray:
        """CoP p^p_k on the foothold's plane, shape (N, 3) [m]; NaN when aerial."""
        with np.errstate(invalid="ignore", divide="ignore"):
            out = center_of_pressure(self.com_position[:-1], self.foothold_of_sample(), self.grf())
        out[~self.stance] = np.nan
        return out

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CoM position, velocity and acceleration at time t (exact within an interval;
        held at rest values before the first and after the last knot)."""
        rel = t - self.times[0]
        if rel >= self.times[-1] - self.times[0]:
            return self.com_position[-1].copy(), self.com_velocity[-1].copy(), np.zeros(3)
        if not self.is_uniform:
            # Free timing: intervals differ from T.
            k = int(np.clip(np.searchsorted(self.times, t, "right") - 1, 0, self.num_samples - 1))
            h = self.times[k + 1] - self.times[k]
            tau = float(np.clip(t - self.times[k], 0.0, h))
        else:
            # np.clip's numbers, in scalars (the MPC samples the plan every period).
            k = min(max(math.floor(rel / self.dt), 0), self.num_samples - 1)
            tau = float(rel - k * self.dt)
            tau = 0.0 if tau < 0.0 else (self.dt if tau > self.dt else tau)
        a = self.com_acceleration[k]
        p = self.com_position[k] + self.com_velocity[k] * tau + 0.5 * a * tau**2
        v = self.com_velocity[k] + a * tau
        return p, v, a.copy()

    def accelerations_at(self, t: np.ndarray) -> np.ndarray:
        """The (piecewise-constant) CoM acceleration at each time of `t`, zero after the
        end (as `sample`), vectorized; uniform sampling (the MPC's plans) [m/s²]."""
        rel = np.asarray(t, dtype=float) - self.times[0]
        k = np.clip(np.floor(rel / self.dt).astype(int), 0, self.num_samples - 1)
        acc = self.com_acceleration[k].copy()
        acc[rel >= self.times[-1] - self.times[0]] = 0.0
        return acc

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0])

    @property
    def is_uniform(self) -> bool:
        """Every interval lasts dt (fixed timing); free timing gives each phase its own."""
        return abs(self.duration - self.num_samples * self.dt) <= 1e-9

    def fractions_of_samples(self, per_interval: int) -> np.ndarray:
        """Times from the start of each interval at `per_interval` even fractions of it,
        shape (N, per_interval, 1) or (1, per_interval, 1) when every interval lasts dt
        [s] (for dense CoM paths)."""
        if self.is_uniform:
            return np.linspace(0.0, self.dt, per_interval, endpoint=False)[None, :, None]
        u = np.linspace(0.0, 1.0, per_interval, endpoint=False)[None, :, None]
        return u * np.diff(self.times)[:, None, None]

    def step_start_times(self) -> np.ndarray:
        """Time at which each step's stance begins [s]."""
        out = np.zeros(len(self.footholds))
        for j in range(len(self.footholds)):
            idx = np.flatnonzero(self.step_of_sample == j)
            out[j] = self.times[idx[0]] if len(idx) else np.nan
        return out


_ARRAY_FIELDS = [
    "times",
    "com_position",
    "com_velocity",
    "com_acceleration",
    "footholds",
    "step_of_sample",
    "headings",
    "support_lines",
    "initial_foothold",
]


def save_plan(plan: Plan, path: str | Path) -> Path:
    """Writes `plan` to an .npz file that `load_plan` reads back exactly.

    The file is written to a temporary name first and renamed, so it is whole or absent.
    """
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.npz")
    meta = {
        "dt": plan.dt,
        "mass": plan.mass,
        "supports": list(plan.supports),
        "gait_kinds": list(plan.gait_kinds),
        "metadata": plan.metadata,
    }
    np.savez(
        tmp,
        **{name: getattr(plan, name) for name in _ARRAY_FIELDS},
        meta=np.array(json.dumps(meta)),
    )
    tmp.replace(path)
    return path


def load_plan(path: str | Path) -> Plan:
    """Reads a plan written by `save_plan`."""
    with np.load(Path(path), allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        arrays = {name: np.array(data[name]) for name in _ARRAY_FIELDS}
    return Plan(
        dt=meta["dt"],
        mass=meta["mass"],
        supports=meta["supports"],
        gait_kinds=meta["gait_kinds"],
        metadata=meta["metadata"],
        **arrays,
    )


def plans_equal(a: Plan, b: Plan) -> bool:
    """True when every field of the two plans is identical."""
    for f in fields(Plan):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            if x.shape != np.shape(y) or not np.array_equal(x, y, equal_nan=True):
                return False
        elif x != y:
            return False
    return True


__all__ = ["Plan", "save_plan", "load_plan", "plans_equal"]
