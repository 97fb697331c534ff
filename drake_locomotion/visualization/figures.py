"""Paper-style PNG figures of a plan (Fig. 7-9) and of a reactive closed-loop run
(Fig. 10-11), drawn with matplotlib's Agg canvas (no pyplot, no window, no global state).

Both figures show a top view (x-y) and a side view (x-z) with equal aspect, the
obstacles (a vertical cylinder as a grey disc of `radius` and a dashed circle of
`radius + security_radius` in the top view; a horizontal cylinder, axis along y, as the
same pair of circles in the side view; obstacles unknown to the planner in orange,
hatched), the terrain profile under the path, start and target markers, and time plots.
Files are written to a temporary name in the target directory and renamed, so a figure
is whole or absent.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from drake_locomotion.obstacles import clearance_radius
from drake_locomotion.planning.plan import Plan
from drake_locomotion.scenario import Obstacle, Scenario
from drake_locomotion.terrain import TerrainModel

# Colours of the paper's figures.
COM_COLOR = "red"
LEG_COLOR = "royalblue"
FOOTHOLD_COLOR = "limegreen"
COP_COLOR = "magenta"
REFERENCE_COLOR = "black"
OBSTACLE_COLOR = "0.55"
UNKNOWN_OBSTACLE_COLOR = "darkorange"
TERRAIN_COLOR = "burlywood"
PUSH_LABEL_COLOR = "purple"
# Height of a vertical cylinder drawn in the side view [m].
VERTICAL_CYLINDER_HEIGHT = 1.0

_VIEW_AXES = {"top": (0, 1), "side": (0, 2)}


# ----------------------------------------------------------------------------------
# Public figures.


def plot_plan(plan: Plan, scenario: Scenario, path: str | Path) -> Path:
    """Draws a plan like the paper's Fig. 7 and writes it as a PNG to `path`.

    Top and side views: CoM path (red line, red dots at the knots, dotted when aerial),
    virtual legs (blue) from the foothold to the CoM at every stance interval, footholds
    (green), CoP (magenta), obstacles, terrain profile, start and target. Time plots:
    CoM position and velocity per axis and CoM height above the supporting foothold,
    aerial intervals shaded. Returns the path written.
    """
    fig = _new_figure((13.0, 14.0))
    grid = fig.add_gridspec(5, 3, height_ratios=[1.3, 1.0, 0.75, 0.75, 0.75])
    for view, row in (("top", 0), ("side", 1)):
        ax = fig.add_subplot(grid[row, :])
        _draw_obstacles(ax, scenario, view)
        extra = [_obstacle_points(scenario, view)]
        if view == "side":
            extra.append(_draw_terrain_profile(ax, scenario, _dense_points(plan)[:, :2]))
        _draw_plan_geometry(ax, plan, view)
        extra.append(_draw_task_markers(ax, scenario, plan.com_position, view))
        _finish_view(ax, view, np.vstack([_view_points(plan, view), *extra]))
    knot_axes = [fig.add_subplot(grid[2 + i // 3, i % 3]) for i in range(6)]
    _plot_knot_series(knot_axes, plan)
    _plot_height_above_foothold(fig.add_subplot(grid[4, :]), plan, scenario)
    fig.suptitle(_plan_title(plan, scenario))
    return _save_atomic(fig, path)


def plot_run(run: Any, scenario: Scenario, path: str | Path) -> Path:
    """Draws a reactive closed-loop run like the paper's Fig. 10-11 as a PNG at `path`.

    `run` has `times` (M,), `com_position` (M, 3), `com_velocity` (M, 3), `footholds`
    (K, 3), `push_active` (M,) bool, `push_sign` (M,) in {+1, -1, 0}, `long_term` (the
    reference Plan) and optionally `replan_times`. Top and side views of the long-term
    (black) and reactive (red) CoM paths with their footholds and the obstacles (unknown
    to the planner: orange, hatched); time plots of CoM velocity x/y and position x/y
    of both, push windows shaded grey with +/- labels, re-plans as dashed lines.
    """
    ref: Plan = run.long_term
    com = np.asarray(run.com_position, dtype=float).reshape(-1, 3)
    feet = np.asarray(run.footholds, dtype=float).reshape(-1, 3)
    fig = _new_figure((13.0, 12.0))
    grid = fig.add_gridspec(4, 2, height_ratios=[1.3, 1.0, 0.8, 0.8])
    for view, row in (("top", 0), ("side", 1)):
        ax = fig.add_subplot(grid[row, :])
        i, j = _VIEW_AXES[view]
        _draw_obstacles(ax, scenario, view)
        extra = [_obstacle_points(scenario, view)]
        if view == "side":
            extra.append(
                _draw_terrain_profile(ax, scenario, np.vstack([com, ref.com_position])[:, :2])
            )
        ax.plot(
            *ref.com_position[:, [i, j]].T, color=REFERENCE_COLOR, lw=1.2, label="long-term CoM"
        )
        ax.plot(
            *ref.footholds[:, [i, j]].T,
            "o",
            mfc="none",
            mec="darkgreen",
            ms=5,
            label="long-term footholds",
        )
        ax.plot(*com[:, [i, j]].T, color=COM_COLOR, lw=1.2, label="reactive CoM")
        ax.plot(*feet[:, [i, j]].T, "o", color=FOOTHOLD_COLOR, ms=4, label="reactive footholds")
        extra.append(_draw_task_markers(ax, scenario, ref.com_position, view))
        _finish_view(
            ax,
            view,
            np.vstack([com[:, [i, j]], ref.com_position[:, [i, j]], feet[:, [i, j]], *extra]),
        )
    _plot_run_series(fig, grid, run, ref)
    fig.suptitle(f"Reactive run: {scenario_label(ref, scenario)}")
    return _save_atomic(fig, path)


def scenario_label(plan: Plan, scenario: Scenario) -> str:
    """A one-line description: scenario name (from the plan's metadata), start, target."""
    name = plan.metadata.get("scenario", "") if plan.metadata else ""
    start, target = scenario.task.start, scenario.task.target
    where = f"({start[0]:g}, {start[1]:g}) to ({target[0]:g}, {target[1]:g}) m"
    return f"{name}: {where}" if name else where


# ----------------------------------------------------------------------------------
# Figure plumbing.


def _new_figure(size: tuple[float, float]) -> Figure:
    fig = Figure(figsize=size, dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save_atomic(fig: Figure, path: str | Path) -> Path:
    """Saves `fig` as PNG to a temporary file next to `path`, then renames it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            fig.savefig(f, format="png")
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _plan_title(plan: Plan, scenario: Scenario) -> str:
    gaits = ", ".join(dict.fromkeys(plan.gait_kinds)) or "no steps"
    label = scenario_label(plan, scenario)
    return f"Plan {label}; {len(plan.footholds)} steps ({gaits}), T = {plan.dt:g} s"


# ----------------------------------------------------------------------------------
# Views.


def _dense_points(plan: Plan, per_interval: int = 8) -> np.ndarray:
    """The exact piecewise-quadratic CoM path, `per_interval` points per interval."""
    tau = plan.fractions_of_samples(per_interval)
    c = plan.com_position[:-1, None, :]
    v = plan.com_velocity[:-1, None, :]
    a = plan.com_acceleration[:, None, :]
    pts = (c + v * tau + 0.5 * a * tau**2).reshape(-1, 3)
    return np.vstack([pts, plan.com_position[-1:]])


def _phase_runs(plan: Plan) -> list[tuple[bool, int, int]]:
    """Maximal runs [k0, k1) of intervals that are all aerial or all stance."""
    aerial = plan.step_of_sample < 0
    edges = np.flatnonzero(np.diff(aerial.astype(int))) + 1
    bounds = np.concatenate([[0], edges, [plan.num_samples]])
    return [
        (bool(aerial[k0]), int(k0), int(k1)) for k0, k1 in zip(bounds[:-1], bounds[1:], strict=True)
    ]


def _draw_plan_geometry(ax: Axes, plan: Plan, view: str) -> None:
    """CoM path (solid in stance, dotted when aerial), knots, legs, footholds, CoP."""
    i, j = _VIEW_AXES[view]
    n_sub = 8
    dense = _dense_points(plan, n_sub)
    labels = {False: "CoM (stance)", True: "CoM (aerial)"}
    for aerial, k0, k1 in _phase_runs(plan):
        seg = dense[k0 * n_sub : k1 * n_sub + 1]
        ax.plot(
            seg[:, i],
            seg[:, j],
            ":" if aerial else "-",
            color=COM_COLOR,
            lw=1.3,
            label=labels.pop(aerial, None),
        )
    ax.plot(*plan.com_position[:, [i, j]].T, ".", color=COM_COLOR, ms=4, label="CoM samples")
    feet = plan.foothold_of_sample()
    com = plan.com_position[:-1]
    stance = plan.stance
    xs = np.stack([feet[stance, i], com[stance, i], np.full(stance.sum(), np.nan)], axis=1).ravel()
    ys = np.stack([feet[stance, j], com[stance, j], np.full(stance.sum(), np.nan)], axis=1).ravel()
    ax.plot(xs, ys, color=LEG_COLOR, lw=0.5, alpha=0.8, label="virtual legs")
    ax.plot(
        *plan.footholds[:, [i, j]].T,
        "o",
        color=FOOTHOLD_COLOR,
        ms=6,
        mec="darkgreen",
        mew=0.6,
        label="footholds",
        zorder=4,
    )
    cop = plan.cop()
    ax.plot(*cop[stance][:, [i, j]].T, "o", color=COP_COLOR, ms=2.5, label="CoP", zorder=5)


def _draw_obstacle(ax: Axes, ob: Obstacle, view: str, ground: float, label: str | None) -> None:
    """One obstacle in a view: its cross-section circles (radius filled, clearance radius
    dashed) or, seen along its axis' normal, its silhouette band."""
    known = ob.known_to_planner
    color = OBSTACLE_COLOR if known else UNKNOWN_OBSTACLE_COLOR
    hatch = None if known else "//"
    r = ob.radius
    if (ob.kind == "vertical") == (view == "top"):
        cx, cy = ob.center
        ax.add_patch(
            Circle((cx, cy), r, fc=color, ec="0.3", hatch=hatch, alpha=0.8, label=label, zorder=1)
        )
        ax.add_patch(
            Circle(
                (cx, cy),
                clearance_radius(ob),
                fill=False,
                ec=color,
                ls="--",
                lw=1.0,
                label="security radius" if label else None,
                zorder=1,
            )
        )
        return
    x0 = ob.center[0] - r
    if view == "top":  # a horizontal cylinder seen from above: a band along y
        ax.axvspan(x0, x0 + 2 * r, color=color, alpha=0.25, hatch=hatch, label=label, zorder=0)
    else:  # a vertical cylinder seen from the side: a post standing on the ground
        ax.add_patch(
            Rectangle(
                (x0, ground),
                2 * r,
                VERTICAL_CYLINDER_HEIGHT,
                fc=color,
                alpha=0.25,
                hatch=hatch,
                label=label,
                zorder=0,
            )
        )


def _obstacle_label(ob: Obstacle, view: str) -> str:
    cross = (ob.kind == "vertical") == (view == "top")
    name = "obstacle" if cross else f"{ob.kind} cylinder (silhouette)"
    return name if ob.known_to_planner else f"{name}, unknown to planner"


def _draw_obstacles(ax: Axes, scenario: Scenario, view: str) -> None:
    """Every obstacle of the scenario, one legend entry per kind of drawing."""
    terrain = TerrainModel(scenario.terrain)
    seen: set[str] = set()
    for ob in scenario.obstacles:
        ground = float(terrain.height(ob.center[0], ob.center[1])) if ob.kind == "vertical" else 0.0
        label = _obstacle_label(ob, view)
        _draw_obstacle(ax, ob, view, ground, None if label in seen else label)
        seen.add(label)


def _draw_terrain_profile(ax: Axes, scenario: Scenario, xy: np.ndarray) -> np.ndarray:
    """f_terr along the path's x-y trace, filled below, in the side view; returns the
    profile's (x, z) points under the path."""
    xy = xy[np.argsort(xy[:, 0])]
    x = np.linspace(xy[0, 0] - 0.3, xy[-1, 0] + 0.3, 600)
    y = np.interp(x, xy[:, 0], xy[:, 1])
    z = np.asarray(TerrainModel(scenario.terrain).height(x, y), dtype=float)
    ax.fill_between(x, z, z.min() - 0.1, color=TERRAIN_COLOR, alpha=0.5, lw=0, zorder=0)
    ax.plot(x, z, color="saddlebrown", lw=1.0, label="terrain", zorder=0)
    under = (x >= xy[0, 0]) & (x <= xy[-1, 0])
    return np.stack([x[under], z[under]], axis=1)


def _draw_task_markers(ax: Axes, scenario: Scenario, com: np.ndarray, view: str) -> np.ndarray:
    """Start (black square) and target (star); in the side view at the path's ends'
    height. Returns the two marker points."""
    start, target = scenario.task.start, scenario.task.target
    if view == "top":
        sv, tv = (start[0], start[1]), (target[0], target[1])
    else:
        sv, tv = (start[0], com[0, 2]), (target[0], com[-1, 2])
    ax.plot(*sv, "s", color="black", ms=7, label="start", zorder=6)
    ax.plot(*tv, "*", color="gold", mec="black", ms=13, label="target", zorder=6)
    return np.array([sv, tv], dtype=float)


def _view_points(plan: Plan, view: str) -> np.ndarray:
    i, j = _VIEW_AXES[view]
    return np.vstack([plan.com_position[:, [i, j]], plan.footholds[:, [i, j]]])


def _obstacle_points(scenario: Scenario, view: str) -> np.ndarray:
    """Corners of the boxes around the obstacles' cross-sections in `view`."""
    pts = [np.zeros((0, 2))]
    for ob in scenario.obstacles:
        if (ob.kind == "vertical") == (view == "top"):
            R = clearance_radius(ob)
            pts.append(np.asarray(ob.center, dtype=float) + np.array([[-R, -R], [R, R]]))
    return np.vstack(pts)


def _finish_view(ax: Axes, view: str, points: np.ndarray) -> None:
    """Equal aspect around `points` (plus 0.15 m, and at least ±0.35 m vertically),
    axis labels with units, legend outside on the right."""
    points = points[np.all(np.isfinite(points), axis=1)]
    lo, hi = points.min(axis=0), points.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) + 0.15
    half[1] = max(half[1], 0.35)
    ax.set_xlim(mid[0] - half[0], mid[0] + half[0])
    ax.set_ylim(mid[1] - half[1], mid[1] + half[1])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]" if view == "top" else "z [m]")
    ax.set_title("top view (x-y)" if view == "top" else "side view (x-z)", fontsize=10)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.9)


