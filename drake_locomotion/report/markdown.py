"""Writes report.md from the JSON files of `<report_dir>/summaries/` and nothing else.

Every number in the report is formatted from a value of those files (the paper's
figures included: they are in summaries/paper.json); the text around them holds none.
Units are those of the summaries' keys (m, s, ms as the key says).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from drake_locomotion.report.figures import RUN_TITLES

PAPER_FILE = "paper.json"
# Column order of the long-term solvers in the timing table (others after them).
SOLVER_ORDER = ("sqp", "snopt", "ipopt")
REPORT_FILE = "report.json"


def fmt(value) -> str:
    """A summary value as text: yes/no, integers whole, floats to 3 significant digits
    (whole from 1e3, scientific below 1e-3 and from 1e6)."""
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value == 0:
            return "0"
        if abs(value) < 1e-3 or abs(value) >= 1e6:
            return f"{value:.1e}"
        if abs(value) >= 1e3:
            return f"{value:.0f}"
        return f"{value:.3g}"
    return str(value)


def cell(text: str) -> str:
    """Text safe inside a Markdown table cell."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def code(text: str) -> str:
    return f"`{text}`" if "`" not in text else f"``{text}``"


def load_summaries(summaries_dir: str | Path) -> tuple[list[dict], dict, dict[str, dict]]:
    """(the figures of paper.json, report.json, the run records by job id)."""
    summaries_dir = Path(summaries_dir)
    figures = json.loads((summaries_dir / PAPER_FILE).read_text())
    meta = json.loads((summaries_dir / REPORT_FILE).read_text())
    records = {}
    for path in sorted(summaries_dir.glob("*.json")):
        if path.name in (PAPER_FILE, REPORT_FILE):
            continue
        record = json.loads(path.read_text())
        records[record["job"]] = record
    return figures, meta, records


def _get(summary: dict, dotted: str):
    value = summary
    for part in dotted.split("."):
        if not isinstance(value, dict) or part not in value:
            return None
        value = value[part]
    return value


def _worst_violation(summary: dict) -> str:
    violations = summary.get("max_violation") or {}
    if not violations:
        return ""
    family, value = max(violations.items(), key=lambda kv: -1.0 if kv[1] is None else kv[1])
    return f"largest violation {fmt(value)} ({family})"


def plan_text(s: dict) -> str:
    parts = [
        f"{s.get('solver')} {s.get('status')}, feasible: {fmt(s.get('success'))}",
        f"solve_time_s {fmt(s.get('solve_time_s'))}",
        f"{fmt(s.get('num_steps'))} steps, {fmt(s.get('num_variables'))} variables",
        f"CoM height {fmt(s.get('com_height_min'))}-{fmt(s.get('com_height_max'))} m",
        f"lateral sway {fmt(s.get('lateral_sway_max'))} m",
        f"CoP to foothold ≤ {fmt(s.get('cop_offset_max'))} m",
        f"final error {fmt(s.get('final_position_error'))} m",
    ]
    if s.get("smallest_obstacle_clearance") is not None:
        parts.append(f"obstacle clearance {fmt(s['smallest_obstacle_clearance'])} m")
    if s.get("smallest_torso_clearance") is not None:
        parts.append(f"torso box clearance {fmt(s['smallest_torso_clearance'])} m")
    worst = _worst_violation(s)
    if worst:
        parts.append(worst)
    return ", ".join(parts)


def loop_text(s: dict) -> str:
    parts = [
        f"reached: {fmt(s.get('success'))}",
        f"final error {fmt(s.get('final_position_error'))} m",
        f"largest deviation ε {fmt(s.get('max_deviation'))} m",
        f"steps {fmt(s.get('steps_taken'))} taken / {fmt(s.get('steps_planned'))} planned",
        f"{fmt(s.get('time_shift_s'))} s later than the plan",
        f"replans {fmt(s.get('replans'))}",
        f"MPC failures {fmt(s.get('mpc_failures'))}",
        f"MPC median {fmt(s.get('mpc_solve_time_median_s'))} s",
        f"real-time factor {fmt(s.get('realtime_factor'))}",
    ]
    if s.get("smallest_obstacle_clearance") is not None:
        parts.append(f"obstacle clearance {fmt(s['smallest_obstacle_clearance'])} m")
    if "fell" in s:
        parts += [
            f"fell: {fmt(s.get('fell'))}",
            f"roll/pitch ≤ {fmt(s.get('max_roll_pitch_deg'))}°",
            f"torque ≤ {fmt(s.get('max_torque_ratio'))} of its limit",
        ]
    if s.get("min_body_obstacle_gap") is not None:
        parts.append(
            f"body to cylinder ≥ {fmt(s['min_body_obstacle_gap'])} m"
            f" ({s.get('min_body_obstacle_gap_body', '')})"
        )
    return ", ".join(parts)


