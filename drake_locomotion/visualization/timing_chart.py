"""The timing chart of plans with free durations (issue 13): per step its stance and
its flight on a time axis, beside the CoM path over the terrain (matplotlib, no
Meshcat)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_locomotion.planning.check import step_durations
from drake_locomotion.planning.plan import Plan
from drake_locomotion.scenario import Scenario
from drake_locomotion.visualization.figures import (
    _dense_points,
    _draw_terrain_profile,
    _new_figure,
    _save_atomic,
)

STANCE_COLOR = "tab:green"
FLIGHT_COLOR = "tab:orange"


def _step_starts(plan: Plan) -> np.ndarray:
    """The time each step's stance begins [s]."""
    sos = np.asarray(plan.step_of_sample)
    return np.array([plan.times[np.flatnonzero(sos == j)[0]] for j in range(len(plan.footholds))])


def plot_timing_chart(plans: list[tuple[str, Plan]], scenario: Scenario, path: str | Path) -> Path:
    """One row per plan: its stance (green) and flight (orange) bars per step against
    time, and its CoM path in the x-z plane over the terrain with the flights in
    orange and the footholds. Written atomically as PNG to `path`."""
    fig = _new_figure((12.0, 3.2 * len(plans)))
    axes = fig.subplots(len(plans), 2, squeeze=False, width_ratios=[1.0, 1.3])
    for row, (label, plan) in enumerate(plans):
        ax_t, ax_p = axes[row]
        stance, aerial = step_durations(plan)
        starts = _step_starts(plan)
        for j, (t0, ds, da) in enumerate(zip(starts, stance, aerial, strict=True)):
            ax_t.barh(j, ds, left=t0, color=STANCE_COLOR, height=0.7)
            if da > 0:
                ax_t.barh(j, da, left=t0 + ds, color=FLIGHT_COLOR, height=0.7)
                ax_t.text(t0 + ds + da + 0.05, j, f"{1000 * da:.0f} ms", va="center", fontsize=8)
        ax_t.set_yticks(range(len(stance)))
        ax_t.invert_yaxis()
        ax_t.set_xlabel("t [s]")
        ax_t.set_ylabel("step")
        ax_t.set_title(f"{label}: stance (green), flight (orange)", fontsize=10)
        ax_t.grid(alpha=0.3, axis="x")

        pts = _dense_points(plan)
        _draw_terrain_profile(ax_p, scenario, pts[:, :2])
        ax_p.plot(pts[:, 0], pts[:, 2], color="tab:red", lw=1.2, label="CoM")
        per = (len(pts) - 1) // plan.num_samples
        for k in np.flatnonzero(~plan.stance):
            seg = pts[k * per : (k + 1) * per + 1]
            ax_p.plot(seg[:, 0], seg[:, 2], color=FLIGHT_COLOR, lw=3.0)
        ax_p.plot([], [], color=FLIGHT_COLOR, lw=3.0, label="CoM in flight")
        f = plan.footholds
        ax_p.plot(f[:, 0], f[:, 2], "o", color="tab:green", ms=5, label="footholds")
        ax_p.set_xlabel("x [m]")
        ax_p.set_ylabel("z [m]")
        ax_p.set_aspect("equal")
        ax_p.set_title(f"{label}: CoM path, {plan.duration:.2f} s", fontsize=10)
        ax_p.legend(loc="upper left", fontsize=8)
        ax_p.grid(alpha=0.3)
    return _save_atomic(fig, path)