# ----------------------------------------------------------------------------------
# Time plots.


def _shade_aerial(ax: Axes, plan: Plan) -> None:
    for aerial, k0, k1 in _phase_runs(plan):
        if aerial:
            ax.axvspan(plan.times[k0], plan.times[k1], color="skyblue", alpha=0.3, lw=0)


def _plot_knot_series(axes: list[Axes], plan: Plan) -> None:
    """CoM position (first three axes) and velocity (last three) per component."""
    names = ("x", "y", "z")
    for n, ax in enumerate(axes):
        data, kind = (plan.com_position, "c") if n < 3 else (plan.com_velocity, "v")
        unit = "m" if n < 3 else "m/s"
        ax.plot(plan.times, data[:, n % 3], ".-", color=COM_COLOR, lw=1.0, ms=3)
        _shade_aerial(ax, plan)
        ax.set_ylabel(f"{kind}_{names[n % 3]} [{unit}]")
        ax.set_xlabel("t [s]")
        ax.grid(True, lw=0.3, alpha=0.5)


def _plot_height_above_foothold(ax: Axes, plan: Plan, scenario: Scenario) -> None:
    """c_z - p^f_z at each stance interval's first knot; the nominal height dashed."""
    height = plan.com_position[:-1, 2] - plan.foothold_of_sample()[:, 2]
    ax.plot(plan.times[:-1], height, ".-", color=LEG_COLOR, lw=1.0, ms=3, label="c_z - p^f_z")
    ax.axhline(scenario.robot.nominal_com_height, color="0.3", ls="--", lw=0.8, label="nominal")
    _shade_aerial(ax, plan)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("CoM height above foothold [m]")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(loc="lower right", fontsize=8)


