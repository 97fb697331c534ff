"""The CasADi transcription of benchmarks/casadi_bench.py is the project's program: the
same variable bounds, objective and rows (per family, at points where rows of every
family are violated) on several scenario variants, the row counts the formulation
documents, and the same optimum on walk_flat. Skipped
without casadi (an optional extra, `pip install 'drake_locomotion[bench]'`). Nothing is
timed here."""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import replace

import numpy as np
import pytest
from helpers import ROOT, SCENARIOS, WALK_FLAT
from pydrake.solvers import BoundingBoxConstraint, Constraint

from drake_locomotion.planning.check import TOLERANCE, check_plan
from drake_locomotion.planning.formulation import (
    build_program,
    initial_guess,
    solution_vector_to_plan,
)
from drake_locomotion.planning.problem import long_term_spec
from drake_locomotion.scenario import load_scenario


def _bench_module():
    """benchmarks/casadi_bench.py as a module (benchmarks/ is not a package)."""
    if "casadi_bench" not in sys.modules:
        spec = importlib.util.spec_from_file_location(
            "casadi_bench", ROOT / "benchmarks" / "casadi_bench.py"
        )
        module = importlib.util.module_from_spec(spec)
        sys.modules["casadi_bench"] = module  # its dataclasses look their module up
        spec.loader.exec_module(module)
    return sys.modules["casadi_bench"]


def _casadi_case(path, scenario_text="{}", half_width=None):
    """(bench module, formulation, CasADi program) of a scenario's long-term program,
    with the support line's strip half-width `half_width` [m] if given."""
    pytest.importorskip("casadi")
    cb = _bench_module()
    spec = long_term_spec(load_scenario(path, scenario_text=scenario_text))
    if half_width is not None:
        spec = replace(spec, support_line_half_width=half_width)
    form = build_program(spec)
    return cb, form, cb.casadi_program(spec, form)


@pytest.fixture(scope="module")
def walk_flat_casadi():
    return _casadi_case(WALK_FLAT)


# Scenarios that between them use every family and branch of the transcription: a
# heading off the x axis and a start off the origin (step-length base, rotated boxes),
# vertical and horizontal obstacles, slope and step terrain, aerial phases, a point
# (biped) support without the support line, and the support line exactly (half-width 0,
# equalities) on a step whose pairs straddle the edge (a constant nonzero rise).
PROGRAM_CASES = [
    ("walk_flat.yaml", "{}", None),
    ("walk_flat.yaml", "{task: {start: [0.3, -0.2], target: [1.8, 1.1]}}", None),
    ("obstacle_target.yaml", "{}", None),
    ("duck_under.yaml", "{}", None),
    ("jump_slope.yaml", "{}", None),
    ("step_transition.yaml", "{}", None),
    ("step_transition.yaml", "{}", 0.0),
    ("biped_walk.yaml", "{}", None),
]


def _drake_cost(prog, z):
    return sum(float(prog.EvalBinding(b, z)[0]) for b in prog.GetAllCosts())


def _drake_family_slacks(form, z):
    """Per constraint family of the Drake program (bounding boxes left out), each row's
    signed slack at z, max(lb - g, g - ub), as casadi_bench.family_slacks gives them."""
    out = {}
    for name, bindings in form.bindings.items():
        for b in bindings:
            e = b.evaluator()
            if not isinstance(e, Constraint) or isinstance(e, BoundingBoxConstraint):
                continue
            value = form.prog.EvalBinding(b, z)
            slack = np.maximum(e.lower_bound() - value, value - e.upper_bound())
            out[name] = np.concatenate([out.get(name, []), slack])
    return out


def _drake_variable_bounds(form):
    """The intersection of all of the Drake program's bounding boxes, per variable."""
    prog = form.prog
    lb = np.full(prog.num_vars(), -np.inf)
    ub = np.full(prog.num_vars(), np.inf)
    for b in prog.bounding_box_constraints():
        ids = np.asarray(prog.FindDecisionVariableIndices(b.variables()))
        lb[ids] = np.maximum(lb[ids], b.evaluator().lower_bound())
        ub[ids] = np.minimum(ub[ids], b.evaluator().upper_bound())
    return lb, ub


