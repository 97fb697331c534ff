"""Bad input, every class of it, in every app: one `error:` line on stderr naming the file
and the field, exit code 2, no traceback, nothing solved and nothing written.

The apps run in-process (their `main(argv)`, with the planner replaced by one that fails
the test if it is ever called, so every case is caught at load time) and, for a few
cases, as real processes. A failed plan is the other ending: exit code 1 and one line
naming the violated constraint family and by how much.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys

import pytest
from bad_input_cases import APPS, CASES, DIRECTORY, Case
from helpers import ROOT, WALK_FLAT

from drake_locomotion.planning.check import TOLERANCE
from drake_locomotion.planning.solve import DEFAULT_OPTIONS
from drake_locomotion.planning.solver_options import (
    IPOPT_OPTIONS,
    SNOPT_OPTIONS,
    SolverOptionError,
    ipopt_options_from_the_bundled_ipopt,
    normalize_solver_options,
)
from drake_locomotion.scenario import (
    _LIMITS,
    Scenario,
    ScenarioError,
    load_scenario,
)


def _load_app(name: str):
    spec = importlib.util.spec_from_file_location(f"app_{name}", ROOT / "apps" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def apps():
    return {name: _load_app(name) for name in APPS}


PARAMS = [(app, case) for case, c in CASES.items() for app in c.apps]


def _arguments(case: Case, tmp_path) -> list[str]:
    """The app's arguments for `case`; writes its scenario file into tmp_path."""
    scenario_file = tmp_path / "bad.yaml"
    if case.text is DIRECTORY:
        scenario_file.mkdir()
    elif case.text is None:
        scenario_file.write_text("placeholder: {}\n")  # for the cases that need a file there
        scenario_file = WALK_FLAT
    elif isinstance(case.text, bytes):
        scenario_file.write_bytes(case.text)
    else:
        scenario_file.write_text(case.text)
    args = ["--scenario_file", str(scenario_file), "--no_figures"]
    if "--output_dir" not in case.args:
        args += ["--output_dir", str(tmp_path / "out")]
    return args + [a.replace("{tmp}", str(tmp_path)) for a in case.args]


def _no_solving(*args, **kwargs):
    raise AssertionError("bad input reached the planner")


def _check_error_line(stderr: str, words) -> str:
    assert "Traceback" not in stderr, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    line = lines[0]
    assert line.startswith("error: "), line
    for word in words:
        assert word in line, (word, line)
    return line


def test_there_are_enough_cases_of_each_class():
    assert len(CASES) >= 40
    assert len(PARAMS) >= 80


@pytest.mark.parametrize(("app", "case"), PARAMS, ids=[f"{a}:{c}" for a, c in PARAMS])
def test_bad_input_is_one_error_line_and_exit_code_2(
    app, case, apps, tmp_path, capsys, monkeypatch
):
    c = CASES[case]
    module = apps[app]
    monkeypatch.setattr(module, "plan_long_term", _no_solving)
    monkeypatch.chdir(tmp_path)
    argv = _arguments(c, tmp_path)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(SystemExit) as exit_info:
        module.main(argv)
    assert exit_info.value.code == 2
    out = capsys.readouterr()
    _check_error_line(out.err, c.words)
    assert "Traceback" not in out.out
    # Nothing written, not even a probe file or an empty output directory.
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


