"""The results file of a sweep: a CSV with one row per finished case, appended as each
case finishes and readable at any time.

A row is written by one `write` of one line on a file opened for appending, then synced:
a row is in the file whole or, after a crash mid-write, as a last line without its
newline, which the next opening cuts off. The header is written once, atomically
(temporary file, then rename). Rerunning a sweep over its results file skips the cases
whose key (a digest of the case's scenario) already has a row: the sweep resumes.

Cells: strings as they are, None empty, everything else (numbers, booleans, lists) as
JSON; floats keep every digit (`repr`), so the summaries read back are the ones computed.
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

from drake_locomotion.sweep.cases import Case
from drake_locomotion.sweep.spec import SweepError

# How a case ended: ran (the robot may have failed: see `success`), the long-term plan
# failed, the run raised, it exceeded case_timeout, or its worker died.
CASE_STATUSES = ("ok", "plan_failed", "error", "timeout", "lost")
# Statuses of cases that did not run to their end (rerun with --retry_errors).
UNFINISHED_STATUSES = ("error", "timeout", "lost")
HEAD_COLUMNS = ("case", "key", "status", "success", "plant")
# Figures of the run summary given a column of their own (every figure is also in
# summary_json); those a plant does not report stay empty.
SUMMARY_COLUMNS = (
    "final_position_error",
    "max_deviation",
    "time_shift_s",
    "steps_planned",
    "steps_taken",
    "replans",
    "replan_failures",
    "mpc_failures",
    "mpc_within_tolerance",
    "smallest_obstacle_clearance",
    "fell",
    "max_roll_pitch_deg",
    "max_torque_ratio",
    "mpc_solve_time_median_s",
    "realtime_factor",
)
TAIL_COLUMNS = (
    "termination",
    "sim_time_s",
    "wall_time_s",
    "plan_cached",
    "worker",
    "error",
    "scenario_file",
    "scenario_name",
    "scenario_text",
    "summary_json",
)
STRING_COLUMNS = frozenset(
    ("case", "key", "status", "plant", "termination", "worker", "error")
    + ("scenario_file", "scenario_name", "scenario_text", "summary_json")
)


def results_columns(parameter_columns: list[str]) -> list[str]:
    return [*HEAD_COLUMNS, *parameter_columns, *SUMMARY_COLUMNS, *TAIL_COLUMNS]


def _item(value):
    """A numpy scalar as its Python value (for json.dumps)."""
    return value.item()


def _cell(value) -> str:
    if isinstance(value, str):
        return value
    if value is None:
        return ""
    if hasattr(value, "item"):
        value = value.item()
    return json.dumps(value)


def _value(column: str, cell: str):
    if column in STRING_COLUMNS:
        return cell
    if cell == "":
        return None
    try:
        return json.loads(cell)
    except json.JSONDecodeError:
        return cell


def make_row(case: Case, outcome: dict) -> dict:
    """The results row of `case` from a worker's outcome (runner.evaluate_case)."""
    summary = outcome.get("summary") or {}
    row = {
        "case": case.case_id,
        "key": case.key,
        "status": outcome["status"],
        "success": bool(summary.get("success", False)),
        "plant": case.plant,
        **case.parameters,
        **{k: summary.get(k) for k in SUMMARY_COLUMNS},
        "termination": outcome.get("termination", ""),
        "sim_time_s": outcome.get("sim_time_s"),
        "wall_time_s": outcome.get("wall_time_s"),
        "plan_cached": outcome.get("plan_cached"),
        "worker": outcome.get("worker", ""),
        "error": outcome.get("error", ""),
        "scenario_file": case.scenario_file,
        "scenario_name": case.scenario_name,
        "scenario_text": case.scenario_text,
        "summary_json": json.dumps(summary, default=_item) if summary else "",
    }
    return row


class ResultsFile:
    """A sweep's results CSV (see the module docstring)."""

    def __init__(
        self, path: str | Path, columns: list[str], restart: bool = False, writable: bool = True
    ) -> None:
        """Opens `path` for the sweep whose rows have `columns`: creates it with its
        header, or (unless `restart`) keeps its rows. Not `writable`: only reads it (a
        missing file has no rows). Raises SweepError when the file holds another
        sweep's columns."""
        self.path = Path(path)
        self.columns = list(columns)
        exists = self.path.is_file() and self.path.stat().st_size > 0
        if not writable:
            if exists:
                self._check_header()
            return
        if restart or not exists:
            self._write_header()
            return
        data = self.path.read_bytes()
        if not data.endswith(b"\n"):
            # A row cut by a crash mid-write: the case runs again.
            with open(self.path, "r+b") as f:
                f.truncate(data.rfind(b"\n") + 1)
        self._check_header()

    def _check_header(self) -> None:
        header = next(iter(_read_records(self.path)), [])
        if header != self.columns:
            raise SweepError(
                f"{self.path}: holds the results of another sweep (other columns); "
                "pass --restart or another --output_dir"
            )

    def _write_header(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text(self._line(self.columns))
        os.replace(tmp, self.path)

    @staticmethod
    def _line(cells: list[str]) -> str:
        out = io.StringIO()
        csv.writer(out, lineterminator="\n").writerow(cells)
        return out.getvalue()

    def rows(self) -> list[dict]:
        """Every whole row, in the order written, with its values decoded."""
        return _decode(_read_records(self.path))

    def finished_keys(self, retry_unfinished: bool = False) -> set[str]:
        """Keys of the cases that have a row (with `retry_unfinished`, leaving out the
        rows of cases that raised, timed out or lost their worker)."""
        latest = {row["key"]: row for row in self.rows()}
        return {
            key
            for key, row in latest.items()
            if not (retry_unfinished and row["status"] in UNFINISHED_STATUSES)
        }

    def append(self, row: dict) -> None:
        """Appends one row whole: one write of one line, then fsync."""
        data = self._line([_cell(row.get(c)) for c in self.columns]).encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]
            os.fsync(fd)
        finally:
            os.close(fd)


def latest_rows(rows: list[dict], cases: list[Case]) -> list[dict]:
    """The last row of each of `cases` that has one, in the cases' order."""
    latest = {row["key"]: row for row in rows}
    return [latest[c.key] for c in cases if c.key in latest]


def _read_records(path: Path) -> list[list[str]]:
    """The CSV records of the file's whole lines (a last line without its newline is a
    row being written, or cut by a crash)."""
    if not path.is_file():
        return []
    text = path.read_text()
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    return list(csv.reader(io.StringIO(text, newline="")))


def _decode(records: list[list[str]]) -> list[dict]:
    if not records:
        return []
    header = records[0]
    return [
        {c: _value(c, v) for c, v in zip(header, record)}
        for record in records[1:]
        if len(record) == len(header)
    ]


def read_results(path: str | Path) -> list[dict]:
    """The rows of any sweep's results file (never written to), the last one of each
    case."""
    path = Path(path)
    if not path.is_file():
        raise SweepError(f"{path}: no such results file")
    return list({row["key"]: row for row in _decode(_read_records(path))}.values())
