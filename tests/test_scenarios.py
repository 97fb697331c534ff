"""Every scenario file loads; bad input to apps/plan.py is one `error:` line on stderr
with exit code 2; a good run writes the summary JSON."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT, SCENARIOS, WALK_FLAT

from drake_locomotion.planning.check import TOLERANCE
from drake_locomotion.planning.plan import load_plan
from drake_locomotion.scenario import (
    Scenario,
    ScenarioError,
    load_scenario,
    scenario_names,
)

APP = ROOT / "apps" / "plan.py"
SCENARIO_FILES = sorted(SCENARIOS.glob("*.yaml"))
NAMED = [(path, name) for path in SCENARIO_FILES for name in scenario_names(path)]


def test_there_are_scenario_files():
    assert {"walk_flat.yaml", "walk_long.yaml"} <= {p.name for p in SCENARIO_FILES}


@pytest.mark.parametrize("path, name", NAMED, ids=[f"{p.stem}:{n}" for p, n in NAMED])
def test_every_named_scenario_loads(path, name):
    scenario = load_scenario(path, name)
    assert isinstance(scenario, Scenario)
    assert scenario.robot.mass > 0
    assert sum(seg.steps for seg in scenario.gait.segments) >= 1


def test_defaults_load_and_overrides_apply():
    assert isinstance(load_scenario(), Scenario)
    s = load_scenario(WALK_FLAT, scenario_text="{robot: {mass: 55.0}}", solver_name="ipopt")
    np.testing.assert_allclose(s.robot.mass, 55.0)
    assert s.solver.name == "ipopt"
    with pytest.raises(ScenarioError, match="robot.mass"):
        load_scenario(WALK_FLAT, scenario_text="{robot: {mass: heavy}}")


def _run(args, cwd) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(APP), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
    )


WALK = (
    "walk:\n  gait:\n    segments:\n      - {kind: walking_trot, steps: 8, stance_duration: 0.5}\n"
)

# name -> (file text or None for walk_flat.yaml, extra arguments, words the message names)
BAD_INPUTS = {
    "malformed_yaml": ("walk: {gait: [unclosed\n", [], ["bad.yaml", "malformed YAML"]),
    "unknown_field": (WALK + "  robot: {wingspan: 2.0}\n", [], ["bad.yaml", "robot.wingspan"]),
    "wrong_type": (WALK + "  robot: {mass: heavy}\n", [], ["bad.yaml", "robot.mass"]),
    "unknown_solver_flag": (
        None,
        ["--solver", "knitro"],
        ["walk_flat.yaml", "solver.name", "knitro"],
    ),
    "unknown_solver_file": (
        WALK + "  solver: {name: knitro}\n",
        [],
        ["bad.yaml", "solver.name", "knitro"],
    ),
    "unreachable_target": (
        WALK + "  task: {start: [0.0, 0.0], target: [20.0, 0.0]}\n",
        [],
        ["bad.yaml", "task.target"],
    ),
    "start_in_obstacle": (
        WALK + "  obstacles:\n    - {kind: vertical, center: [0.05, 0.0], radius: 0.2}\n",
        [],
        ["bad.yaml", "task.start", "obstacles[0]"],
    ),
    # The sqp options are data too: an unknown one is bad input, not a crash.
    "unknown_sqp_option": (
        WALK + "  solver: {name: sqp, sqp: {max_iteratons: 5}}\n",
        [],
        ["bad.yaml", "max_iteratons"],
    ),
    # A negative proximal weight would make the elastic QP nonconvex.
    "negative_elastic_proximal": (
        WALK + "  mpc: {solver: {name: sqp, sqp: {real_time_elastic_proximal: -1.0}}}\n",
        [],
        ["bad.yaml", "real_time_elastic_proximal"],
    ),
    # A settled slack is one that moved by a fraction of itself: 1.5 would settle any.
    "elastic_settled_out_of_range": (
        WALK + "  mpc: {solver: {name: sqp, sqp: {real_time_elastic_settled: 1.5}}}\n",
        [],
        ["bad.yaml", "real_time_elastic_settled"],
    ),
    # PIQP's own limit is 200: a larger one would never stop a QP sooner.
    "hard_qp_iterations_out_of_range": (
        WALK + "  mpc: {solver: {name: sqp, sqp: {real_time_hard_qp_iterations: 0}}}\n",
        [],
        ["bad.yaml", "real_time_hard_qp_iterations"],
    ),
    # The elastic steps before a carried iterate are counted: a negative count is none.
    "elastic_carry_negative": (
        WALK + "  mpc: {solver: {name: sqp, sqp: {real_time_elastic_carry: -1}}}\n",
        [],
        ["bad.yaml", "real_time_elastic_carry"],
    ),
    # A fraction of the l1 price: above 1 no multiplier of the elastic QP reaches it.
    "elastic_predict_out_of_range": (
        WALK + "  mpc: {solver: {name: sqp, sqp: {real_time_elastic_predict: 1.5}}}\n",
        [],
        ["bad.yaml", "real_time_elastic_predict"],
    ),
    # A switch: a number is not one.
    "elastic_carry_after_failure_not_bool": (
        WALK + "  mpc: {solver: {name: sqp, sqp: {real_time_elastic_carry_after_failure: 2}}}\n",
        [],
        ["bad.yaml", "real_time_elastic_carry_after_failure"],
    ),
    "missing_file": ("", ["--scenario_file", "nowhere.yaml"], ["nowhere.yaml"]),
    "unknown_scenario_name": (
        None,
        ["--scenario_name", "run_fast"],
        ["walk_flat.yaml", "run_fast"],
    ),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input_is_one_error_line_and_exit_code_2(case, tmp_path):
    text, extra, words = BAD_INPUTS[case]
    if text is None:
        scenario_file = WALK_FLAT
    else:
        scenario_file = tmp_path / "bad.yaml"
        scenario_file.write_text(text)
    args = [
        "--scenario_file",
        str(scenario_file),
        "--no_figures",
        "--output_dir",
        str(tmp_path / "out"),
    ]
    out = _run([*args, *extra], tmp_path)
    assert out.returncode == 2, (out.returncode, out.stdout, out.stderr)
    assert "Traceback" not in out.stderr + out.stdout, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith("error:"), lines[0]
    for word in words:
        assert word in lines[0], (word, lines[0])
    # Nothing was planned or written.
    assert not (tmp_path / "out" / "plan.npz").exists()


SUMMARY_KEYS = {
    "solver",
    "success",
    "solve_time_s",
    "num_variables",
    "num_constraints",
    "cost",
    "com_height_min",
    "com_height_max",
    "lateral_sway_max",
    "cop_offset_max",
    "final_position_error",
    "final_velocity_error",
    "max_violation",
}


def test_good_run_writes_the_summary_json(tmp_path):
    summary_path = tmp_path / "summary" / "walk_flat.json"
    out_dir = tmp_path / "out"
    out = _run(
        [
            "--scenario_file",
            str(WALK_FLAT),
            "--summary_json",
            str(summary_path),
            "--output_dir",
            str(out_dir),
            "--no_figures",
        ],
        tmp_path,
    )
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stderr
    summary = json.loads(summary_path.read_text())
    assert SUMMARY_KEYS <= set(summary), SUMMARY_KEYS - set(summary)
    assert summary["solver"] == "sqp"
    assert summary["success"] is True
    assert isinstance(summary["max_violation"], dict)
    assert {"dynamics", "cop_box_eq12", "final_boxes_eq18_19"} <= set(summary["max_violation"])
    assert max(summary["max_violation"].values()) <= TOLERANCE
    assert summary["num_variables"] > 0 and summary["num_constraints"] > summary["num_variables"]
    assert 0.520 <= summary["com_height_min"] <= summary["com_height_max"] <= 0.564
    assert summary["final_position_error"] < 0.01
    assert summary["solve_time_s"] > 0
    # Whole files only: no temporary left beside the summary or the plan.
    leftovers = [p.name for p in Path(tmp_path).rglob("*") if ".tmp" in p.name]
    assert not leftovers, leftovers
    plan = load_plan(out_dir / "plan.npz")
    np.testing.assert_allclose(plan.com_position[-1, :2], [2.0, 0.0], atol=0.01)
    # Nothing was written outside the output directories.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "summary"]


def test_exponent_floats_without_a_dot_are_numbers(tmp_path):
    # YAML 1.1 (PyYAML's default) reads 1e-6 as a string; the loader reads it as 1e-6.
    path = tmp_path / "s.yaml"
    path.write_text(
        "s:\n  solver: {name: sqp, sqp: {qp_tolerance: 1e-6}}\n  planner: {sample_interval: 5e-2}\n"
    )
    scenario = load_scenario(path)
    assert scenario.solver.sqp.qp_tolerance == 1e-6
    assert scenario.planner.sample_interval == 0.05


def test_naming_another_solver_drops_the_old_solvers_options(tmp_path):
    # IPOPT options in the file must not reach SNOPT when --solver names SNOPT.
    path = tmp_path / "s.yaml"
    path.write_text("s:\n  solver: {name: ipopt, options: {tol: 1.0e-7}}\n")
    scenario = load_scenario(path, solver_name="snopt")
    assert scenario.solver.name == "snopt"
    assert scenario.solver.options == {}
    same = load_scenario(path, solver_name="ipopt")
    assert same.solver.options["tol"] == 1e-7
    # The sqp options are typed and stay with sqp.
    full = load_scenario(SCENARIOS / "examples.yaml", "OneOfEverything")
    assert full.solver.sqp.max_iterations == 60
    assert full.mpc.solver.sqp.max_iterations == 5
