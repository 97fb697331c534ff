"""Programs of one sparsity pattern share their QP structure's indices: a structure
built `like` another takes its variable indices and patterns, and is then what reading
its own program gives, number for number; a program whose sparsity or row kinds differ
is read from scratch; the MPC of a plan with flights clones one structure per pattern
and its QPs give the same steps as structures read afresh."""

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.qp_patterns import _Pattern
from drake_locomotion.planning.qp_structure import QpStructure
from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.reactive.mpc_structures import _pattern
from drake_locomotion.reactive.qp_writer import _first_stage
from drake_locomotion.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

# What a structure holds, by attribute: its patterns and index maps, and its numbers.
STRUCTURE = (
    "n m m_lin eq_mask eq_rows ineq_rows _jac_is_eq _jac_rows _jac_cols JE JI H _h_offsets"
    " _quad_entries _aug_pairs _box_eq_diag _lin_ids _box_ids _lin_rows _lin_cols _lin_vals"
    " lin_lb lin_ub xl xu box_eq_ids box_eq_vals q const _cost_values _lc_ids _lc_off _lc_vals"
    " _lc_const _cost_rc _cost_pattern P _finite_lb _finite_ub _finite_xl _finite_xu"
).split()
ROWS = "width idx mask Q b lb ub Q_plus Q_minus".split()


def _assert_same(a, b, where: str) -> None:
    if isinstance(a, _Pattern):
        for k in ("nnz", "positions", "indptr", "indices", "shape"):
            _assert_same(getattr(a, k), getattr(b, k), f"{where}.{k}")
    elif sp.issparse(a):
        assert a.shape == b.shape and (a != b).nnz == 0, where
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True), where
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same(x, y, f"{where}[{i}]")
    else:
        assert a == b, where


def _assert_structures_equal(s: QpStructure, fresh: QpStructure) -> None:
    for k in STRUCTURE:
        _assert_same(getattr(s, k), getattr(fresh, k), k)
    for k in ROWS:
        _assert_same(getattr(s.quad, k), getattr(fresh.quad, k), f"quad.{k}")
    _assert_same([i for _b, i in s._costs], [i for _b, i in fresh._costs], "cost ids")


def _program(a: np.ndarray, center: float, equality_bound: float = 1.0):
    """min |x - center|² s.t. a x = 1 (or <= 1), x0 x1 <= 2, 0 <= x <= 3."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(3, "x")
    prog.AddQuadraticCost(np.eye(3), -center * np.ones(3), x, is_convex=True)
    prog.AddLinearConstraint(a[None, :], [1.0], [equality_bound], x)
    prog.AddQuadraticConstraint(
        np.array([[0.0, 1.0], [1.0, 0.0]]), np.zeros(2), -np.inf, 2.0, x[:2]
    )
    prog.AddBoundingBoxConstraint(0.0, 3.0, x)
    return prog


def test_a_structure_like_another_reads_its_own_numbers():
    template = QpStructure(_program(np.array([1.0, 2.0, 3.0]), 0.5))
    prog = _program(np.array([2.0, -1.0, 0.5]), 1.5)
    s = QpStructure(prog, like=template)
    assert s.cloned
    _assert_structures_equal(s, QpStructure(prog))
    assert s.H is not template.H and s.H.indices is template.H.indices  # shared indices
    np.testing.assert_array_equal(s.lin_ub, [1.0])  # its own numbers
    np.testing.assert_array_equal(s.A_lin.toarray(), [[2.0, -1.0, 0.5]])


@pytest.mark.parametrize(
    "a, bound",
    [
        (np.array([1.0, 0.0, 3.0]), 1.0),  # another linear sparsity (a zero dropped)
        (np.array([1.0, 2.0, 3.0]), 2.0),  # an equality row become an inequality
    ],
)
def test_a_structure_of_another_pattern_is_read_from_scratch(a, bound):
    template = QpStructure(_program(np.array([1.0, 2.0, 3.0]), 0.5))
    prog = _program(a, 1.5, bound)
    s = QpStructure(prog, like=template)
    assert not s.cloned
    _assert_structures_equal(s, QpStructure(prog))


@pytest.fixture(scope="module")
def jump_mpc():
    scenario = load_scenario(SCENARIOS / "jump_slope.yaml")
    return Mpc(scenario, plan_long_term(scenario).plan)


def test_a_plan_with_flights_clones_one_structure_per_pattern(jump_mpc):
    """jump_slope: every key whose pattern was built before is a clone (the horizons
    that differ only in their pair of feet), equal to its program read afresh, with
    the same quadratic rows' keys (the dual warm start's map)."""
    patterns = {_pattern(key) for key in jump_mpc._cache}
    clones = [f for f in jump_mpc._cache.values() if f.sqp_solver().structure.cloned]
    assert len(patterns) < len(jump_mpc._cache)
    assert len(clones) == len(jump_mpc._cache) - len(patterns)
    for form in clones:
        _assert_structures_equal(form.sqp_solver().structure, QpStructure(form.prog))
        keys = jump_mpc._quad_row_keys(form)
        template = form.__dict__.pop("_pattern_of")
        del form._quad_row_keys
        try:
            assert jump_mpc._quad_row_keys(form) == keys
        finally:
            form._pattern_of, form._quad_row_keys = template, keys


def test_a_clone_takes_the_real_time_acceptance_arrays_of_its_template(jump_mpc):
    """The horizon tolerances and first-stage rows a clone takes from its template at
    the prebuild are what its own program gives."""
    opts = jump_mpc.solver.sqp
    clones = [f for f in jump_mpc._cache.values() if f.sqp_solver().structure.cloned]
    assert clones
    for form in clones:
        solver = form.sqp_solver()
        assert solver._lifted is not None and solver._stage_cache is not None
        fresh = SqpSolver(form.prog)
        fresh.set_lifted_rows(solver._lifted_bindings)
        np.testing.assert_array_equal(
            solver._horizon_tolerances(opts), fresh._horizon_tolerances(opts)
        )
        stage = _first_stage(form)
        np.testing.assert_array_equal(solver._stage_mask(stage), fresh._stage_mask(stage))


def test_a_cloned_structure_solves_to_the_same_step(jump_mpc):
    """The first QP of a few cloned structures, at their build-time guess: the same
    step and multipliers, to the bit, as a solver on the program read afresh."""
    opts = jump_mpc.solver.sqp
    clones = [f for f in jump_mpc._cache.values() if f.sqp_solver().structure.cloned]
    for form in clones[:: max(1, len(clones) // 4)]:
        z0 = form.prog.GetInitialGuess(form.decision_variables)
        results = []
        for solver in (form.sqp_solver(), SqpSolver(form.prog)):
            solver.delta_init = form.sqp_solver().delta_init
            solver.condensed_kkt = form.sqp_solver().condensed_kkt
            qp = solver._first_qp(z0, opts)
            results.append(solver._qp(opts, *qp, "hard"))
        (d, y, z, zb, status, _), (d2, y2, z2, zb2, status2, _) = results
        assert status == status2 == "solved"
        for u, v in ((d, d2), (y, y2), (z, z2), (zb, zb2)):
            np.testing.assert_array_equal(u, v)
