"""What every app shares: the scenario arguments, one-line errors with exit code 2, the
human-readable table and the atomic JSON summary."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from drake_locomotion.scenario import (
    SOLVER_NAMES,
    Scenario,
    ScenarioError,
    load_scenario,
    resolve_scenario_name,
)

EXIT_BAD_INPUT = 2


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


def fail(message: str) -> None:
    """Prints a one-line error and exits with code 2."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(EXIT_BAD_INPUT)


def scenario_from_args(args) -> tuple[Scenario, str]:
    """Loads the scenario the arguments name, and its name; exits 2 on bad input."""
    try:
        name = resolve_scenario_name(args.scenario_file, args.scenario_name)
        scenario = load_scenario(args.scenario_file, name, args.scenario_text, args.solver)
    except ScenarioError as e:
        fail(str(e))
    return scenario, name


def output_dir(args, name: str) -> Path:
    out = Path(args.output_dir) if args.output_dir else Path("outputs") / name
    out.mkdir(parents=True, exist_ok=True)
    return out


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
