"""Robustness sweeps (apps/sweep.py, drake_locomotion/sweep/): a tiny sweep on a
LocalCluster of 2 workers records every case, a crashing one included; a resumed sweep
runs only the missing cases; a case's summary from the sweep is the one of running it
alone; a case over its time is recorded as timed out; a bad sweep file gets the
one-line error."""

from __future__ import annotations

import importlib.util
import json
import math

import numpy as np
import pytest
from helpers import ROOT

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.sweep.cases import expand_cases, push_entry
from drake_locomotion.sweep.runner import (
    deterministic_summary,
    evaluate_case,
    run_case,
)
from drake_locomotion.sweep.spec import SweepError, load_sweep
from drake_locomotion.systems.perturbation import resolve_push

WALK_FLAT = ROOT / "scenarios" / "walk_flat.yaml"
# A 3-step walk to (0.6, 0) with one lateral push; its second axis gives one case a
# push window that ends before it starts: a valid scenario whose run raises.
TINY = f"""
tiny:
  base:
    scenario_file: {WALK_FLAT}
    scenario_text: "{{gait: {{segments: [{{kind: walking_trot, steps: 3, stance_duration: 0.5}}]}},
      task: {{target: [0.6, 0.0]}}, simulation: {{time_limit: 3.0, pushes: [{{time_window:
      [0.5, 0.8], acceleration: [0.0, 0.3, 0.0]}}]}}}}"
  axes:
    - path: simulation.pushes[0].time_window
      name: window
      vectors: [[0.5, 0.8], [0.6, 0.9], [0.8, 1.1]]
  case_timeout: 120
"""


def load_app(name: str):
    spec = importlib.util.spec_from_file_location(f"app_{name}", ROOT / "apps" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def client():
    from drake_locomotion.sweep.runner import close_client, open_client

    c = open_client(workers=2)
    yield c
    close_client(c)


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory, client):
    """The tiny sweep run once through apps/sweep.py on the 2-worker LocalCluster:
    (sweep file, output dir, exit code, rows)."""
    path, out, code = _run_tiny(tmp_path_factory.mktemp("sweep"), client)
    rows = _rows(out)
    return path, out, code, rows


def _run_tiny(root, client):
    """Writes the tiny sweep under `root` and runs it through apps/sweep.py on `client`'s
    cluster: (sweep file, output dir, exit code)."""
    path = root / "tiny.yaml"
    path.write_text(TINY)
    out = root / "out"
    code = load_app("sweep").main(
        [
            "--sweep_file",
            str(path),
            "--output_dir",
            str(out),
            "--scheduler",
            client.scheduler.address,
            "--no_progress",
        ]
    )
    return path, out, code


def _rows(out):
    """Every row of the sweep's results.csv, in the order written."""
    from drake_locomotion.sweep.results import _decode, _read_records

    return _decode(_read_records(out / "results.csv"))


@pytest.mark.slow
def test_tiny_sweep_records_every_case(tiny_sweep, client):
    path, out, code, rows = tiny_sweep
    assert code == 0
    assert len(client.nthreads()) == 2
    by_case = {r["case"]: r for r in rows}
    assert sorted(by_case) == ["c0000", "c0001", "c0002"]
    assert [by_case[c]["status"] for c in sorted(by_case)] == ["ok", "ok", "ok"]
    # A small push: the runs reach the target.
    assert by_case["c0000"]["success"] and by_case["c0001"]["success"]
    assert by_case["c0000"]["final_position_error"] < 0.05
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cases"] == 3 and summary["statuses"] == {"ok": 3}
    assert "apps/simulate.py" in summary["worst_cases"][0]["rerun"]
    for name in ("distributions.png",):
        assert (out / name).stat().st_size > 0
    # Three cases share one planning input: some worker planned once and reused it.
    assert any(r["plan_cached"] for r in rows)


def _inject_crash():
    """In a worker process: the run of the case whose push starts at 0.8 s raises."""
    from drake_locomotion.sweep import runner

    real = getattr(runner, "_real_run_case", runner.run_case)
    runner._real_run_case = real

    def crashing(scenario, plan):
        if scenario.simulation.pushes[0].time_window[0] == 0.8:
            raise RuntimeError("injected crash in the run")
        return real(scenario, plan)

    runner.run_case = crashing


def _remove_crash():
    from drake_locomotion.sweep import runner

    runner.run_case = getattr(runner, "_real_run_case", runner.run_case)


