"""Builds `docs/report/` from the run records: summaries/*.json, figures/*.png (the apps'
PNGs, shrunk, and a timing chart drawn from the benchmark summaries) and report.md.
The folder is built beside the old one and swapped in whole."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

from drake_locomotion.report.figures import figure_table
from drake_locomotion.report.markdown import PAPER_FILE, REPORT_FILE, write_report

# Widest PNG copied into the report [px]; wider ones are scaled down.
MAX_IMAGE_WIDTH = 800
# Colours of a copied PNG's palette (the apps' figures are line plots).
IMAGE_COLORS = 128
# Record fields left out of the exported summaries (cache bookkeeping).
PRIVATE_FIELDS = ("key", "cacheable", "images")


def shrink_png(src: Path, dst: Path, max_width: int = MAX_IMAGE_WIDTH) -> Path:
    """Copies a PNG scaled to at most `max_width` px wide with a small palette."""
    from PIL import Image

    with Image.open(src) as image:
        image = image.convert("RGB")
        if image.width > max_width:
            height = round(image.height * max_width / image.width)
            image = image.resize((max_width, height), Image.Resampling.LANCZOS)
        image = image.quantize(colors=IMAGE_COLORS, method=Image.Quantize.MEDIANCUT)
        image.save(dst, optimize=True)
    return dst


def _write_json(path: Path, data) -> None:
    path.write_text(json.dumps(data, indent=2, ensure_ascii=False) + "\n")


def timing_chart(records: list[dict], path: Path) -> Path | None:
    """Bar charts of the benchmark summaries: long-term solve time per scenario and
    solver (log scale), MPC solve-time percentiles per configuration. None without
    benchmark results."""
    plan_rows = [
        row
        for r in records
        if r.get("kind") == "plan_bench"
        for row in (r.get("summary") or {}).get("results", [])
        if "error" not in row
    ]
    mpc_rows = [
        row
        for r in records
        if r.get("kind") == "mpc_bench"
        for row in (r.get("summary") or {}).get("rows", [])
    ]
    if not plan_rows and not mpc_rows:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), dpi=80)
    ax = axes[0]
    scenarios = list(dict.fromkeys(row["scenario"] for row in plan_rows))
    solvers = list(dict.fromkeys(row["solver"] for row in plan_rows))
    width = 0.8 / max(len(solvers), 1)
    for i, solver in enumerate(solvers):
        by = {row["scenario"]: row["median_s"] for row in plan_rows if row["solver"] == solver}
        x = [j for j, s in enumerate(scenarios) if s in by]
        ax.bar(np.array(x) + i * width, [by[scenarios[j]] for j in x], width, label=solver)
    ax.set_yscale("log")
    ax.set_xticks(
        np.arange(len(scenarios)) + 0.4 - width / 2, scenarios, rotation=60, ha="right", fontsize=7
    )
    ax.set_ylabel("long-term solve time [s]")
    ax.legend(fontsize=8)
    ax = axes[1]
    labels = [f"{row['scenario']}\n{row['config']}" for row in mpc_rows]
    keys = ("median_ms", "p95_ms", "p99_ms", "max_ms")
    width = 0.8 / len(keys)
    for i, key in enumerate(keys):
        ax.bar(
            np.arange(len(mpc_rows)) + i * width, [row[key] for row in mpc_rows], width, label=key
        )
    ax.set_yscale("log")
    ax.set_xticks(
        np.arange(len(mpc_rows)) + 0.4 - width / 2, labels, rotation=60, ha="right", fontsize=7
    )
    ax.set_ylabel("MPC solve time [ms]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def export_report(
    records: list[dict], figures, report_dir: str | Path, cache_dir: str | Path, meta: dict
) -> Path:
    """Writes the report folder (see the module docstring) and returns report.md's path.

    `meta` (the command, the time, counts) goes to summaries/report.json."""
    report_dir, cache_dir = Path(report_dir), Path(cache_dir)
    tmp = report_dir.with_name(report_dir.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    (tmp / "summaries").mkdir(parents=True)
    (tmp / "figures").mkdir()
    for record in records:
        out = {k: v for k, v in record.items() if k not in PRIVATE_FIELDS}
        out["figures"] = []
        for name in record.get("images", []):
            src = cache_dir / record["job"] / "out" / name
            if src.is_file():
                dst = tmp / "figures" / f"{record['job']}.{Path(name).stem}.png"
                shrink_png(src, dst)
                out["figures"].append(f"figures/{dst.name}")
        _write_json(tmp / "summaries" / f"{record['job']}.json", out)
    _write_json(tmp / "summaries" / PAPER_FILE, figure_table(figures))
    meta = dict(meta)
    if timing_chart(records, tmp / "figures" / "timing.png"):
        meta["timing_figure"] = "figures/timing.png"
    _write_json(tmp / "summaries" / REPORT_FILE, meta)
    write_report(tmp)
    old = report_dir.with_name(report_dir.name + ".old")
    shutil.rmtree(old, ignore_errors=True)
    if report_dir.exists():
        os.replace(report_dir, old)
    os.replace(tmp, report_dir)
    shutil.rmtree(old, ignore_errors=True)
    return report_dir / "report.md"
