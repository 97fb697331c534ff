"""What a sweep's results say, at a glance: success-rate maps, distributions, the
summary JSON and the worst cases with the commands that rerun them.

A case counts as a success when it ran and its run summary says `success` (target
reached and stopped, not fallen); a case that raised, timed out or lost its worker
counts as a failure, and is counted apart in the summary.
"""

from __future__ import annotations

import collections
import math
from pathlib import Path

import numpy as np

from drake_locomotion.sweep.cases import Case
from drake_locomotion.sweep.results import UNFINISHED_STATUSES

# The success rate under which a push counts as too hard [-] (issue 14: 95 %).
SUCCESS_THRESHOLD = 0.95
MAGNITUDE = "push.magnitude"
DIRECTION = "push.direction_deg"
# The paper's push [m/s²]: magnitudes are also given as multiples of it.
PAPER_PUSH = 0.3


def _numeric_columns(rows: list[dict], columns: list[str]) -> list[str]:
    """Parameter columns holding numbers that vary over the rows."""
    out = []
    for c in columns:
        values = [r.get(c) for r in rows]
        if (
            all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
            and len(set(values)) > 1
        ):
            out.append(c)
    return out


def success_rates(rows: list[dict], by: list[str]) -> dict:
    """(values of `by`) -> (successes, cases)."""
    table: dict = collections.defaultdict(lambda: [0, 0])
    for r in rows:
        cell = table[tuple(r.get(c) for c in by)]
        cell[0] += bool(r["success"])
        cell[1] += 1
    return {k: tuple(v) for k, v in table.items()}


def magnitude_limits(rows: list[dict]) -> dict:
    """Per push direction [deg]: the success rate at each magnitude, the largest
    magnitude up to which every magnitude succeeds at >= SUCCESS_THRESHOLD, and the
    smallest at which success falls below it (None: never, in the sweep)."""
    out = {}
    rates = success_rates(rows, [DIRECTION, MAGNITUDE])
    for direction in sorted({k[0] for k in rates}):
        by_magnitude = sorted((k[1], v) for k, v in rates.items() if k[0] == direction)
        holds, falls = None, None
        for magnitude, (ok, n) in by_magnitude:
            if ok / n < SUCCESS_THRESHOLD:
                falls = magnitude
                break
            holds = magnitude
        out[f"{direction:g}"] = {
            "success_rate": {f"{m:g}": ok / n for m, (ok, n) in by_magnitude},
            "cases": {f"{m:g}": n for m, (ok, n) in by_magnitude},
            "holds_up_to": holds,
            "falls_below_at": falls,
        }
    return out


def worst_cases(rows: list[dict], cases: list[Case], count: int = 10) -> list[dict]:
    """The `count` worst cases: those that did not run to the end, then the failed runs,
    then the successes, each by final position error, largest first."""
    by_key = {c.key: c for c in cases}

    def badness(r):
        unfinished = r["status"] in UNFINISHED_STATUSES
        error = r.get("final_position_error")
        error = error if isinstance(error, (int, float)) and math.isfinite(error) else math.inf
        return (unfinished, not r["success"], error)

    ranked = sorted(rows, key=badness, reverse=True)[:count]
    return [
        {
            "case": r["case"],
            "status": r["status"],
            "success": r["success"],
            "parameters": by_key[r["key"]].parameters,
            "final_position_error": r.get("final_position_error"),
            "termination": r.get("termination", ""),
            "error": r.get("error", ""),
            "rerun": by_key[r["key"]].rerun_command(),
        }
        for r in ranked
    ]


def sweep_summary(rows: list[dict], cases: list[Case], timing: dict | None = None) -> dict:
    """The summary JSON of a sweep (see the module docstring)."""
    statuses = collections.Counter(r["status"] for r in rows)
    ran = [r for r in rows if r["status"] == "ok"]
    success = [r for r in ran if r["success"]]

    def stats(values):
        v = np.array([x for x in values if isinstance(x, (int, float)) and math.isfinite(x)])
        if not len(v):
            return None
        return {
            "median": float(np.median(v)),
            "p95": float(np.percentile(v, 95)),
            "max": float(v.max()),
        }

    out = {
        "cases": len(cases),
        "cases_with_results": len(rows),
        "statuses": dict(statuses),
        "successes": len(success),
        "success_rate": len(success) / len(rows) if rows else None,
        "final_position_error_m": stats(r.get("final_position_error") for r in ran),
        "time_shift_s_of_successes": stats(r.get("time_shift_s") for r in success),
        "success_rate_by_plant": {
            plant: ok / n for (plant,), (ok, n) in sorted(success_rates(rows, ["plant"]).items())
        },
    }
    if rows and MAGNITUDE in rows[0] and DIRECTION in rows[0]:
        out["success_threshold"] = SUCCESS_THRESHOLD
        out["magnitude_limits_by_direction"] = magnitude_limits(rows)
    if timing:
        out["timing"] = timing
    out["worst_cases"] = worst_cases(rows, cases)
    return out


# ----------------------------------------------------------------------------------
# Figures.


