"""The real-time acceptance test beyond the first stage: lifted rows (the MPC's moment
definitions) within their own tolerance, and iterates after a soft step or after two
elastic steps in a row judged by the real-time test instead of iterating on."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from helpers import spy_mpc_sqp_options, two_squares
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.reactive.qp_writer import LIFTED_FAMILIES, _flatten
from drake_locomotion.scenario import SqpOptions, load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _two_squares():
    """x0² = 1 and x1² = 4 (`helpers.two_squares`)."""
    return two_squares()


def test_lifted_rows_hold_within_their_own_horizon_tolerance():
    prog, second = _two_squares()
    options = SqpOptions(
        max_iterations=1, real_time=True, hessian="projected", real_time_lifted_tolerance=0.3
    )
    z0, stage = np.array([1.0, 1.7]), np.array([0])
    plain = SqpSolver(prog).solve(z0, options, first_stage=stage)
    residual = plain.z[1] ** 2 - 4.0
    assert options.real_time_horizon_tolerance < residual < options.real_time_lifted_tolerance
    assert not plain.success  # every row past the stage within 0.1
    lifted = SqpSolver(prog)
    lifted.set_lifted_rows([second])
    out = lifted.solve(z0, options, first_stage=stage)
    assert out.success and out.status == "real-time iterate", out.status
    np.testing.assert_array_equal(out.z, plain.z)
    tight = lifted.solve(z0, replace(options, real_time_lifted_tolerance=0.05), first_stage=stage)
    assert not tight.success
    # A lifted row in the first stage holds within real_time_tolerance like any other.
    staged = lifted.solve(z0, options, first_stage=np.array([1]))
    assert not staged.success


def _row_out_of_reach():
    """min ||x||² s.t. x1 >= 1 with the bound x1 <= 0.95 (no linearization holds the
    row; the least violation leaves it 0.05 off, within real_time_horizon_tolerance) and
    x2² = 4, which Newton's steps from x2 = 1.9 reach to 1e-2, then 5e-6."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(3, "x")
    prog.AddQuadraticCost(np.eye(3), np.zeros(3), x, is_convex=True)
    row = prog.AddLinearConstraint(np.array([[0.0, 1.0, 0.0]]), [1.0], [np.inf], x)
    prog.AddBoundingBoxConstraint(-3.0, 0.95, x[1:2])
    prog.AddQuadraticConstraint(2 * np.eye(1), np.zeros(1), 4.0, 4.0, x[2:])
    return prog, row


@pytest.mark.parametrize("soft", [True, False])
def test_an_iterate_after_relaxed_rows_is_judged_by_the_real_time_test(soft):
    """With the row soft, the iterate after the soft QP's step is accepted at once; with
    no soft rows and real_time_accept_repeated_elastic, after the second elastic step in
    a row (the first proves the rows infeasible from the hard QP, the second from the
    relaxed iterate). With the options off the iterations go on until the elastic step
    vanishes (locally infeasible)."""
    prog, row = _row_out_of_reach()
    options = SqpOptions(
        max_iterations=8,
        real_time=True,
        hessian="projected",
        real_time_accept_soft=True,  # both off by default
        real_time_accept_repeated_elastic=True,
    )
    z0, stage = np.array([0.5, 0.5, 1.9]), np.array([0])
    solver = SqpSolver(prog)
    if soft:
        solver.set_soft_rows([row])
    out = solver.solve(z0, options, first_stage=stage)
    assert out.success and out.status == "real-time iterate", out.status
    assert out.info["iterations"] == (1 if soft else 2)
    assert out.info["relaxed_rows"] == solver.structure.rows_of(row).tolist()
    np.testing.assert_allclose(out.z[:2], [0.0, 0.95], atol=1e-6)
    assert abs(out.z[2] ** 2 - 4.0) < options.real_time_horizon_tolerance
    off = replace(options, real_time_accept_soft=False, real_time_accept_repeated_elastic=False)
    slow = solver.solve(z0, off, first_stage=stage)
    assert slow.info["iterations"] > out.info["iterations"]
    assert not slow.success and "locally infeasible" in slow.status


