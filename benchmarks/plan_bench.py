"""Times the long-term planner (paper Sec. 3) per scenario and solver.

Cases: every named scenario of every file in scenarios/ whose name does not start with
"sim_", plus a scaling sweep on walk_flat's gait over step counts (target 0.25 m per
step). For each (case, solver) the program is built once (the SQP's QP too), then
`solve()` is timed over the repeats from the same initial guess; the table gives the
median, min and max wall time, whether every repeat succeeded and checked within
check.TOLERANCE, the program's size and the cost. No assertion on time.

Examples:
  python benchmarks/plan_bench.py
  python benchmarks/plan_bench.py --solvers sqp --scenarios walk_flat --steps 8,16,32,64
  python benchmarks/plan_bench.py --scenarios none --steps 8,16 --json outputs/bench.json
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.metadata
import platform
import statistics
import sys
import time
from pathlib import Path

from drake_locomotion.cli import write_json
from drake_locomotion.planning.check import check_plan, is_feasible
from drake_locomotion.planning.formulation import build_program, solution_vector_to_plan
from drake_locomotion.planning.long_term import extra_straddle_spec_eq15
from drake_locomotion.planning.problem import long_term_spec
from drake_locomotion.planning.solve import solve
from drake_locomotion.planning.timing import lengthen_short_flights, snap_short_flights
from drake_locomotion.scenario import (
    SOLVER_NAMES,
    Scenario,
    ScenarioError,
    load_scenario,
    scenario_names,
)

ROOT = Path(__file__).resolve().parents[1]
SCENARIO_DIR = ROOT / "scenarios"
SWEEP_FILE = SCENARIO_DIR / "walk_flat.yaml"
# Target distance per step of the sweep [m].
SWEEP_METERS_PER_STEP = 0.25
# Repeats per solver when --repeats is not given.
DEFAULT_REPEATS = {"sqp": 5}
OTHER_REPEATS = 3


def _csv(text: str) -> list[str]:
    return [item.strip() for item in text.split(",") if item.strip() and item.strip() != "none"]


def _scenario_files(selection: str | None) -> list[Path]:
    """The files --scenarios names (stems or paths), or every non-sim_ file."""
    if selection is None:
        return sorted(p for p in SCENARIO_DIR.glob("*.yaml") if not p.name.startswith("sim_"))
    files = []
    for item in _csv(selection):
        path = Path(item)
        if not path.suffix:
            path = SCENARIO_DIR / f"{item}.yaml"
        files.append(path)
    return files


def scenario_cases(selection: str | None) -> list[tuple[str, Scenario]]:
    """(name, scenario) for every named scenario of the selected files."""
    cases = []
    for path in _scenario_files(selection):
        names = scenario_names(path)
        for name in names:
            label = name if len(names) == 1 else f"{path.stem}:{name}"
            cases.append((label, load_scenario(path, name)))
    return cases


def sweep_cases(steps: list[int]) -> list[tuple[str, Scenario]]:
    """walk_flat's gait (its first segment) with n steps, the target 0.25 m per step away
    along x."""
    base = load_scenario(SWEEP_FILE)
    seg = base.gait.segments[0]
    x0, y0 = base.task.start
    cases = []
    for n in steps:
        text = (
            f"{{gait: {{segments: [{{kind: {seg.kind}, steps: {n},"
            f" stance_duration: {seg.stance_duration!r},"
            f" aerial_duration: {seg.aerial_duration!r}}}]}},"
            f" task: {{target: [{x0 + SWEEP_METERS_PER_STEP * n!r}, {y0!r}]}}}}"
        )
        cases.append((f"walk_flat@{n}steps", load_scenario(SWEEP_FILE, scenario_text=text)))
    return cases


def bench_case(name: str, scenario: Scenario, solver_name: str, repeats: int) -> dict:
    """Builds the program once and times `solve()` `repeats` times. A step terrain's
    program that fails is planned again with one more pair straddling the edge, as
    `plan_long_term` does (`extra_straddle_spec_eq15`): each repeat's time is then both
    solves', and the row is the retry's (`extra_straddle_retry`)."""
    row = _bench_spec(name, long_term_spec(scenario), scenario, solver_name, repeats)
    retry_spec = None if row["success"] else extra_straddle_spec_eq15(row.pop("spec"))
    if retry_spec is None:
        row.pop("spec", None)
        return row
    retry = _bench_spec(name, retry_spec, scenario, solver_name, repeats)
    retry.pop("spec")
    for key in ("times_s", "cpu_s"):
        retry[key] = [a + b for a, b in zip(row[key], retry[key], strict=True)]
    retry.update(
        median_s=statistics.median(retry["times_s"]),
        min_s=min(retry["times_s"]),
        max_s=max(retry["times_s"]),
        cpu_median_s=statistics.median(retry["cpu_s"]),
        build_s=row["build_s"] + retry["build_s"],
        extra_straddle_retry=True,
    )
    return retry


def _bench_spec(name: str, spec, scenario: Scenario, solver_name: str, repeats: int) -> dict:
    """One program of `spec`, built once, `solve()` timed `repeats` times. With free
    durations the solve is `plan_long_term`'s: the short flights snapped to zero or
    lengthened to their minimum (planning/timing.py), which move the durations' bounds:
    each repeat starts from the bounds as built."""
    t0 = time.perf_counter()
    form = build_program(spec)
    if solver_name == "sqp":
        form.sqp_solver()  # compile the SQP's QP once, outside the timed solves
    build_s = time.perf_counter() - t0
    timing = form.bindings.get("timing") if spec.schedule.is_timed else None
    built_bounds = (
        (timing[0].evaluator().lower_bound().copy(), timing[0].evaluator().upper_bound().copy())
        if timing
        else None
    )
    config = dataclasses.replace(scenario.solver, name=solver_name)
    if solver_name != scenario.solver.name:
        config = dataclasses.replace(config, options={})  # options belong to their solver
    times, cpu, successes, result = [], [], [], None
    for k in range(repeats):
        if timing and k > 0:
            timing[0].evaluator().set_bounds(*built_bounds)
            if solver_name == "sqp":
                form.sqp_solver().refresh([timing[0]])
        t0, c0 = time.perf_counter(), time.process_time()
        result = solve(form, config)
        if spec.schedule.is_timed:
            result = snap_short_flights(form, config, result)
            result = lengthen_short_flights(form, config, result)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        plan = solution_vector_to_plan(form, result.z)
        successes.append(bool(result.success and is_feasible(check_plan(plan, spec))))
    return {
        "scenario": name,
        "solver": solver_name,
        "num_steps": len(spec.schedule.steps),
        "num_variables": form.prog.num_vars(),
        "num_constraint_rows": form.num_constraint_rows,
        "build_s": build_s,
        "repeats": repeats,
        "median_s": statistics.median(times),
        "min_s": min(times),
        "max_s": max(times),
        "times_s": times,
        "cpu_s": cpu,
        # CPU time of this process (other load on the machine inflates it less) [s].
        "cpu_median_s": statistics.median(cpu),
        "success": all(successes),
        "successes": sum(successes),
        "status": result.status,
        "cost": result.cost,
        "info": result.info,
        "spec": spec,
    }


# Issue 9's target for the 30-step plan with the default solver [s] (printed, not asserted).
WALK_LONG_TARGET_S = 0.15

COLUMNS = [
    ("scenario", "{}"),
    ("solver", "{}"),
    ("num_variables", "{:d}"),
    ("num_constraint_rows", "{:d}"),
    ("repeats", "{:d}"),
    ("median_s", "{:.4f}"),
    ("min_s", "{:.4f}"),
    ("max_s", "{:.4f}"),
    ("cpu_median_s", "{:.4f}"),
    ("success", "{}"),
    ("cost", "{:.6g}"),
]
HEADERS = {"num_variables": "vars", "num_constraint_rows": "rows"}


def print_table(rows: list[dict]) -> None:
    headers = [HEADERS.get(key, key) for key, _ in COLUMNS]
    cells = [
        [
            fmt.format(row[key]) if "error" not in row or key in ("scenario", "solver") else "-"
            for key, fmt in COLUMNS
        ]
        for row in rows
    ]
    widths = [
        max(len(h), *(len(c[i]) for c in cells)) if cells else len(h) for i, h in enumerate(headers)
    ]
    print("  ".join(h.ljust(w) for h, w in zip(headers, widths, strict=True)))
    print("  ".join("-" * w for w in widths))
    for row, cell in zip(rows, cells, strict=True):
        line = "  ".join(c.ljust(w) for c, w in zip(cell, widths, strict=True))
        if "error" in row:
            line += f"  error: {row['error']}"
        print(line)
    for row in rows:
        if row["scenario"] == "walk_long" and row["solver"] == "sqp" and "error" not in row:
            for key in ("median_s", "cpu_median_s"):
                met = "ok" if row[key] <= WALK_LONG_TARGET_S else "MISSED"
                print(f"walk_long (30 steps), sqp, {key} {row[key]:.3f} s: target <= 0.15 s {met}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--solvers",
        default=",".join(SOLVER_NAMES),
        help="comma-separated solver names (default: %(default)s)",
    )
    parser.add_argument(
        "--scenarios",
        default=None,
        help="comma-separated scenario files (stems in scenarios/ or paths); 'none' for the"
        " sweep only (default: every file not starting with sim_)",
    )
    parser.add_argument(
        "--steps",
        default="8,16,32,64",
        help="step counts of the walk_flat sweep; '' or 'none' to skip (default: %(default)s)",
    )
    parser.add_argument(
        "--repeats",
        type=int,
        default=None,
        help="timed solves per case (default: 5 for sqp, 3 for the others)",
    )
    parser.add_argument("--json", default=None, help="write the results to this JSON file")
    args = parser.parse_args(argv)

    solvers = _csv(args.solvers)
    unknown = [s for s in solvers if s not in SOLVER_NAMES]
    if unknown:
        parser.error(
            f"unknown solver(s) {', '.join(unknown)} (expected some of {', '.join(SOLVER_NAMES)})"
        )
    if args.repeats is not None and args.repeats < 1:
        parser.error("--repeats must be >= 1")
    try:
        steps = [int(s) for s in _csv(args.steps)]
    except ValueError:
        parser.error(f"--steps: expected comma-separated integers, got {args.steps!r}")
    try:
        cases = scenario_cases(args.scenarios) + sweep_cases(steps)
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2

    rows = []
    for name, scenario in cases:
        for solver_name in solvers:
            repeats = args.repeats or DEFAULT_REPEATS.get(solver_name, OTHER_REPEATS)
            try:
                row = bench_case(name, scenario, solver_name, repeats)
            except Exception as e:  # noqa: BLE001 - one failing case must not stop the run
                row = {"scenario": name, "solver": solver_name, "error": f"{type(e).__name__}: {e}"}
            rows.append(row)
            print(
                f"{name} / {solver_name}: "
                + (
                    f"median {row['median_s']:.4f} s over {row['repeats']}"
                    if "error" not in row
                    else row["error"]
                ),
                file=sys.stderr,
            )
    print_table(rows)
    if args.json:
        try:
            drake_version = importlib.metadata.version("drake")
        except importlib.metadata.PackageNotFoundError:
            drake_version = None
        data = {
            "python": platform.python_version(),
            "platform": platform.platform(),
            "drake": drake_version,
            "results": rows,
        }
        path = write_json(args.json, data)
        print(f"wrote {path}")
    return 0 if all(row.get("success") for row in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