def plot_success_map(rows: list[dict], x: str, y: str, path: str | Path, title: str = "") -> Path:
    """The success rate over two parameters as a grid of cells, each labelled
    successes/cases."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rates = success_rates(rows, [x, y])
    xs = sorted({k[0] for k in rates})
    ys = sorted({k[1] for k in rates})
    grid = np.full((len(ys), len(xs)), np.nan)
    fig, ax = plt.subplots(figsize=(2.2 + 0.75 * len(xs), 1.2 + 0.55 * len(ys)))
    for (vx, vy), (ok, n) in rates.items():
        i, j = ys.index(vy), xs.index(vx)
        grid[i, j] = ok / n
        ax.text(j, i, f"{ok}/{n}", ha="center", va="center", fontsize=8)
    image = ax.imshow(grid, origin="lower", cmap="RdYlGn", vmin=0.0, vmax=1.0, aspect="auto")
    ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
    ax.set_yticks(range(len(ys)), [_magnitude_label(v) if y == MAGNITUDE else f"{v:g}" for v in ys])
    ax.set_xlabel(_label(x))
    ax.set_ylabel(_label(y))
    ax.set_title(title or "success rate")
    fig.colorbar(image, ax=ax, label="success rate")
    fig.tight_layout()
    return _save(fig, path)


def plot_success_vs_magnitude(
    groups: dict[str, list[dict]], path: str | Path, title: str = ""
) -> Path:
    """Success rate against push magnitude, one line per group (e.g. per plant), with
    the SUCCESS_THRESHOLD line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    for label, rows in groups.items():
        rates = sorted(success_rates(rows, [MAGNITUDE]).items())
        m = [k[0] for k, _ in rates]
        ax.plot(m, [ok / n for _, (ok, n) in rates], "o-", label=label)
    ax.axhline(SUCCESS_THRESHOLD, color="gray", ls="--", lw=1, label=f"{SUCCESS_THRESHOLD:.0%}")
    ax.set_xlabel("push magnitude [m/s²]")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(title or "success against push magnitude")
    fig.tight_layout()
    return _save(fig, path)


def plot_distributions(rows: list[dict], path: str | Path, title: str = "") -> Path:
    """Histograms of the final position error (every run, successes and failures
    stacked) and of the lateness of the successful runs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ran = [r for r in rows if r["status"] == "ok"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.0, 3.4))
    errors = [
        [
            r["final_position_error"]
            for r in ran
            if bool(r["success"]) == s and r.get("final_position_error") is not None
        ]
        for s in (True, False)
    ]
    every = [e for group in errors for e in group]
    if every:
        low = max(min(every), 1e-4)
        bins = np.geomspace(low, max(max(every), 1.01 * low), 30)
        a.hist(
            errors,
            bins=bins,
            stacked=True,
            color=["tab:green", "tab:red"],
            label=["success", "failure"],
        )
        a.set_xscale("log")
        a.legend()
    a.set_xlabel("final position error [m]")
    a.set_ylabel("cases")
    late = [r["time_shift_s"] for r in ran if r["success"] and r.get("time_shift_s") is not None]
    if late:
        b.hist(late, bins=20, color="tab:blue")
    b.set_xlabel("later than the long-term plan [s] (successes)")
    b.set_ylabel("cases")
    fig.suptitle(title or "distributions")
    fig.tight_layout()
    return _save(fig, path)


def write_figures(
    rows: list[dict],
    parameter_columns: list[str],
    out_dir: Path,
    title: str,
    other_rows: list[dict] = (),
) -> dict:
    """The figures a sweep's rows support, into `out_dir`: {what: path}. `other_rows`
    (other sweeps' rows) join the success-against-magnitude figure, grouped by plant."""
    written = {}
    if not rows:
        return written
    numeric = _numeric_columns(rows, parameter_columns)
    if DIRECTION in numeric and MAGNITUDE in numeric:
        pair = (DIRECTION, MAGNITUDE)
    elif len(numeric) >= 2:
        pair = (numeric[0], numeric[1])
    else:
        pair = None
    if pair:
        written["success map"] = plot_success_map(
            rows, *pair, out_dir / "success_map.png", f"{title}: success rate"
        )
    if MAGNITUDE in numeric:
        groups = collections.defaultdict(list)
        for r in [*rows, *other_rows]:
            if isinstance(r.get(MAGNITUDE), (int, float)):
                groups[r["plant"]].append(r)
        written["success against magnitude"] = plot_success_vs_magnitude(
            dict(groups), out_dir / "success_vs_magnitude.png", f"{title}: success against push"
        )
    written["distributions"] = plot_distributions(rows, out_dir / "distributions.png", title)
    return written


def _label(column: str) -> str:
    return {
        MAGNITUDE: "push magnitude [m/s²]",
        DIRECTION: "push direction [deg]",
        "push.phase": "push start, fraction of the step [-]",
    }.get(column, column)


def _magnitude_label(value: float) -> str:
    return f"{value:g} ({value / PAPER_PUSH:.3g}x)"


def _save(fig, path: str | Path) -> Path:
    """Saves a figure whole or not at all (temporary file, then rename)."""
    import os

    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)
    return path