def test_after_a_soft_step_the_lifted_rows_hold_within_the_soft_lifted_tolerance():
    """real_time_soft_lifted_tolerance: the iterate right after a soft step (the row
    out of reach relaxed) is accepted with the lifted row x2² = 4 past the first stage
    left at Newton's error from x2 = 1.7, 0.1066 (above real_time_lifted_tolerance 0.1,
    below 0.3); at 0.05 it is refused and the next step's iterate (x2² = 4 within 1e-3)
    taken. Neither a lifted row in the first stage, nor the iterate after a regular
    step, gets the wider tolerance."""
    prog, row = _row_out_of_reach()
    lifted_row = prog.quadratic_constraints()[0]
    options = SqpOptions(
        max_iterations=8, real_time=True, hessian="projected", real_time_soft_lifted_tolerance=0.3
    )
    z0, stage = np.array([0.5, 0.5, 1.7]), np.array([0])
    solver = SqpSolver(prog)
    solver.set_soft_rows([row])
    solver.set_lifted_rows([lifted_row])
    out = solver.solve(z0, options, first_stage=stage)
    assert out.success and out.status == "real-time iterate", out.status
    assert out.info["iterations"] == 1
    assert out.info["relaxed_rows"] == solver.structure.rows_of(row).tolist()
    residual = out.z[2] ** 2 - 4.0
    assert options.real_time_lifted_tolerance < residual < 0.3
    np.testing.assert_allclose(out.z[:2], [0.0, 0.95], atol=1e-6)
    tight = replace(options, real_time_soft_lifted_tolerance=0.05)
    tight = solver.solve(z0, tight, first_stage=stage)
    assert tight.success and tight.info["iterations"] == 2
    assert abs(tight.z[2] ** 2 - 4.0) < options.real_time_tolerance
    # The lifted row in the first stage: within real_time_tolerance, as any stage row.
    staged = solver.solve(z0, options, first_stage=np.array([2]))
    assert staged.info["iterations"] >= 2
    assert abs(staged.z[2] ** 2 - 4.0) <= options.real_time_tolerance
    # A regular step (no row out of reach) leaves the same residual and is refused.
    squares, second = _two_squares()
    regular = SqpSolver(squares)
    regular.set_lifted_rows([second])
    one = replace(options, max_iterations=1)
    plain = regular.solve(np.array([1.0, 1.7]), one, first_stage=np.array([0]))
    assert plain.z[1] ** 2 - 4.0 > options.real_time_lifted_tolerance
    assert not plain.success


def test_an_iterate_after_an_elastic_step_that_left_the_violation_is_judged():
    """With real_time_accept_stalled_elastic the iterate after an elastic step that
    lowered the largest violation by less than a tenth (the row out of reach stays 0.05
    off) is judged by the real-time test: accepted once x2² = 4 holds within the
    horizon tolerance, before the iterations without the option end (the elastic step
    vanishes: locally infeasible). An iterate that fails the test is not accepted."""
    prog, row = _row_out_of_reach()
    options = SqpOptions(
        max_iterations=8,
        real_time=True,
        hessian="projected",
        real_time_accept_stalled_elastic=True,
    )
    z0, stage = np.array([0.5, 0.5, 1.9]), np.array([0])
    solver = SqpSolver(prog)
    out = solver.solve(z0, options, first_stage=stage)
    assert out.success and out.status == "real-time iterate", out.status
    assert out.info["elastic_steps"] == out.info["iterations"] >= 2
    assert abs(out.z[1] - 0.95) < 1e-6
    assert abs(out.z[2] ** 2 - 4.0) < options.real_time_horizon_tolerance
    off = solver.solve(
        z0, replace(options, real_time_accept_stalled_elastic=False), first_stage=stage
    )
    assert not off.success and "locally infeasible" in off.status
    assert off.info["iterations"] > out.info["iterations"]
    # Every row past the stage within 0.04: the stalled iterate (0.05 off) fails it.
    strict = replace(options, real_time_horizon_tolerance=0.04)
    assert not solver.solve(z0, strict, first_stage=stage).success


@pytest.fixture(scope="module")
def obstacle_mpc():
    scenario = load_scenario(SCENARIOS / "obstacle_dead_ahead.yaml")
    return Mpc(scenario, plan_long_term(scenario).plan)


def test_the_mpc_names_its_moment_definitions_lifted(obstacle_mpc):
    """In every MPC program (with obstacle rows, and walking) the moment definitions are
    lifted rows, held past the first stage within real_time_lifted_tolerance; every
    other row keeps real_time_horizon_tolerance."""
    walking = load_scenario(SCENARIOS / "walk_flat.yaml")
    walking_mpc = Mpc(walking, plan_long_term(walking).plan)
    for mpc in (obstacle_mpc, walking_mpc):
        opts = replace(mpc.scenario.mpc.solver.sqp, real_time_lifted_tolerance=0.3)
        for form in mpc._cache.values():
            solver = form.sqp_solver()
            expected = list(_flatten([form.bindings.get(f) or [] for f in LIFTED_FAMILIES]))
            assert expected and solver._lifted_bindings == expected
            tol = solver._horizon_tolerances(opts)
            rows = np.concatenate([solver.structure.rows_of(b) for b in expected])
            lifted = np.zeros(tol.size, dtype=bool)
            lifted[rows] = True
            assert np.all(tol[lifted] == 0.3)
            assert np.all(tol[~lifted] == opts.real_time_horizon_tolerance)


