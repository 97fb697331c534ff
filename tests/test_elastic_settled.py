"""The settled elastic stop (`SqpOptions.real_time_elastic_settled`): in real-time mode an
elastic step that relaxes the previous elastic step's rows by the same slacks has
settled the rows' infeasibility, and its iterate is judged by the real-time test; an
elastic step that vanished leaves the elastic problem's least-violation point, judged
the same way instead of a failure."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning.formulation import solution_vector_to_plan
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import SqpOptions, load_scenario
from drake_locomotion.simulation import run

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _row_out_of_reach(curved: bool = True):
    """min ||x||² s.t. x1 >= 1 with the bound x1 <= 0.95 (no linearization holds the row:
    the least violation leaves it 0.05 off) and, when `curved`, x2² = 4 (Newton's steps
    from x2 = 1.9 reach it to 1e-2, then 7e-6)."""
    prog = MathematicalProgram()
    n = 3 if curved else 2
    x = prog.NewContinuousVariables(n, "x")
    prog.AddQuadraticCost(np.eye(n), np.zeros(n), x, is_convex=True)
    prog.AddLinearConstraint(np.eye(n)[1:2], [1.0], [np.inf], x)
    prog.AddBoundingBoxConstraint(-3.0, 0.95, x[1:2])
    if curved:
        prog.AddQuadraticConstraint(2 * np.eye(1), np.zeros(1), 4.0, 4.0, x[2:])
    return prog


OPTIONS = SqpOptions(
    max_iterations=8, real_time=True, hessian="projected", real_time_elastic_settled=0.1
)


def test_a_settled_elastic_step_is_judged_and_holds_the_curved_row():
    """The first elastic step (from the infeasible hard QP) and the second (from the
    relaxed iterate) relax the same row by the same 0.05: the second iterate is judged,
    and accepted with the row at its least violation (x1 at its bound), x0 at the cost's
    minimum and x2² = 4 within the horizon tolerance after two Newton steps. Off, the
    iterations go on until the elastic step vanishes (locally infeasible, a failure)."""
    prog = _row_out_of_reach()
    z0, stage = np.array([0.5, 0.5, 1.9]), np.array([0])
    solver = SqpSolver(prog)
    out = solver.solve(z0, OPTIONS, first_stage=stage)
    assert out.success and out.status == "real-time iterate", out.status
    assert out.info["elastic_settled"] == "settled"
    assert out.info["iterations"] == out.info["elastic_steps"] == 2
    assert abs(out.z[1] - 0.95) < 1e-6
    assert abs(out.z[0]) < 1e-6
    assert abs(out.z[2] ** 2 - 4.0) < OPTIONS.real_time_horizon_tolerance
    off = solver.solve(z0, replace(OPTIONS, real_time_elastic_settled=0.0), first_stage=stage)
    assert not off.success and "locally infeasible" in off.status
    assert off.info["iterations"] > out.info["iterations"]
    # The settled iterate is still judged: x2² = 4 within 1e-7 fails it after 2 steps,
    # and the stop comes at the step that vanishes, where x2² = 4 holds.
    strict = replace(OPTIONS, real_time_horizon_tolerance=1e-7)
    late = solver.solve(z0, strict, first_stage=stage)
    assert late.info["iterations"] > out.info["iterations"]
    if late.success:
        assert abs(late.z[2] ** 2 - 4.0) <= 1e-7


def test_a_vanished_elastic_step_leaves_the_least_violation_point():
    """Without the curved row the first elastic step reaches the least-violation point
    (x1 = 0.95, x0 = 0) and the second vanishes: with the option that point is judged by
    the real-time test (the first stage, x0, holds) and applied; off it is a failure.
    A row of the first stage left violated is not accepted."""
    prog = _row_out_of_reach(curved=False)
    z0, stage = np.array([0.5, 0.5]), np.array([0])
    solver = SqpSolver(prog)
    out = solver.solve(z0, OPTIONS, first_stage=stage)
    assert out.success, out.status
    assert out.info["elastic_settled"] in ("settled", "vanished")
    np.testing.assert_allclose(out.z, [0.0, 0.95], atol=1e-6)
    off = solver.solve(z0, replace(OPTIONS, real_time_elastic_settled=0.0), first_stage=stage)
    assert not off.success and "locally infeasible" in off.status
    # x1 in the first stage: its row 0.05 off fails real_time_tolerance.
    assert not solver.solve(z0, OPTIONS, first_stage=np.array([1])).success


def test_the_settled_test_needs_the_same_rows_and_the_same_slacks():
    solver = SqpSolver(_row_out_of_reach())
    solver._last_relaxed, solver._last_slack = np.array([3, 7]), np.array([0.10, 0.02])
    same = (np.array([3, 7]), np.array([0.105, 0.0195]))
    assert solver._settled_elastic(same, 0.1)[0]
    assert not solver._settled_elastic(same, 0.01)[0]
    assert not solver._settled_elastic((np.array([3]), np.array([0.1])), 0.1)[0]
    assert not solver._settled_elastic(None, 0.1)[0]
    rows, slacks = solver._settled_elastic(None, 0.1)[1]
    np.testing.assert_array_equal(rows, [3, 7])
    np.testing.assert_array_equal(slacks, [0.10, 0.02])


@pytest.fixture(scope="module")
def settled_run():
    """Point-mass push_recovery_3x with the option; per solve that stopped on a settled
    elastic step, checked right after it (the structure's numbers are that period's):
    the first stage's largest violation, whether the relaxed rows are Eq. (10)'s and
    past the first stage, and the first-sample acceleration with and without the option
    (the same solve from the same warm start, at its iteration limit)."""
    text = (
        "{mpc: {solver: {sqp: {real_time_elastic_settled: 0.1, real_time_elastic_carry: 0,"
        " real_time_elastic_proximal: 0, real_time_elastic_predict: 0,"
        " real_time_elastic_exit_step: false, prebuild_elastic: false}}}}"
    )
    scenario = load_scenario(SCENARIOS / "push_recovery_3x.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    original = SqpSolver.solve
    stops = []

    def solve(self, z0, options=None, multipliers=None, first_stage=None, qp_mode="hard"):
        z0 = np.array(z0, dtype=float)
        duals = None if multipliers is None else np.array(multipliers, dtype=float)
        out = original(self, z0, options, multipliers, first_stage, qp_mode)
        if not out.info.get("elastic_settled"):
            return out
        form = next(f for f in mpc._cache.values() if f.sqp_solver() is self)
        S = self.structure
        stage = self._stage_mask(first_stage)
        rows = np.concatenate([S.rows_of(b) for b in form.bindings["step_length_eq10"]])
        relaxed = np.asarray(out.info["relaxed_rows"], dtype=np.int64)
        off = replace(options, real_time_elastic_settled=0.0)
        main = original(self, z0, off, duals, first_stage, qp_mode)
        stops.append(
            {
                "stage_violation": float(S.violation(out.z)[stage].max(initial=0.0)),
                "tolerance": options.real_time_tolerance,
                "eq10_only": bool(relaxed.size and np.all(np.isin(relaxed, rows))),
                "past_stage": not bool(np.any(stage[relaxed])),
                "main_success": main.success,
                "acceleration": solution_vector_to_plan(form, out.z, {}).com_acceleration[0],
                "main_acceleration": solution_vector_to_plan(form, main.z, {}).com_acceleration[0],
            }
        )
        return out

    SqpSolver.solve = solve
    try:
        result = run(scenario, plan, mpc=mpc, progress=False)
    finally:
        SqpSolver.solve = original
    return result, stops


@pytest.mark.slow
def test_settled_periods_hold_the_applied_stage_and_relax_only_eq10(settled_run):
    """push_recovery_3x reaches its target with 0 failed periods; every period stopped
    on a settled elastic step holds its first stage's rows (the applied sample's
    contact, friction, CoP and leg rows) within real_time_tolerance, relaxes only Eq.
    (10)'s step-length rows and only past the first stage, and applies a first-sample
    acceleration within 0.2 m/s² of the one the same solve applies without the option
    (at its iteration limit)."""
    result, stops = settled_run
    assert result.success and result.mpc_failures == 0
    assert len(stops) >= 4
    for stop in stops:
        assert stop["stage_violation"] <= stop["tolerance"]
        assert stop["eq10_only"] and stop["past_stage"]
        assert stop["main_success"]
        gap = np.max(np.abs(stop["acceleration"] - stop["main_acceleration"]))
        assert gap <= 0.2, gap


def test_a_hard_qp_at_its_real_time_iteration_limit_is_followed_by_the_elastic_qp():
    """min ||x - (2, 0)||² s.t. x0 <= 1: with real_time_hard_qp_iterations 1 every hard
    QP stops at PIQP's limit (near-infeasible, as far as the SQP knows) and the QP with
    slacks follows; the rows being feasible, its slacks relax nothing (an exact penalty)
    and its iterate is the hard QP's: x = (1, 0), the row held at its bound. The
    converged mode keeps PIQP's own limit."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticCost(2 * np.eye(2), np.array([-4.0, 0.0]), x, is_convex=True)
    prog.AddLinearConstraint(np.array([[1.0, 0.0]]), [-np.inf], [1.0], x)
    options = SqpOptions(max_iterations=3, real_time=True, real_time_hard_qp_iterations=1)
    solver = SqpSolver(prog)
    z0 = np.array([0.0, 0.5])
    capped = solver.solve(z0, options)
    assert capped.success, capped.status
    assert capped.info["elastic_steps"] == capped.info["iterations"] >= 1
    assert capped.info["relaxed_rows"] == []
    np.testing.assert_allclose(capped.z, [1.0, 0.0], atol=1e-6)
    plain = solver.solve(z0, replace(options, real_time_hard_qp_iterations=200))
    assert plain.success and plain.info["elastic_steps"] == 0
    np.testing.assert_allclose(plain.z, capped.z, atol=1e-6)
    converged = solver.solve(z0, replace(options, real_time=False, max_iterations=10))
    assert converged.success and converged.info["elastic_steps"] == 0