def run_text(record: dict | None) -> str:
    """A run's figures, or why it has none."""
    if record is None:
        return "not in this report"
    summary = record.get("summary")
    if record["status"] == "not run":
        text = f"not run ({record.get('reason')})"
    elif record["status"] == "failed":
        text = f"**failed** ({record.get('reason')})"
        if summary:
            text += ": " + (plan_text(summary) if record["kind"] == "plan" else loop_text(summary))
    else:
        text = plan_text(summary) if record["kind"] == "plan" else loop_text(summary)
    if record.get("stale"):
        text += " *(stale: its inputs changed since this run)*"
    return text


def machine_key(machine: dict) -> str:
    """What tells machines apart (the hardware and the software, not the commit)."""
    return json.dumps({k: v for k, v in machine.items() if k != "git_commit"}, sort_keys=True)


def machine_letters(records: dict[str, dict]) -> dict[str, str]:
    """A letter per distinct machine (A, B, ...), in order of first use."""
    letters: dict[str, str] = {}
    for record in records.values():
        machine = record.get("machine")
        if machine:
            letters.setdefault(machine_key(machine), chr(ord("A") + len(letters)))
    return letters


def _measured(record: dict | None, letters: dict[str, str]) -> str:
    if not record or not record.get("machine"):
        return "n/a"
    letter = letters[machine_key(record["machine"])]
    load = record.get("load_average")
    load = f", load {fmt(load)}" if load is not None else ""
    cached = ", cached" if record.get("from_cache") else ""
    return f"{record['measured_at']}, machine {letter}{load}{cached}"


def side_by_side(figures: list[dict], records: dict[str, dict], letters) -> list[str]:
    lines = [
        "| figure | case | paper | here | measured | command |",
        "|---|---|---|---|---|---|",
    ]
    for figure in figures:
        here, measured, commands = [], [], []
        for kind in figure["runs"]:
            record = records.get(f"{figure['name']}.{kind}")
            here.append(f"**{RUN_TITLES[kind]}**: {run_text(record)}")
            measured.append(_measured(record, letters))
            if record:
                commands.append(code(record["command"]))
        for label, kind, key in figure.get("highlights", []):
            record = records.get(f"{figure['name']}.{kind}")
            if record and record.get("summary"):
                here.append(f"{label}: {fmt(_get(record['summary'], key))}")
        lines.append(
            "| "
            + " | ".join(
                [
                    cell(f"{figure['label']}: {figure['name']}"),
                    cell(figure["case"]),
                    cell(figure["paper"]),
                    "<br>".join(cell(h) for h in here),
                    "<br>".join(cell(m) for m in measured),
                    "<br>".join(cell(c) for c in commands),
                ]
            )
            + " |"
        )
    return lines


def figure_gallery(figures: list[dict], records: dict[str, dict]) -> list[str]:
    lines = []
    for figure in figures:
        lines += [
            "",
            f"### {figure['label']}: {figure['name']}",
            "",
            f"{figure['case']}. Paper: {figure['paper']}.",
            "",
        ]
        shown = [(kind, records.get(f"{figure['name']}.{kind}")) for kind in figure["runs"]]
        lines.append("| " + " | ".join(RUN_TITLES[k] for k, _ in shown) + " |")
        lines.append("|" + "---|" * len(shown))
        images = []
        for kind, record in shown:
            pngs = (record or {}).get("figures") or []
            if pngs:
                images.append(
                    " ".join(f"![{figure['name']} {RUN_TITLES[kind]}]({p})" for p in pngs)
                )
            else:
                status = (record or {}).get("status", "not run")
                images.append(cell(f"no figure ({status})"))
        lines.append("| " + " | ".join(images) + " |")
    return lines


def _bench_records(records: dict[str, dict], kind: str) -> list[dict]:
    return [r for r in records.values() if r.get("kind") == kind]


def _bench_status(record: dict, letters) -> str:
    line = f"`{record['job']}`: {_measured(record, letters)}, {code(record['command'])}"
    if record["status"] != "ok":
        line += f", **{record['status']}** ({cell(record.get('reason'))})"
    return line


def plan_timing(records: dict[str, dict], letters) -> list[str]:
    benches = _bench_records(records, "plan_bench")
    if not benches:
        return ["", "No long-term solver benchmark in this report."]
    rows: dict[str, dict] = {}
    solvers: list[str] = []
    for record in benches:
        for row in (record.get("summary") or {}).get("results", []):
            entry = rows.setdefault(row["scenario"], {})
            entry[row["solver"]] = row
            if row["solver"] not in solvers:
                solvers.append(row["solver"])
    solvers.sort(
        key=lambda name: SOLVER_ORDER.index(name) if name in SOLVER_ORDER else len(SOLVER_ORDER)
    )
    lines = [
        "",
        "Wall time of one solve [s] from the same initial guess: the median over the "
        "repeats (×) with min-max; the cost beside it.",
        "",
        "| scenario | variables | constraint rows | " + " | ".join(solvers) + " |",
        "|---|---|---|" + "---|" * len(solvers),
    ]
    for scenario, by_solver in rows.items():
        first = next((r for r in by_solver.values() if "error" not in r), None)
        cells = [
            scenario,
            fmt(first["num_variables"]) if first else "-",
            fmt(first["num_constraint_rows"]) if first else "-",
        ]
        for solver in solvers:
            row = by_solver.get(solver)
            if row is None:
                cells.append("-")
            elif "error" in row:
                cells.append(f"error: {row['error']}")
            else:
                text = f"{fmt(row['median_s'])} ({fmt(row['repeats'])}×"
                if row["repeats"] > 1:
                    text += f", {fmt(row['min_s'])}-{fmt(row['max_s'])}"
                text += f"), cost {fmt(row['cost'])}"
                if not row["success"]:
                    text += f", **not feasible** ({row['status']})"
                cells.append(text)
        lines.append("| " + " | ".join(cell(c) for c in cells) + " |")
    lines.append("")
    lines += [f"- {_bench_status(r, letters)}" for r in benches]
    return lines