def test_the_condensed_kkt_solver_gives_the_plain_ldlt_step(obstacle_mpc):
    """In the programs with obstacle rows the hard QP's PIQP runs the LDLᵀ with
    condensed inequality rows (the elastic QP the plain one); on every prebuilt
    obstacle_dead_ahead structure, at its build-time guess, its step and multipliers are
    the plain LDLᵀ's within 1e-6."""
    import piqp

    opts = obstacle_mpc.solver.sqp
    compared = 0
    for form in obstacle_mpc._cache.values():
        solver = form.sqp_solver()
        qp = solver._first_qp(form.prog.GetInitialGuess(form.decision_variables), opts)
        d, y, z, *_ = solver._qp(opts, *qp, "hard")
        backend = solver._backends[("piqp", 1e-8, "hard", True)]
        assert backend.solver.settings.kkt_solver == piqp.KKTSolver.sparse_ldlt_cond
        assert solver._backend("piqp", 1e-8, "elastic", True).solver.settings.kkt_solver == (
            piqp.KKTSolver.sparse_ldlt
        )
        plain = SqpSolver(form.prog)
        plain.delta_init = solver.delta_init
        d0, y0, z0, *_ = plain._qp(replace(opts, condensed_kkt=False), *qp, "hard")
        assert plain._backends[("piqp", 1e-8, "hard", False)].solver.settings.kkt_solver == (
            piqp.KKTSolver.sparse_ldlt
        )
        assert (d is None) == (d0 is None)
        if d is None:  # this guess's linearization is infeasible: nothing to compare
            continue
        np.testing.assert_allclose(d, d0, atol=1e-6 * (1.0 + np.abs(d0).max()))
        np.testing.assert_allclose(y, y0, atol=1e-6 * (1.0 + np.abs(y0).max()))
        np.testing.assert_allclose(z, z0, atol=1e-6 * (1.0 + np.abs(z0).max()))
        compared += 1
    assert compared >= len(obstacle_mpc._cache) // 2
    walking = SqpSolver(next(iter(obstacle_mpc._cache.values())).prog)
    assert walking._backend("piqp", 1e-8, "hard").solver.settings.kkt_solver == (
        piqp.KKTSolver.sparse_ldlt
    )


@pytest.mark.parametrize("rho", [1.0, 10.0])
def test_a_proximal_elastic_step_is_the_prox_point_and_is_judged(rho):
    """With real_time_elastic_proximal ρ the elastic QP adds ½ ρ ||z + d - z₀||²: its
    step from the warm start z₀ = (0.5, 0.5, 1.9) leaves the row out of reach at its
    least violation (x1 at its bound 0.95), moves x0 only to the prox point of ½ x0²,
    x0 = z₀ - z₀ / (1 + δ + ρ), and the iterate is judged by the real-time test at once
    (x2² = 4 within the horizon tolerance after one Newton step). Without it the
    iterations go on until the elastic step vanishes (locally infeasible)."""
    prog, _ = _row_out_of_reach()
    options = SqpOptions(
        max_iterations=8, real_time=True, hessian="projected", real_time_elastic_proximal=rho
    )
    z0, stage = np.array([0.5, 0.5, 1.9]), np.array([0])
    solver = SqpSolver(prog)
    out = solver.solve(z0, options, first_stage=stage)
    assert out.success and out.status == "real-time iterate", out.status
    assert out.info["iterations"] == out.info["elastic_steps"] == 1
    assert abs(out.z[1] - 0.95) < 1e-6
    expected = 0.5 - 0.5 / (1.0 + options.regularization + rho)
    assert abs(out.z[0] - expected) < 1e-6
    assert abs(out.z[2] ** 2 - 4.0) < options.real_time_horizon_tolerance
    off = solver.solve(z0, replace(options, real_time_elastic_proximal=0.0), first_stage=stage)
    assert not off.success and "locally infeasible" in off.status
    assert off.info["iterations"] > 1


