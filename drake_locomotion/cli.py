"""What every app shares: the scenario arguments, one-line errors, the human-readable
table and the atomic JSON summary.

Exit codes: 0 success; 1 the plan or the run failed (the solver, the check of a
constraint family, or a run that did not reach its target), with one `error:` line on
stderr saying why; 2 bad input (the scenario, an argument, an output path), with one
`error: <file>: <field>: <cause>` line on stderr, found before anything is solved.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from pathlib import Path

from drake_locomotion.scenario import (
    SOLVER_NAMES,
    Scenario,
    ScenarioError,
    load_scenario,
    resolve_scenario_name,
)

EXIT_FAILED = 1
EXIT_BAD_INPUT = 2


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser, reporting a bad argument as one `error:` line, exit code 2."""

    def error(self, message: str) -> None:
        fail(message)


def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario_file", required=True, help="YAML file of named scenarios")
    parser.add_argument(
        "--scenario_name",
        default=None,
        help="scenario in the file (default: the only one, or the one named after the file)",
    )
    parser.add_argument(
        "--scenario_text",
        default="{}",
        help="YAML merged over the scenario, e.g. '{task: {target: [3, 0]}}'",
    )
    parser.add_argument(
        "--solver", default=None, help=f"shortcut for solver.name ({', '.join(SOLVER_NAMES)})"
    )
    parser.add_argument("--summary_json", default=None, help="write the summary to this JSON file")
    parser.add_argument(
        "--output_dir", default=None, help="where results go (default outputs/<scenario>)"
    )


def error_line(message: str) -> str:
    """`error: message` on one line (line breaks in names or values shown escaped)."""
    return "error: " + message.replace("\r", "\\r").replace("\n", "\\n")


def fail(message: str) -> None:
    """Prints a one-line error and exits with code 2 (bad input)."""
    print(error_line(message), file=sys.stderr)
    raise SystemExit(EXIT_BAD_INPUT)


def scenario_from_args(args) -> tuple[Scenario, str]:
    """Loads the scenario the arguments name, and its name, and checks that the output
    paths can be written; exits 2 on bad input, before anything is solved."""
    try:
        name = resolve_scenario_name(args.scenario_file, args.scenario_name)
        scenario = load_scenario(args.scenario_file, name, args.scenario_text, args.solver)
    except ScenarioError as e:
        fail(str(e))
    check_output_paths(args, name)
    return scenario, name


def _output_dir_path(args, name: str) -> Path:
    return Path(args.output_dir) if args.output_dir else Path("outputs") / name


def output_dir(args, name: str) -> Path:
    out = _output_dir_path(args, name)
    out.mkdir(parents=True, exist_ok=True)
    return out


def _unwritable(path: Path, want_dir: bool) -> str | None:
    """Why a file (or, with `want_dir`, a directory) cannot be made at `path`, or None.

    Tries for real, leaving nothing behind: walks up to the nearest existing ancestor,
    which must be a directory, and creates and removes a temporary file in it."""
    if path.exists():
        if want_dir and not path.is_dir():
            return "exists and is not a directory"
        if not want_dir and path.is_dir():
            return "is a directory"
    probe = path if (want_dir and path.is_dir()) else path.parent
    while not probe.exists():
        if probe.is_symlink():
            return f"{probe} is a broken symbolic link"
        probe = probe.parent
    if not probe.is_dir():
        return f"{probe} is not a directory"
    try:
        fd, tmp = tempfile.mkstemp(dir=probe, prefix=".write_test_")
    except OSError as e:
        return f"cannot write in {probe}: {e.strerror or e}"
    os.close(fd)
    os.unlink(tmp)
    return None


def check_output_paths(args, name: str) -> None:
    """Exits 2 when --summary_json or the output directory cannot be written."""
    summary = getattr(args, "summary_json", None)
    if summary is not None:
        if not summary.strip() or summary.endswith(("/", os.sep)):
            fail(f"{summary!r}: --summary_json: expected a file name")
        why = _unwritable(Path(summary), want_dir=False)
        if why:
            fail(f"{summary}: --summary_json: {why}")
        if Path(summary).resolve() == Path(args.scenario_file).resolve():
            fail(f"{summary}: --summary_json: is the scenario file; it would be overwritten")
    if args.output_dir is None and (
        name in (".", "..") or "/" in name or os.sep in name or name != name.strip()
    ):
        fail(
            f"{args.scenario_file}: --output_dir: the scenario name {name!r} is not a directory"
            " name; give --output_dir"
        )
    if args.output_dir is not None and not args.output_dir.strip():
        fail("'': --output_dir: expected a directory name")
    out = _output_dir_path(args, name)
    why = _unwritable(out, want_dir=True)
    if why:
        fail(f"{out}: --output_dir: {why}")


def plan_failure(where: str, result) -> str:
    """Why the long-term plan `result` (a LongTermResult) failed, for stderr: the
    solver's status and every constraint family violated beyond the check's tolerance,
    by how much, the worst first."""
    from drake_locomotion.planning.check import TOLERANCE

    violated = sorted(
        ((f, v) for f, v in result.violations.items() if not v <= TOLERANCE),
        key=lambda fv: -fv[1] if fv[1] == fv[1] else -math.inf,
    )
    status = f"{result.result.solver}: {result.result.status}"
    if violated:
        families = ", ".join(f"{f} violated by {format_value(float(v))}" for f, v in violated)
        why = f"{families} (tolerance {TOLERANCE:g})"
    else:
        why = f"the solver reported failure; every constraint family holds within {TOLERANCE:g}"
    return error_line(f"{where}: the long-term plan failed ({status}): {why}")


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: str | Path, data: dict) -> Path:
    """Writes `data` as JSON, whole or not at all (temporary file, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(_jsonable(data), indent=2, sort_keys=False) + "\n")
    os.replace(tmp, path)
    return path


def format_value(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if value == 0:
            return "0"
        if abs(value) >= 1e4 or abs(value) < 1e-3:
            return f"{value:.3e}"
        return f"{value:.4f}"
    return str(value)


def print_table(title: str, rows: list[tuple[str, object]]) -> None:
    width = max(len(k) for k, _ in rows)
    print(title)
    print("-" * max(len(title), width + 20))
    for key, value in rows:
        print(f"{key:<{width}}  {format_value(value)}")


def keep_meshcat_alive(meshcat) -> None:
    """Prints the live viewer's URL and serves it until Ctrl-C."""
    import time

    print(f"Meshcat is live at {meshcat.web_url()} (Ctrl-C to quit)")
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass


def finish(args, written: dict, summary: dict, meshcat, success: bool) -> int:
    """The end of every app: the JSON summary (with --summary_json), the list of what
    was written, the live viewer (with --meshcat); returns the exit code (0 on success,
    1 when the plan or run failed)."""
    if args.summary_json:
        written["summary"] = write_json(args.summary_json, summary)
    for what, path in written.items():
        print(f"wrote {what}: {path}")
    if getattr(args, "meshcat", False) and meshcat is not None:
        keep_meshcat_alive(meshcat)
    return 0 if success else 1
