"""The elastic QP's cheaper paths: its matrices written into fixed arrays (the same QP
as scipy's construction, array for array), the elastic QP with slacks on the rows the
last one relaxed (the elastic QP's solution where its certificate holds, the full
elastic QP where it does not), and the warm start's last foothold moved toward the
plan's by at most a distance."""

from dataclasses import replace

import numpy as np
import scipy.sparse as sp
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning import qp_solvers
from drake_locomotion.planning.elastic_known_rows import known_rows_qp
from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.reactive.warm_footholds import reseeded_last_foothold
from drake_locomotion.scenario import SqpOptions


def _random_pattern(rng, rows, cols, density):
    A = sp.random(rows, cols, density=density, format="csc", random_state=rng)
    A.sort_indices()
    return A


def test_the_elastic_assembly_hands_over_scipys_elastic_qp_array_for_array():
    rng = np.random.default_rng(3)
    n, mE, mI = 12, 4, 9
    P = _random_pattern(rng, n, n, 0.3)
    P = (P + P.T + sp.identity(n)).tocsc()
    JE, JI = _random_pattern(rng, mE, n, 0.4), _random_pattern(rng, mI, n, 0.4)
    for E in (qp_solvers.slack_columns(mI), qp_solvers.slack_columns(mI, [1, 5], [1, 0], [1, 1])):
        assembly = qp_solvers._ElasticAssembly(E)
        for k in range(3):  # new numbers in the same pattern objects, as the QP path does
            P.data[:] = rng.normal(size=P.nnz)
            JE.data[:] = rng.normal(size=JE.nnz)
            JI.data[:] = rng.normal(size=JI.nnz)
            c, xl, xu = rng.normal(size=n), -rng.random(n), rng.random(n)
            weight = 10.0 * (k + 1)
            reference = qp_solvers._elastic(P, c, JE, JI, xl, xu, E, weight)
            mine = assembly(P, c, JE, JI, xl, xu, weight)
            assert assembly.exact
            for a, b in zip(mine, reference):
                if sp.issparse(b):
                    assert qp_solvers._same(a, b)
                else:
                    assert np.array_equal(a, b)


def _box_and_two_rows():
    """min ||x - (2, 2)||² with x ∈ [-1, 1]² and the rows x0 + x1 >= 3 (out of reach:
    the elastic QP relaxes it) and x0 - x1 <= 0.5 (feasible)."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticErrorCost(np.eye(2), np.array([2.0, 2.0]), x)
    prog.AddBoundingBoxConstraint(-1.0, 1.0, x)
    far = prog.AddLinearConstraint(np.array([[1.0, 1.0]]), [3.0], [np.inf], x)
    near = prog.AddLinearConstraint(np.array([[1.0, -1.0]]), [-np.inf], [0.5], x)
    return prog, far, near


def _elastic_inputs(solver, z0, opts):
    data, *qp = solver._first_qp(z0, opts)
    return (solver.structure.H.matrix(data), *qp)


def test_the_known_rows_qp_is_the_elastic_qps_solution_where_its_certificate_holds():
    """With x0 <= 0 as well, the far row's slack (priced at 100) pulls x0 against that
    row harder than the price: the elastic QP relaxes both rows. Slacks on the far row
    alone give a feasible QP whose x0 <= 0 multiplier exceeds the price: refused."""
    prog, far, _near = _box_and_two_rows()
    x = prog.decision_variables()
    tight = prog.AddLinearConstraint(np.array([[1.0, 0.0]]), [-np.inf], [0.0], x)
    solver = SqpSolver(prog)
    opts = SqpOptions(hessian="projected", elastic_weight=100.0)
    qp = _elastic_inputs(solver, np.zeros(2), opts)
    full = solver._backend("piqp", 1e-8, "elastic")
    d, *_rest = full.solve(*qp, 100.0)
    S = solver.structure
    position = {int(r): i for i, r in enumerate(S.ineq_rows)}
    relaxed = solver._relaxed_rows(full)
    both = sorted(S.rows_of(far).tolist() + S.rows_of(tight).tolist())
    assert sorted(relaxed.tolist()) == both
    # Slacks on the rows the elastic QP relaxed: the same step and slacks.
    solver._known_rows = (S, np.array([position[r] for r in both]))
    out = known_rows_qp(solver, "piqp", 1e-8, qp, 100.0)
    assert out is not None
    np.testing.assert_allclose(out[0], d, atol=1e-6)
    np.testing.assert_allclose(out[-1].slack.sum(), full.slack.sum(), atol=1e-6)
    # On the far row alone: solved, but the certificate fails.
    solver._known_rows = (S, np.array([position[int(r)] for r in S.rows_of(far)]))
    assert known_rows_qp(solver, "piqp", 1e-8, qp, 100.0) is None
    alone = [b for k, b in solver._backends.items() if k[2] == "known" and b.slacks.shape[1] == 2]
    assert alone and alone[0].slack.size == 2  # it solved (the QP is feasible)


def test_the_sqp_with_known_rows_takes_the_elastic_sqps_steps():
    prog, far, _near = _box_and_two_rows()
    opts = SqpOptions(max_iterations=4, hessian="projected", real_time=True, elastic_weight=100.0)
    z0 = np.array([0.2, -0.3])
    plain = SqpSolver(prog).solve(z0, replace(opts, elastic_known_rows=False))
    known = SqpSolver(prog)
    out = known.solve(z0, replace(opts, elastic_known_rows=True))
    assert (
        plain.info["elastic_steps"] >= 2
        and out.info["elastic_steps"] == plain.info["elastic_steps"]
    )
    np.testing.assert_allclose(out.z, plain.z, atol=1e-6)
    assert out.info["relaxed_rows"] == known.structure.rows_of(far).tolist()
    assert [k for k in known._backends if k[2] == "known"]  # the smaller QP answered


def test_the_last_foothold_moves_toward_the_plans_by_at_most_the_distance():
    iterate = np.array([1.0, 2.0, 0.1])
    planned = np.array([1.6, 2.8, 0.0])  # 1.0 m away in x-y
    assert np.array_equal(reseeded_last_foothold(iterate, planned, None), planned)
    assert np.array_equal(reseeded_last_foothold(iterate, planned, 1.5), planned)
    moved = reseeded_last_foothold(iterate, planned, 0.25)
    np.testing.assert_allclose(np.hypot(*(moved - iterate)[:2]), 0.25)
    np.testing.assert_allclose(moved[:2], iterate[:2] + 0.25 * np.array([0.6, 0.8]))
    assert reseeded_last_foothold(iterate, planned, 0.0)[:2].tolist() == iterate[:2].tolist()