def test_a_carried_elastic_iterate_holds_its_first_stage_and_no_more():
    """With real_time_elastic_carry 1 the iterate after the first elastic step (the row
    x1 >= 1 out of reach of the bound x1 <= 0.95) is applied when the first stage's rows
    hold: with stage x2 (x2² = 4, still 2.25 off after one Newton step from x2 = 1,
    past real_time_horizon_tolerance) not until the Newton steps hold it; with stage x0
    (no row of x0 violated) it is, though x2² = 4 is still violated past the horizon
    tolerance and the row x1 >= 1 by 0.05. Without it the iterations go on until the
    elastic step vanishes (locally infeasible)."""
    prog, _ = _row_out_of_reach()
    options = SqpOptions(
        max_iterations=8, real_time=True, hessian="projected", real_time_elastic_carry=1
    )
    z0 = np.array([0.5, 0.5, 1.0])
    solver = SqpSolver(prog)
    out = solver.solve(z0, options, first_stage=np.array([0]))
    assert out.success and out.status == "real-time elastic iterate", out.status
    assert out.info["iterations"] == out.info["elastic_steps"] == 1
    assert out.info["first_stage_violation"] <= options.real_time_tolerance
    assert abs(out.z[2] ** 2 - 4.0) > options.real_time_horizon_tolerance
    assert abs(out.z[1] - 0.95) < 1e-6
    held = solver.solve(z0, options, first_stage=np.array([2]))
    assert held.info["iterations"] > 1  # applied only once x2² = 4 holds
    assert abs(held.z[2] ** 2 - 4.0) <= options.real_time_tolerance
    off = solver.solve(z0, replace(options, real_time_elastic_carry=0), first_stage=np.array([0]))
    assert not off.success and "locally infeasible" in off.status
    assert off.info["iterations"] > 1


def test_a_flight_horizon_carries_no_elastic_iterate(obstacle_mpc):
    """The solver a horizon with a flight runs (`_without_elastic_start`: its QPs start
    at the hard rows) has real_time_elastic_carry off and PIQP's hard-QP cap at its
    default, whatever the MPC's say (with either multibody jump_slope ended off its
    target); the walking horizons keep the MPC's."""
    mpc = obstacle_mpc
    sqp = replace(mpc.solver.sqp, real_time_elastic_carry=1, real_time_hard_qp_iterations=30)
    solver = replace(mpc.solver, sqp=sqp)
    flight = mpc._without_elastic_start(solver)
    assert flight.sqp.real_time_elastic_carry == 0 and not flight.sqp.elastic_start
    assert flight.sqp.real_time_hard_qp_iterations == SqpOptions.real_time_hard_qp_iterations
    assert solver.sqp.real_time_elastic_carry == 1
    assert solver.sqp.real_time_hard_qp_iterations == 30


@pytest.mark.parametrize("after_failure", [True, False])
def test_the_solve_after_a_failed_period_runs_without_the_carry_set(after_failure, monkeypatch):
    """With real_time_elastic_carry_after_failure false, the solve right after a failed
    MPC period (consecutive_failures > 0) runs without the carry, the proximal term, the
    exit step and the predicted start (under full physics the 3x push phase -0.100 s
    fell with them); after a successful period, or with the option true (the default),
    it runs with the MPC's own options."""

    carry_set = SqpOptions(
        real_time=True,
        real_time_elastic_carry=1,
        real_time_elastic_proximal=1.0,
        real_time_elastic_exit_step=True,
        real_time_elastic_predict=0.1,
        real_time_elastic_carry_after_failure=after_failure,
    )
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    mpc = Mpc(scenario, plan_long_term(scenario).plan)
    mpc.solver = replace(mpc.solver, sqp=replace(mpc.solver.sqp, **_fields(carry_set)))
    used = spy_mpc_sqp_options(monkeypatch)
    c, v, _ = mpc.plan.sample(0.0)
    desired = np.tile(v, (mpc.horizon_samples, 1))
    for failures in (0, 1):
        state = replace(mpc.initial_state(), consecutive_failures=failures)
        mpc.solve(state, c, v, desired, 0.0)
    ran, after = used
    assert ran.real_time_elastic_carry == 1 and ran.real_time_elastic_proximal == 1.0
    assert ran.real_time_elastic_exit_step and ran.real_time_elastic_predict == 0.1
    if after_failure:
        assert after == ran
    else:
        assert after.real_time_elastic_carry == 0 and after.real_time_elastic_proximal == 0
        assert not after.real_time_elastic_exit_step and after.real_time_elastic_predict == 0
        assert after.elastic_start == ran.elastic_start  # the rest is the MPC's


def _fields(options: SqpOptions) -> dict:
    """The carry set's fields of `options`."""
    names = [
        "real_time_elastic_carry",
        "real_time_elastic_proximal",
        "real_time_elastic_exit_step",
        "real_time_elastic_predict",
        "real_time_elastic_carry_after_failure",
    ]
    return {n: getattr(options, n) for n in names}