MPC_KEYS = (
    "solves",
    "qps_per_solve",
    "median_ms",
    "p95_ms",
    "p99_ms",
    "max_ms",
    "cpu_median_ms",
    "cpu_p99_ms",
    "failures",
    "success",
    "final_error_m",
    "realtime_factor",
)


def mpc_timing(records: dict[str, dict], letters) -> list[str]:
    benches = _bench_records(records, "mpc_bench")
    if not benches:
        return ["", "No MPC benchmark in this report."]
    lines = [
        "",
        "Wall time (and CPU time, `cpu_*`) of the MPC's solves over whole point-mass runs,"
        " per MPC solver configuration (`default` is the scenario's own; `success`: the"
        " run reached its target). Targets: median <= 5 ms, p99 <= 10 ms, 0 failures.",
        "",
        "| scenario | config | " + " | ".join(MPC_KEYS) + " |",
        "|---|---|" + "---|" * len(MPC_KEYS),
    ]
    for record in benches:
        for row in (record.get("summary") or {}).get("rows", []):
            cells = [row["scenario"], row["config"]] + [fmt(row.get(k)) for k in MPC_KEYS]
            lines.append("| " + " | ".join(cell(c) for c in cells) + " |")
    lines.append("")
    lines += [f"- {_bench_status(r, letters)}" for r in benches]
    return lines


def machines_table(records: dict[str, dict], letters) -> list[str]:
    """One row per machine and commit the runs were made on."""
    lines = [
        "| machine | cpu | simd | cores | drake | python | platform | git commit | runs |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    groups: dict[tuple[str, str], list[dict]] = {}
    for record in records.values():
        if record.get("machine"):
            key = (
                letters[machine_key(record["machine"])],
                str(record["machine"].get("git_commit")),
            )
            groups.setdefault(key, []).append(record)
    for (letter, commit), group in sorted(groups.items()):
        m = group[0]["machine"]
        dates = sorted(r["measured_at"] for r in group)
        span = dates[0] if dates[0] == dates[-1] else f"{dates[0]} to {dates[-1]}"
        cells = [
            letter,
            m.get("cpu"),
            m.get("simd", "-"),
            fmt(m.get("cores")),
            m.get("drake"),
            m.get("python"),
            m.get("platform"),
            code(commit),
            f"{fmt(len(group))} ({span})",
        ]
        lines.append("| " + " | ".join(cell(c) for c in cells) + " |")
    return lines


def render_report(figures: list[dict], meta: dict, records: dict[str, dict]) -> str:
    letters = machine_letters(records)
    statuses = [r["status"] for r in records.values()]
    cached = sum(bool(r.get("from_cache")) for r in records.values())
    lines = [
        "# The paper's figures, reproduced",
        "",
        f"Generated by {code(meta['command'])} at {meta['generated_at']}: "
        f"{fmt(len(records))} runs, {fmt(cached)} read from the cache, "
        f"{fmt(statuses.count('failed'))} failed, {fmt(statuses.count('not run'))} not run. "
        "Every number here is read from `summaries/*.json` (the paper's from "
        "`summaries/paper.json`); each run carries the date and the machine it was "
        "measured on (see Machines) and the machine's load average when it started: the "
        "machine may be shared, and other jobs slow the timings down.",
        "",
        "## Side by side",
        "",
        *side_by_side(figures, records, letters),
        "",
        "## Figures",
        *figure_gallery(figures, records),
        "",
        "## Long-term solver timing",
        *plan_timing(records, letters),
        "",
        "## MPC timing",
        *mpc_timing(records, letters),
    ]
    if meta.get("timing_figure"):
        lines += ["", f"![solve times]({meta['timing_figure']})"]
    lines += ["", "## Machines", "", *machines_table(records, letters), ""]
    return "\n".join(lines)


def write_report(report_dir: str | Path) -> Path:
    """Writes `report_dir`/report.md from `report_dir`/summaries/*.json (atomically)."""
    report_dir = Path(report_dir)
    figures, meta, records = load_summaries(report_dir / "summaries")
    path = report_dir / "report.md"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(render_report(figures, meta, records))
    os.replace(tmp, path)
    return path