@pytest.mark.parametrize("case", ["binary_png", "push_nan", "summary_unwritable"])
@pytest.mark.parametrize("app", APPS)
def test_bad_input_from_the_command_line(app, case, tmp_path):
    """The same through a real process: what a user sees."""
    c = CASES[case]
    done = subprocess.run(
        [sys.executable, str(ROOT / "apps" / f"{app}.py"), *_arguments(c, tmp_path)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert done.returncode == 2, (done.returncode, done.stdout, done.stderr)
    _check_error_line(done.stderr, c.words)
    assert not (tmp_path / "out").exists()


def _failing_plan_args(tmp_path) -> list[str]:
    # Two SQP iterations stop walk_flat short of feasibility (the support line, Eq. 13).
    return [
        "--scenario_file",
        str(WALK_FLAT),
        "--no_figures",
        "--output_dir",
        str(tmp_path / "out"),
        "--scenario_text",
        "{solver: {name: sqp, sqp: {max_iterations: 2}}}",
    ]


@pytest.mark.parametrize("app", APPS)
def test_a_failed_plan_names_the_violated_family_and_exits_1(app, apps, tmp_path, capsys):
    module = apps[app]
    code = module.main(_failing_plan_args(tmp_path))
    assert code == 1
    line = _check_error_line(
        capsys.readouterr().err, ["walk_flat.yaml", "long-term plan failed", "sqp"]
    )
    # Each family named is one the check reports beyond its tolerance, with its amount.
    scenario = load_scenario(WALK_FLAT, scenario_text="{solver: {sqp: {max_iterations: 2}}}")
    from drake_locomotion.planning.long_term import plan_long_term

    res = plan_long_term(scenario)
    violated = {f: v for f, v in res.violations.items() if v > TOLERANCE}
    assert violated, "the case no longer fails: pick another"
    for family in violated:
        assert f"{family} violated by" in line, (family, line)
    for family in set(res.violations) - set(violated):
        assert family not in line


def test_every_number_in_the_tree_has_a_range_with_its_unit():
    """Every numeric field (or list of numbers) of every dataclass declares its range,
    and every default lies inside it."""
    import dataclasses
    import typing

    def numeric(t) -> bool:
        while typing.get_origin(t) is list:
            t = typing.get_args(t)[0]
        return t in (int, float)

    def dataclasses_in(cls, seen):
        if cls in seen:
            return
        seen.add(cls)
        for t in typing.get_type_hints(cls).values():
            for arg in (t, *typing.get_args(t)):
                if dataclasses.is_dataclass(arg):
                    dataclasses_in(arg, seen)

    classes: set = set()
    dataclasses_in(Scenario, classes)
    missing = [
        f"{cls.__name__}.{name}"
        for cls in classes
        for name, t in typing.get_type_hints(cls).items()
        if numeric(t) and name not in _LIMITS.get(cls, {})
    ]
    assert not missing, missing
    load_scenario()  # the defaults lie inside every range (validate_scenario checks)


def test_defaults_of_the_drake_solvers_pass_their_own_option_check():
    for solver, options in DEFAULT_OPTIONS.items():
        assert normalize_solver_options(solver, options) == options


def test_options_are_converted_to_what_the_solver_takes():
    out = normalize_solver_options("ipopt", {"tol": 1, "max_iter": 1e4, "mehrotra_algorithm": True})
    assert out == {"tol": 1.0, "max_iter": 10000, "mehrotra_algorithm": "yes"}
    assert isinstance(out["tol"], float) and isinstance(out["max_iter"], int)
    out = normalize_solver_options(
        "snopt", {"major  ITERATIONS limit": 50, "Hessian": "Limited Memory"}
    )
    assert out == {"Major iterations limit": 50, "Hessian": "limited memory"}
    with pytest.raises(SolverOptionError, match="given twice"):
        normalize_solver_options(
            "snopt", {"Major iterations limit": 5, "major iterations limit": 6}
        )
    # Through the scenario: the loaded options are the converted ones.
    s = load_scenario(
        WALK_FLAT, scenario_text="{solver: {name: snopt, options: {major iterations limit: 7}}}"
    )
    assert s.solver.options == {"Major iterations limit": 7}
    with pytest.raises(ScenarioError, match="solver.options.tol"):
        load_scenario(WALK_FLAT, scenario_text="{solver: {name: ipopt, options: {tol: .inf}}}")


def test_the_ipopt_table_is_the_bundled_ipopts():
    """IPOPT_OPTIONS lists exactly the options the bundled IPOPT documents, with their
    kinds, ranges and settings (except the two narrowed settings)."""
    live = ipopt_options_from_the_bundled_ipopt()
    narrowed = {"linear_solver", "hessian_approximation"}
    assert set(live) == set(IPOPT_OPTIONS)
    assert {k: v for k, v in live.items() if k not in narrowed} == {
        k: v for k, v in IPOPT_OPTIONS.items() if k not in narrowed
    }
    for name in narrowed:
        assert set(IPOPT_OPTIONS[name][1]) < set(live[name][1])


_SNOPT_PROBE = """
import json, sys
from pydrake.solvers import MathematicalProgram, SnoptSolver, SolverOptions
bad = []
for name, value in json.loads(sys.argv[1]):
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2)
    prog.AddCost(x[0] ** 2 + x[1] ** 2)
    prog.AddConstraint(x[0] * x[1] >= 1)
    options = SolverOptions()
    options.SetOption(SnoptSolver.id(), name, value)
    try:
        SnoptSolver().Solve(prog, [1.0, 1.0], options)
    except Exception as e:
        bad.append(name)
with open(sys.argv[2], "w") as f:
    json.dump(bad, f)
"""


def test_every_snopt_option_in_the_table_is_accepted_by_the_bundled_snopt(tmp_path):
    """Each name of SNOPT_OPTIONS, with a value of its kind inside its range, is set
    without error by Drake's SNOPT (which raises on a name it does not know), and a
    made-up name is refused."""
    import json

    from pydrake.solvers import SnoptSolver

    from drake_locomotion.planning.solver_options import Interval

    if not SnoptSolver().available():
        pytest.skip("no SNOPT in this Drake")
    probes = []
    for name, (kind, spec) in SNOPT_OPTIONS.items():
        if kind in ("real", "integer"):
            interval = Interval.parse(spec)
            candidates = (0.5, 1e-3, 1.0, 2.0) if kind == "real" else (1, 0, 2)
            probes.append([name, next(v for v in candidates if v in interval)])
        elif kind == "string":
            probes += [[name, choice] for choice in spec]
        elif kind == "keyword":
            probes.append([name, ""])
        else:
            probes.append([name, str(tmp_path / "snopt_print.txt")])
    probes.append(["Major bogus limit", 3])
    result = tmp_path / "rejected.json"
    subprocess.run(
        [sys.executable, "-c", _SNOPT_PROBE, json.dumps(probes), str(result)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    assert json.loads(result.read_text()) == ["Major bogus limit"]
    # Nothing was left in the working directory but the print file and the result.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rejected.json", "snopt_print.txt"]


def test_an_optional_number_takes_an_integer_and_refuses_text():
    """An Optional[float] field (none in the tree today) reads YAML's 0 as a number, as
    Drake's yaml_load_typed does, and still refuses text or a boolean."""
    import typing

    from drake_locomotion.scenario.fields import _check_node

    schema = typing.Optional[float]  # noqa: UP045 (the loader reads typing.Union)
    for value in (0, 2, 0.5, None):
        _check_node(value, schema, "robot.x")
    for value in ("0.5", True):
        with pytest.raises(ScenarioError, match="robot.x"):
            _check_node(value, schema, "robot.x")