@pytest.mark.parametrize("file, scenario_text, half_width", PROGRAM_CASES)
def test_casadi_program_is_the_project_program(file, scenario_text, half_width):
    """The same variable bounds; the same objective and, per constraint family, the same
    rows (their signed slacks, as multisets) at points around the initial guess where
    rows of every family are violated."""
    cb, form, program = _casadi_case(SCENARIOS / file, scenario_text, half_width)
    lb, ub = _drake_variable_bounds(form)
    np.testing.assert_array_equal(program.lbx, lb)
    np.testing.assert_array_equal(program.ubx, ub)
    z0 = initial_guess(form)
    x = form.x
    # Noise per variable: ~scale [m], [m/s] on c, ċ, p^f; 300 scale [m/s²] on c̈ and
    # 30 scale on μ, μ⁺ and Δz, so that at the largest scale the friction rows are
    # violated too.
    spread = np.ones(z0.size)
    spread[x.ia(0, 0) : x.ia(0, 0) + x.a.size] = 300.0
    spread[x.imu(0, 0) :] = 30.0
    rng = np.random.default_rng(0)
    for scale in (0.0, 1e-3, 3e-2):
        z = z0 + scale * spread * rng.standard_normal(z0.size)
        np.testing.assert_allclose(cb.objective(program, z), _drake_cost(form.prog, z), rtol=1e-12)
        drake = _drake_family_slacks(form, z)
        casadi = cb.family_slacks(program, z)
        assert sorted(casadi) == sorted(drake)
        for name in drake:
            np.testing.assert_allclose(
                np.sort(casadi[name]), np.sort(drake[name]), rtol=1e-9, atol=1e-12, err_msg=name
            )
            if scale == 3e-2:
                assert drake[name].max() > 1e-6, name  # the comparison saw violated rows


@pytest.mark.parametrize(
    "file, half_width",
    [("walk_flat.yaml", None), ("step_transition.yaml", 0.0), ("biped_walk.yaml", None)],
)
def test_casadi_rows_per_family_follow_the_formulation(file, half_width):
    """Per stance interval: 6 moment rows (μ and μ⁺), 8 CoP-box rows (4 at each end) and,
    for a pair support, 4 support-line rows (2 equalities when the half-width is 0); one
    support-line rise row per step."""
    _cb, form, program = _casadi_case(SCENARIOS / file, "{}", half_width)
    x, spec = form.x, form.spec
    M = len(x.moment_intervals)
    assert M > 0 and x.mu_end.shape == x.mu.shape == (M, 3) and x.dz.shape == (x.num_steps,)
    lines = np.linalg.norm(spec.support_lines, axis=1)
    paired = sum(lines[j] > 0 for _, j in x.moment_intervals)
    per_end = 1 if spec.support_line_half_width == 0 else 2
    rows = program.rows_per_family
    assert rows["moment_definition"] == 6 * M
    assert rows["cop_box_eq12"] == 8 * M
    assert rows.get("support_line_eq13", 0) == 2 * per_end * paired
    assert rows["support_line_rise"] == x.num_steps
    assert program.z.shape[0] == x.num_vars == form.prog.num_vars()


def test_casadi_optimum_equals_the_project_optimum_on_walk_flat(walk_flat_casadi, walk_flat_solves):
    """IPOPT on the CasADi program and the project's sqp on its own program, from the
    same initial guess, reach the same optimum: cost within 1e-5, CoM path and
    footholds within 1e-5 m; the CasADi optimum passes the project's check_plan."""
    cb, form, program = walk_flat_casadi
    project = walk_flat_solves("sqp")
    assert project.result.success
    sol = cb.solve_casadi(cb.ipopt_solver(program), program, initial_guess(form))
    assert sol.success, sol.status
    np.testing.assert_allclose(sol.cost, project.result.cost, atol=1e-5)
    plan = solution_vector_to_plan(form, sol.z)
    np.testing.assert_allclose(plan.com_position, project.plan.com_position, atol=1e-5)
    np.testing.assert_allclose(plan.footholds, project.plan.footholds, atol=1e-5)
    violations = check_plan(plan, form.spec)
    assert max(violations.values()) <= TOLERANCE, violations


def test_bench_without_casadi_fails_with_one_line(monkeypatch, capsys):
    cb = _bench_module()
    monkeypatch.setattr(cb, "ca", None)
    assert cb.main(["--repeat", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: casadi is not installed") and "\n" not in err
