"""A side view (x-z) of plans passing a horizontal cylinder with the torso box drawn at
the knots near it: the CoM path of each plan, the box's cross-section at every few
knots, the cylinder and its clearance radius (PNG, matplotlib's Agg canvas, written
whole or not at all)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from matplotlib.patches import Circle, Rectangle

from drake_locomotion.obstacles import clearance_radius
from drake_locomotion.planning.check import torso_clearances
from drake_locomotion.planning.plan import Plan
from drake_locomotion.planning.problem import ProblemSpec
from drake_locomotion.torso import TorsoBox, cross_section
from drake_locomotion.visualization.figures import OBSTACLE_COLOR, _new_figure, _save_atomic

# Colours of the plans, in the order given.
PLAN_COLORS = ("red", "royalblue", "darkgreen", "darkorange")


def plot_torso_clearance(
    plans: dict[str, tuple[Plan, ProblemSpec]],
    torso: TorsoBox,
    path: str | Path,
    *,
    every: int = 5,
    window: float = 0.3,
) -> Path:
    """Side view of each labelled (plan, spec) pair past the first horizontal cylinder
    of its spec: the CoM path, the torso box's x-z cross-section (`torso.cross_section`)
    at every `every`-th knot within `window` [m] of the cylinder's axis in x, and the
    smallest torso clearance of each plan in its legend entry; the cylinder (filled)
    and its clearance radius (dashed)."""
    fig = _new_figure((9.0, 4.2))
    ax = fig.add_subplot(1, 1, 1)
    ob = None
    for (label, (plan, spec)), color in zip(plans.items(), PLAN_COLORS):
        horizontal = [o for o in spec.obstacles if o.kind == "horizontal"]
        if not horizontal:
            continue
        ob = horizontal[0]
        c = plan.com_position
        clear = torso_clearances(plan, replace(spec, torso=torso))[spec.obstacles.index(ob)].min()
        ax.plot(
            c[:, 0], c[:, 2], color=color, lw=1.6, label=f"{label}: box clearance {clear:+.3f} m"
        )
        for k in range(0, len(c), every):
            if abs(c[k, 0] - ob.center[0]) > window:
                continue
            centre, half, _ = cross_section(torso, ob, float(plan.headings[0]))
            x0 = c[k, 0] + centre[0] - half[0]
            z0 = c[k, 2] + centre[1] - half[1]
            ax.add_patch(
                Rectangle((x0, z0), 2 * half[0], 2 * half[1], fill=False, ec=color, lw=0.6)
            )
    if ob is not None:
        ax.add_patch(Circle(ob.center, ob.radius, fc=OBSTACLE_COLOR, ec="0.3", label="cylinder"))
        ax.add_patch(
            Circle(
                ob.center,
                clearance_radius(ob),
                fill=False,
                ec=OBSTACLE_COLOR,
                ls="--",
                label="clearance radius r_obs + r_sec",
            )
        )
        ax.set_xlim(ob.center[0] - 1.3, ob.center[0] + 1.3)
    ax.set_ylim(0.35, 1.0)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"torso box (x-z cross-section, every {every} knots) past a horizontal cylinder")
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    return _save_atomic(fig, path)