def _push_windows(
    times: np.ndarray, active: np.ndarray, sign: np.ndarray
) -> list[tuple[float, float, float]]:
    """(t_start, t_end, sign) of each maximal run of `active` samples."""
    active = np.asarray(active, dtype=bool)
    padded = np.concatenate([[False], active, [False]]).astype(int)
    starts = np.flatnonzero(np.diff(padded) == 1)
    ends = np.flatnonzero(np.diff(padded) == -1)
    out = []
    for s, e in zip(starts, ends, strict=True):
        t1 = times[e] if e < len(times) else times[-1]
        out.append((float(times[s]), float(t1), float(np.sign(np.sum(sign[s:e])))))
    return out


def _shade_pushes(ax: Axes, windows: list[tuple[float, float, float]]) -> None:
    """Grey push windows with a purple + or - at the top."""
    for n, (t0, t1, s) in enumerate(windows):
        ax.axvspan(t0, t1, color="0.6", alpha=0.35, lw=0, label="push" if n == 0 else None)
        text = "+" if s > 0 else "−" if s < 0 else "±"
        ax.text(
            0.5 * (t0 + t1),
            0.93,
            text,
            color=PUSH_LABEL_COLOR,
            ha="center",
            va="top",
            fontsize=12,
            fontweight="bold",
            transform=ax.get_xaxis_transform(),
        )