@pytest.mark.slow
def test_a_crashing_case_is_recorded_and_the_sweep_completes(tmp_path, client):
    """A case whose run raises (injected into the workers: a valid scenario does not
    crash) gets a row with its error; the others still run."""
    client.run(_inject_crash)
    try:
        _path, out, code = _run_tiny(tmp_path, client)
    finally:
        client.run(_remove_crash)
    assert code == 0
    by_case = {r["case"]: r for r in _rows(out)}
    assert sorted(by_case) == ["c0000", "c0001", "c0002"]
    crash = by_case["c0002"]
    assert crash["status"] == "error" and not crash["success"]
    assert "injected crash" in crash["error"]
    assert [by_case[c]["status"] for c in ("c0000", "c0001")] == ["ok", "ok"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["statuses"] == {"ok": 2, "error": 1}
    assert summary["worst_cases"][0]["case"] == "c0002"


@pytest.mark.slow
def test_summary_from_the_sweep_equals_running_the_case_alone(tiny_sweep):
    path, out, code, rows = tiny_sweep
    ok = [r for r in rows if r["status"] == "ok"]
    row = next((r for r in ok if r["plan_cached"]), ok[0])
    case = next(c for c in expand_cases(load_sweep(path)[0]) if c.key == row["key"])
    scenario = case.load()
    alone = run_case(scenario, plan_long_term(scenario).plan)["summary"]
    from_sweep = json.loads(row["summary_json"])
    assert deterministic_summary(from_sweep) == deterministic_summary(alone)
    assert row["final_position_error"] == alone["final_position_error"]


@pytest.mark.slow
def test_a_resumed_sweep_runs_only_the_missing_cases(tiny_sweep, client, capsys):
    path, out, code, rows = tiny_sweep
    results = out / "results.csv"
    lines = results.read_text().splitlines(keepends=True)
    # Drop c0001's row, and leave a row cut mid-write at the end (a crash while writing).
    kept = [line for line in lines if not line.startswith("c0001,")]
    assert len(kept) == len(lines) - 1
    results.write_text("".join(kept) + lines[-1][: len(lines[-1]) // 2])
    capsys.readouterr()
    code = load_app("sweep").main(
        [
            "--sweep_file",
            str(path),
            "--output_dir",
            str(out),
            "--scheduler",
            client.scheduler.address,
            "--no_progress",
        ]
    )
    assert code == 0
    assert "2 with results, 1 to run" in capsys.readouterr().out
    after = _rows(out)
    assert sorted(r["case"] for r in after) == ["c0000", "c0001", "c0002"]
    before = {r["case"]: r for r in rows}
    for r in after:
        if r["case"] != "c0001":
            assert r == before[r["case"]]
    rerun = next(r for r in after if r["case"] == "c0001")
    assert rerun["status"] == "ok"
    assert deterministic_summary(json.loads(rerun["summary_json"])) == deterministic_summary(
        json.loads(before["c0001"]["summary_json"])
    )


def test_a_case_over_its_time_is_recorded_as_timed_out(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    case = expand_cases(load_sweep(path)[0])[0]
    # 10 ms: less than the long-term solve alone takes (0.5 s was once longer than the
    # whole case, and on a quiet machine the case finished within it).
    outcome = evaluate_case(case, timeout=0.01)
    assert outcome["status"] == "timeout", outcome
    assert "case_timeout" in outcome["error"]
    assert outcome["wall_time_s"] < 30.0


def test_push_window_is_on_the_nominal_step_clock(tmp_path):
    """The sweep's push at phase 0 of step k covers exactly the window the scenario's
    own `steps: [k]` push gets from the long-term plan's step starts."""
    from drake_locomotion.scenario import Push, load_scenario
    from drake_locomotion.sweep.spec import SweepPush

    scenario = load_scenario(WALK_FLAT)
    plan = plan_long_term(scenario).plan
    for step in (0, 2, 7, 9):
        entry = push_entry(
            SweepPush(magnitude=0.6, direction_deg=135.0, step=step, phase=0.0, duration=0.5),
            scenario,
        )
        window = resolve_push(Push(steps=[step]), plan.step_start_times(), 0.5)
        np.testing.assert_allclose(entry["time_window"], [window.t0, window.t1], atol=1e-9)
    entry = push_entry(
        SweepPush(magnitude=0.6, direction_deg=135.0, step=2, phase=0.5, duration=0.2), scenario
    )
    a = np.array(entry["acceleration"])
    np.testing.assert_allclose(np.linalg.norm(a), 0.6, atol=1e-8)
    np.testing.assert_allclose(math.degrees(math.atan2(a[1], a[0])), 135.0, atol=1e-6)
    assert a[2] == 0.0
    np.testing.assert_allclose(np.diff(entry["time_window"]), 0.2, atol=1e-9)


def test_random_sweep_is_reproducible_from_its_seed(tmp_path):
    text = f"""
r:
  base: {{scenario_file: {WALK_FLAT}}}
  push: {{step: 1}}
  mode: random
  samples: 6
  seed: SEED
  axes:
    - {{path: push.magnitude, distribution: {{kind: uniform, low: 0.3, high: 1.5}}}}
    - {{path: push.direction_deg, values: [0, 90, 180, 270]}}
    - {{path: task.target, vectors: [[2.0, 0.0], [2.0, 0.2]]}}
"""
    path = tmp_path / "r.yaml"

    def texts(seed):
        path.write_text(text.replace("SEED", str(seed)))
        return [c.scenario_text for c in expand_cases(load_sweep(path)[0])]

    assert texts(3) == texts(3)
    assert texts(3) != texts(4)
    path.write_text(text.replace("SEED", "3"))
    for case in expand_cases(load_sweep(path)[0]):
        scenario = case.load()
        assert 0.3 <= case.parameters["push.magnitude"] < 1.5
        assert scenario.task.target == case.parameters["task.target"]
        (push,) = scenario.simulation.pushes
        np.testing.assert_allclose(
            np.linalg.norm(push.acceleration), case.parameters["push.magnitude"], atol=1e-8
        )


BAD_SWEEPS = {
    "malformed": ("s: {base: [", "malformed YAML"),
    "unknown_field": ("s: {base: {scenario_file: F}, axis: []}", "axis: unknown field"),
    "wrong_type": ("s: {base: {scenario_file: F}, samples: many}", "samples: expected an integer"),
    "unknown_path": (
        "s: {base: {scenario_file: F}, axes: [{path: terrain.slop, values: [1]}]}",
        "axes[0].path",
    ),
    "push_without_push": (
        "s: {base: {scenario_file: F}, axes: [{path: push.magnitude, values: [1]}]}",
        "has no push",
    ),
    "string_field_numbers": (
        "s: {base: {scenario_file: F}, axes: [{path: solver.name, values: [1]}]}",
        "give choices",
    ),
    "grid_distribution": (
        "s: {base: {scenario_file: F}, axes: [{path: terrain.slope_angle_deg, distribution:"
        " {kind: uniform}}]}",
        "use mode: random",
    ),
    "bad_value": (
        "s: {base: {scenario_file: F}, axes: [{path: simulation.plant, choices: [wheels]}]}",
        "simulation.plant",
    ),
    "no_base_file": ("s: {base: {scenario_file: nowhere.yaml}}", "no such scenario file"),
}


@pytest.mark.parametrize("kind", sorted(BAD_SWEEPS))
def test_a_bad_sweep_file_gets_a_one_line_error(kind, tmp_path, capsys):
    text, expected = BAD_SWEEPS[kind]
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace("scenario_file: F", f"scenario_file: {WALK_FLAT}"))
    with pytest.raises(SystemExit) as exit_info:
        load_app("sweep").main(["--sweep_file", str(path), "--output_dir", str(tmp_path / "out")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"error: {path}"), err[0]
    assert expected in err[0], err[0]
    assert not (tmp_path / "out").exists()


def test_load_sweep_names_the_sweep(tmp_path):
    path = tmp_path / "two.yaml"
    path.write_text(
        f"a: {{base: {{scenario_file: {WALK_FLAT}}}}}\nb:"
        f" {{base: {{scenario_file: {WALK_FLAT}}}}}\n"
    )
    with pytest.raises(SweepError, match="pick one with --sweep_name"):
        load_sweep(path)
    assert load_sweep(path, "b")[1] == "b"


SWEEP_FILES = sorted((ROOT / "scenarios" / "sweeps").glob("*.yaml"))


@pytest.mark.parametrize("path", SWEEP_FILES, ids=[p.stem for p in SWEEP_FILES])
def test_the_push_sweeps_expand_into_valid_scenarios(path):
    """Every case of the shipped push sweeps is a valid scenario with the one push the
    sweep asks for: 1x-5x the paper's 0.3 m/s², within step 2 on the nominal clock."""
    sweep, _ = load_sweep(path)
    cases = expand_cases(sweep)
    assert len({c.key for c in cases}) == len(cases)
    directions = {c.parameters["push.direction_deg"] for c in cases}
    (axis,) = [a for a in sweep.axes if a.path == "push.direction_deg"]
    assert directions == {float(v) for v in axis.values}
    assert len(directions) >= 6  # directions all around the robot
    for case in cases:
        scenario = case.load()
        assert scenario.simulation.plant == case.plant
        (push,) = scenario.simulation.pushes
        magnitude = float(np.linalg.norm(push.acceleration))
        assert 0.3 - 1e-9 <= magnitude <= 1.5 + 1e-9
        t0, t1 = push.time_window
        duration = case.parameters.get("push.duration", sweep.push.duration)
        assert 1.0 - 1e-9 <= t0 < 1.5 and t1 - t0 == pytest.approx(duration)