def _plot_run_series(fig: Figure, grid: Any, run: Any, ref: Plan) -> None:
    """v_x, v_y (row 2) and c_x, c_y (row 3): long-term black, reactive red."""
    times = np.asarray(run.times, dtype=float)
    series = {"v": np.asarray(run.com_velocity, float), "c": np.asarray(run.com_position, float)}
    windows = _push_windows(times, run.push_active, np.asarray(run.push_sign, float))
    replans = list(getattr(run, "replan_times", None) or [])
    for row, kind in ((2, "v"), (3, "c")):
        ref_data = ref.com_velocity if kind == "v" else ref.com_position
        unit = "m/s" if kind == "v" else "m"
        for col, comp in enumerate(("x", "y")):
            ax = fig.add_subplot(grid[row, col])
            _shade_pushes(ax, windows)
            for n, t in enumerate(replans):
                ax.axvline(
                    t, color="tab:blue", ls="--", lw=0.7, label="re-plan" if n == 0 else None
                )
            ax.plot(ref.times, ref_data[:, col], color=REFERENCE_COLOR, lw=1.1, label="long-term")
            ax.plot(times, series[kind][:, col], color=COM_COLOR, lw=1.1, label="reactive")
            ax.set_xlabel("t [s]")
            ax.set_ylabel(f"{kind}_{comp} [{unit}]")
            ax.grid(True, lw=0.3, alpha=0.5)
            if row == 2 and col == 0:
                ax.legend(loc="lower right", fontsize=8)
