"""The SQP and its QP path: same plans on either QP solver and as SNOPT, updates that
re-read only what changed, and failures reported with their reason."""

from pathlib import Path

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning.check import is_feasible
from drake_locomotion.planning.formulation import build_program, update_program
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.qp_structure import QpStructure, _positive_definite
from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.reactive.mpc import UPDATED_FAMILIES, Mpc, _flatten
from drake_locomotion.scenario import SqpOptions, load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _plan(name: str, text: str = "{}"):
    return plan_long_term(load_scenario(SCENARIOS / f"{name}.yaml", scenario_text=text))


@pytest.mark.parametrize("name", ["walk_flat", "jump_slope", "obstacle_target"])
def test_piqp_and_clarabel_reach_the_same_plan(name):
    a = _plan(name, "{solver: {sqp: {qp_solver: piqp}}}")
    b = _plan(name, "{solver: {sqp: {qp_solver: clarabel}}}")
    for r in (a, b):
        assert r.success, r.result.status
        assert is_feasible(r.violations)
    np.testing.assert_allclose(a.result.cost, b.result.cost, rtol=1e-6)
    np.testing.assert_allclose(a.plan.com_position, b.plan.com_position, atol=1e-4)
    np.testing.assert_allclose(a.plan.footholds, b.plan.footholds, atol=1e-4)


def test_sqp_reaches_snopts_optimum_on_the_walk():
    sqp = _plan("walk_flat")
    snopt = _plan("walk_flat", "{solver: {name: snopt}}")
    assert sqp.success and snopt.success
    np.testing.assert_allclose(sqp.result.cost, snopt.result.cost, rtol=1e-5)
    np.testing.assert_allclose(sqp.plan.footholds, snopt.plan.footholds, atol=2e-3)


def test_partial_refresh_reads_the_same_numbers_as_a_fresh_structure():
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    state = mpc.initial_state()
    for i in range(3):  # moves the MPC off its prebuilt numbers
        tau = i * mpc.dt
        c, v, _ = plan.sample(tau)
        state, _sol = mpc.solve(
            state, c + [0.01, -0.02, 0.0], v, np.tile(v, (mpc.horizon_samples, 1)), tau, t=tau
        )
    form = next(iter(mpc._cache.values()))
    spec = form.spec
    shifted = type(spec)(
        **{
            **spec.__dict__,
            "initial_velocity": spec.initial_velocity + [0.1, 0.05, 0.0],
            "reference_velocity": spec.reference_velocity * 1.3,
        }
    )
    update_program(form, shifted)
    sqp = form.sqp_solver()
    sqp.refresh(list(_flatten(form.bindings[f] for f in UPDATED_FAMILIES)))
    fresh = QpStructure(form.prog)
    S = sqp.structure
    np.testing.assert_array_equal(S.q, fresh.q)
    np.testing.assert_array_equal(S.P.toarray(), fresh.P.toarray())
    np.testing.assert_array_equal(S.A_lin.toarray(), fresh.A_lin.toarray())
    for name in ("lin_lb", "lin_ub", "xl", "xu", "box_eq_vals"):
        np.testing.assert_array_equal(getattr(S, name), getattr(fresh, name))


def test_mpc_builds_every_structure_before_the_first_solve():
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    built = len(mpc._cache)
    state = mpc.initial_state()
    for i in range(plan.num_samples + mpc.horizon_samples):
        tau = min(i * mpc.dt, plan.duration)
        c, v, _ = plan.sample(tau)
        state, sol = mpc.solve(state, c, v, np.tile(v, (mpc.horizon_samples, 1)), tau, t=i * mpc.dt)
        assert sol.success, (i, sol.status)
    assert len(mpc._cache) == built


def test_real_time_iterations_apply_the_converged_control():
    """Along the plan, two real-time iterations per period (the iterate carried over)
    apply the converged mode's acceleration within 0.1 m/s² (1 % of g)."""
    controls = {}
    for mode, text in {
        "converged": "{mpc: {solver: {sqp: {max_iterations: 30, tolerance: 1.0e-7,"
        " real_time: false, hessian: augmented}}}}",
        "rti": "{}",  # the default: real-time iteration
    }.items():
        scenario = load_scenario(SCENARIOS / "walk_flat.yaml", scenario_text=text)
        plan = plan_long_term(scenario).plan
        mpc = Mpc(scenario, plan)
        state = mpc.initial_state()
        out = []
        for i in range(40):
            tau = i * mpc.dt
            c, v, _ = plan.sample(tau)
            # A measured state off the plan, as after a small push.
            state, sol = mpc.solve(
                state,
                c + [0.0, 0.01 * np.sin(i), 0.0],
                v,
                np.tile(v, (mpc.horizon_samples, 1)),
                tau,
                t=tau,
            )
            assert sol.success, (mode, i, sol.status)
            out.append(sol.acceleration)
        controls[mode] = np.array(out)
    np.testing.assert_allclose(controls["rti"], controls["converged"], atol=0.1)


# -- failures, each with its reason ----------------------------------------------------


def test_infeasible_program_fails_as_locally_infeasible():
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticCost(np.eye(2), np.zeros(2), x, is_convex=True)
    prog.AddLinearConstraint(np.array([[1.0, 1.0]]), [1.0], [np.inf], x)
    prog.AddLinearConstraint(np.array([[1.0, 1.0]]), [-np.inf], [0.0], x)
    out = SqpSolver(prog).solve(np.zeros(2))
    assert not out.success
    assert "infeasible" in out.status
    assert out.info["max_violation"] > 0.1


def test_wrong_derivatives_stall_the_line_search():
    """A row whose reported gradient points the wrong way: the QP's step raises the
    merit, no step length is accepted, and the solve says so (after the retry with the
    projected Hessian), instead of taking a vanishing step."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(1, "x")
    prog.AddQuadraticCost(np.eye(1), np.zeros(1), x, is_convex=True)

    def wrong(z):
        if isinstance(z[0], AutoDiffXd):
            v = z[0].value()
            return np.array([AutoDiffXd(v, -z[0].derivatives())])
        return np.array([z[0]])

    prog.AddConstraint(wrong, [1.0], [1.0], x)
    out = SqpSolver(prog).solve(np.array([0.0]))
    assert not out.success
    assert "line search stalled" in out.status
    assert out.info["projected_hessians"] >= 1


def test_nonconvex_cost_is_refused():
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticCost(np.diag([1.0, -1.0]), np.zeros(2), x, is_convex=False)
    prog.AddBoundingBoxConstraint(-1, 1, x)
    out = SqpSolver(prog).solve(np.zeros(2))
    assert not out.success
    assert "not positive semidefinite" in out.status


def test_definiteness_check_agrees_with_the_eigenvalues():
    """The sparse LDLᵀ check on the MPC's actual Hessian pattern, with the multipliers
    scaled until the exact curvature makes it indefinite."""
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    form = build_program(plan_long_term(scenario).spec)
    S = SqpSolver(form.prog).structure
    z = form.prog.GetInitialGuess(form.prog.decision_variables())
    _g, _jac, grads, G_gen = S.evaluate(z)
    rng = np.random.default_rng(0)
    nu = rng.normal(size=S.quad.m)
    for scale in (0.0, 1.0, 30.0, 1000.0):
        data = S.hessian_data("augmented", scale * nu, np.zeros(S.m_gen), grads, G_gen, 100.0, 1e-6)
        U = S.H.matrix(data).toarray()
        full = np.triu(U) + np.triu(U, 1).T
        expected = np.linalg.eigvalsh(full).min() > 0
        assert S.is_positive_definite(data) == expected, scale
    assert not _positive_definite(S.H.matrix(-data).tocsc())


def test_options_accept_the_dataclass_and_reject_unknown_names():
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(1, "x")
    prog.AddQuadraticCost(np.eye(1), -np.ones(1), x, is_convex=True)
    solver = SqpSolver(prog)
    out = solver.solve(np.zeros(1), SqpOptions(max_iterations=5))
    assert out.success
    np.testing.assert_allclose(out.z, [1.0], atol=1e-6)
    with pytest.raises(ValueError, match="max_iteratons"):
        solver.solve(np.zeros(1), {"max_iteratons": 3})


def test_qp_path_rows_and_jacobian_vs_drake_and_central_differences():
    """Every row of the QP path (linear, quadratic, box equalities) against Drake's own
    evaluation, and its Jacobian, scattered through the fixed pattern, against central
    differences."""
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    prog = build_program(plan_long_term(scenario).spec).prog
    S = SqpSolver(prog).structure
    n = prog.num_vars()
    z = np.random.default_rng(8).normal(size=n)
    g, jac, *_ = S.evaluate(z)
    J = np.zeros((S.m, n))
    np.add.at(J, (S._jac_rows, S._jac_cols), jac)
    h = 1e-6
    J_fd = np.empty_like(J)
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        J_fd[:, i] = (S.evaluate(z + e)[0] - S.evaluate(z - e)[0]) / (2 * h)
    np.testing.assert_allclose(J, J_fd, rtol=1e-6, atol=1e-7)
    assert np.count_nonzero(J) > S.m  # not trivially zero
    drake_quad = np.array(
        [
            b.evaluator().Eval(z[prog.FindDecisionVariableIndices(b.variables())])[0]
            for b in S.quad.bindings
        ]
    )
    np.testing.assert_allclose(g[S.m_lin : S.m_lin + S.quad.m], drake_quad, rtol=1e-12, atol=1e-12)
    drake_lin = np.concatenate(
        [b.evaluator().Eval(z[prog.FindDecisionVariableIndices(b.variables())]) for b in S.linear]
    )
    np.testing.assert_allclose(g[: S.m_lin], drake_lin, rtol=1e-12, atol=1e-12)


def test_mpc_applies_no_solution_that_breaks_an_inequality_row(monkeypatch):
    """A solve stopped at its iteration limit with its equality rows holding but an
    inequality row (contact, friction, CoP box, leg, obstacle) violated beyond
    mpc.accept_violation is not applied: the period falls back and is counted; within
    accept_violation it is applied and marked as such."""
    from drake_locomotion.reactive import mpc as mpc_module

    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    real_solve = mpc_module.solve

    def stopped(violation):
        def fake(form, config, initial_guess=None, quad_multipliers=None, **_kw):
            result = real_solve(form, config)
            result.success = False
            result.status = "iteration limit"
            result.info = {**result.info, "max_violation": violation, "max_equality_violation": 0.0}
            return result

        return fake

    c, v, _ = plan.sample(0.0)
    ref = np.tile(v, (mpc.horizon_samples, 1))
    tol = scenario.mpc.accept_violation
    monkeypatch.setattr(mpc_module, "solve", stopped(10 * tol))
    state, sol = mpc.solve(mpc.initial_state(), c, v, ref, 0.0)
    assert not sol.success and state.total_failures == 1
    monkeypatch.setattr(mpc_module, "solve", stopped(0.5 * tol))
    state, sol = mpc.solve(mpc.initial_state(), c, v, ref, 0.0)
    assert sol.success and sol.status.startswith("within accept_violation")


def test_fallback_without_a_solution_respects_the_contact_schedule():
    """With nothing to follow, a period in flight applies no force (c̈ = g) and one in
    stance brakes within the friction pyramid."""
    scenario = load_scenario(SCENARIOS / "jump_slope.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    n_st, n_ae, *_ = mpc._step_layout(0)
    assert n_ae > 0
    flying = mpc.initial_state().__class__(step=0, sample_in_step=n_st)
    _state, sol = mpc.failure(flying, "test", 0.0, 0.0, 0.0, com_velocity=np.array([0.5, 0.2, 0.0]))
    np.testing.assert_allclose(sol.acceleration, GRAVITY)
    standing = mpc.initial_state()
    _state, sol = mpc.failure(
        standing, "test", 0.0, 0.0, 0.0, com_velocity=np.array([0.5, 0.2, 0.0])
    )
    mu = scenario.robot.friction_coefficient
    assert sol.acceleration[2] == 0.0  # height held: f_z = m g
    assert np.linalg.norm(sol.acceleration[:2]) <= mu * -GRAVITY[2]
    assert sol.acceleration[0] < 0 and sol.acceleration[1] < 0  # against the velocity


def test_dual_warm_start_keys_name_each_rows_family():
    """The keys that carry multipliers from one period to the next: each quadratic row
    is labelled with its own family, as many rows per family as the family has."""
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    mpc = Mpc(scenario, plan_long_term(scenario).plan)
    for form in list(mpc._cache.values())[:3]:
        keys = mpc._quad_row_keys(form)
        quad = form.sqp_solver().quad
        assert len(keys) == quad.m
        got: dict = {}
        for family, _knot, _ordinal in keys:
            got[family] = got.get(family, 0) + 1
        expected = {}
        quadratic = {id(b.evaluator()) for b in quad.bindings}
        for family, bindings in form.bindings.items():
            n = sum(id(b.evaluator()) in quadratic for b in _flatten(bindings))
            if n:
                expected[family] = n
        assert got == expected
        assert len(set(keys)) == len(keys)


def test_dual_warm_start_moves_each_rows_multiplier_one_knot_back():
    """After a period's solve, the next structure's warm-start multipliers are the last
    solve's, row by row, from the row one knot later of the same family and ordinal,
    zero where the last structure has no such row (and again from the cached map)."""
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    state = mpc.initial_state()
    for i in range(3):
        tau = i * mpc.dt
        c, v, _ = plan.sample(tau)
        state, sol = mpc.solve(state, c, v, np.tile(v, (mpc.horizon_samples, 1)), tau, t=tau)
        assert sol.success
        keys, values = state.last_duals
        last = dict(zip(keys, values))
        assert any(abs(value) > 0 for value in values)
        for form in list(mpc._cache.values())[:4]:
            expected = [
                last.get((f, None if k is None else k + 1, r), 0.0)
                for f, k, r in mpc._quad_row_keys(form)
            ]
            for _ in range(2):
                got = mpc._shifted_multipliers(form, state)
                assert np.array_equal(got, np.array(expected))
            assert np.any(got != 0)


def test_mpc_writes_the_same_qp_numbers_as_update_program():
    """The MPC's per-period numbers written straight into the QP structure (initial
    state, fixed foothold, step-length bounds, velocity references, terminal target) are
    those a fresh structure reads from the program after `update_program`."""
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    state = mpc.initial_state()
    for i in range(4):  # the first step's foothold fixed from the second sample on
        tau = i * mpc.dt
        c, v, _ = plan.sample(tau)
        state, sol = mpc.solve(
            state, c + [0.01, -0.02, 0.0], v, np.tile(v, (mpc.horizon_samples, 1)), tau, t=tau
        )
        assert sol.success
    written = 0
    for form in mpc._cache.values():
        spec = form.spec
        shifted = type(spec)(
            **{
                **spec.__dict__,
                "initial_position": spec.initial_position + [0.02, -0.01, 0.005],
                "initial_velocity": spec.initial_velocity + [0.1, 0.05, 0.0],
                "external_acceleration": np.outer(
                    np.linspace(1.0, 0.2, spec.schedule.num_samples), [0.3, -0.2, 0.0]
                ),
                "reference_velocity": spec.reference_velocity * 1.3 + 0.01,
                "terminal_position": np.asarray(spec.terminal_position) + [0.05, 0.02],
                "previous_foothold": None
                if spec.previous_foothold is None
                else np.asarray(spec.previous_foothold) + [0.01, 0.03, 0.0],
                "fixed_first_foothold": None
                if spec.fixed_first_foothold is None
                else np.asarray(spec.fixed_first_foothold) + [0.01, -0.01, 0.0],
            }
        )
        assert mpc._write(form, shifted)
        written += 1
        update_program(form, shifted)
        fresh = QpStructure(form.prog)
        S = form.sqp_solver().structure
        np.testing.assert_allclose(S.q, fresh.q, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(S.const, fresh.const, rtol=1e-13)
        np.testing.assert_array_equal(S.P.toarray(), fresh.P.toarray())
        np.testing.assert_array_equal(S.A_lin.toarray(), fresh.A_lin.toarray())
        for name in ("lin_lb", "lin_ub", "xl", "xu", "box_eq_vals"):
            np.testing.assert_array_equal(getattr(S, name), getattr(fresh, name))
    assert written == len(mpc._cache)


def test_closed_loop_real_time_controls_match_the_converged_solve(monkeypatch):
    """Under the push of steps 0-2 (push_recovery, first 2.5 s, point mass), every period's
    applied acceleration of the default real-time mode is within 0.25 m/s² (2.5 % of g)
    of the converged solve of the same program from the same warm start, and within
    0.02 m/s² at the median; no period fails."""
    from dataclasses import replace

    from drake_locomotion.reactive import mpc as mpc_module
    from drake_locomotion.simulation import run

    scenario = load_scenario(
        SCENARIOS / "push_recovery.yaml", scenario_text="{simulation: {time_limit: 2.5}}"
    )
    assert scenario.mpc.solver.sqp.real_time
    plan = plan_long_term(scenario).plan
    converged = replace(
        scenario.mpc.solver,
        sqp=SqpOptions(max_iterations=30, tolerance=1e-8, real_time=False),
    )
    real_solve = mpc_module.solve
    gaps = []

    def shadowed(
        form, config, initial_guess=None, quad_multipliers=None, first_stage=None, qp_mode="hard"
    ):
        applied = real_solve(form, config, initial_guess, quad_multipliers, first_stage, qp_mode)
        reference = real_solve(form, converged, initial_guess, quad_multipliers)
        assert applied.success and reference.success, (applied.status, reference.status)
        k = form.x.ia(0, 0)
        gaps.append(np.max(np.abs(applied.z[k : k + 3] - reference.z[k : k + 3])))
        return applied

    monkeypatch.setattr(mpc_module, "solve", shadowed)
    result = run(scenario, plan, progress=False)
    assert result.mpc_failures == 0
    assert np.any(result.push_active)
    assert len(gaps) >= 40
    assert np.max(gaps) <= 0.25, np.max(gaps)
    assert np.median(gaps) <= 0.02, np.median(gaps)


def test_real_time_iterate_is_accepted_on_its_first_stage_rows():
    """One real-time step on x0² = 1, x1² = 4 from (1, 1.9): the row of x0 holds
    exactly, the row of x1 is left 1.05e-2 off (Newton's quadratic error). Accepted when
    x0 is the applied first stage (the rest within real_time_horizon_tolerance), refused
    when every row must hold within real_time_tolerance or when x1 is the first stage."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticCost(np.eye(2), np.zeros(2), x, is_convex=True)
    prog.AddQuadraticConstraint(2 * np.eye(1), np.zeros(1), 1.0, 1.0, x[:1])
    prog.AddQuadraticConstraint(2 * np.eye(1), np.zeros(1), 4.0, 4.0, x[1:])
    options = SqpOptions(max_iterations=1, real_time=True, hessian="projected")
    z0 = np.array([1.0, 1.9])
    staged = SqpSolver(prog).solve(z0, options, first_stage=np.array([0]))
    assert staged.success and staged.status == "real-time iterate", staged.status
    np.testing.assert_allclose(staged.z, [1.0, 1.9 + 0.39 / 3.8], rtol=1e-6)
    residual = staged.z[1] ** 2 - 4.0
    assert options.real_time_tolerance < residual < options.real_time_horizon_tolerance
    assert staged.info["first_stage_violation"] < 1e-6
    every_row = SqpSolver(prog).solve(z0, options)
    assert not every_row.success and every_row.status == "iteration limit"
    wrong_stage = SqpSolver(prog).solve(z0, options, first_stage=np.array([1]))
    assert not wrong_stage.success


def test_the_push_estimate_is_the_acceleration_the_applied_one_does_not_explain():
    """After one period in which the CoM velocity changed by T (c̈_applied + push), the
    MPC's estimate is the horizontal push (gain 1), bounded by max_acceleration, and the
    next horizon is predicted with it fading as exp(-t / τ) in its dynamics rows."""
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    config = scenario.mpc.push_estimate
    T = mpc.dt
    c, v, _ = plan.sample(0.0)
    ref = np.tile(v, (mpc.horizon_samples, 1))
    state, first = mpc.solve(mpc.initial_state(), c, v, ref, 0.0, t=0.0)
    assert first.success
    np.testing.assert_allclose(state.push_estimate, 0.0)
    for push, expected in (
        (np.array([0.4, -0.3, 0.2]), np.array([0.4, -0.3, 0.0])),
        (np.array([10.0, 0.0, 0.0]), np.array([config.max_acceleration, 0.0, 0.0])),
    ):
        c1 = c + T * v + 0.5 * T * T * (first.acceleration + push)
        v1 = v + T * (first.acceleration + push)
        after, sol = mpc.solve(state, c1, v1, ref, T, t=T)
        np.testing.assert_allclose(after.push_estimate, expected, atol=1e-12)
        if push[0] == 10.0:
            continue  # the bound alone (a 10 m/s² push need not be feasible)
        assert sol.success, sol.status
        h = sol.horizon
        k = np.arange(h.num_samples)
        fade = np.exp(-(k + 0.5) * T / config.fade_time)
        predicted = np.diff(h.com_velocity, axis=0) / T - h.com_acceleration
        np.testing.assert_allclose(predicted, fade[:, None] * expected, atol=1e-6)
    # A period that was not one control period long keeps the estimate.
    held, _ = mpc.solve(state, c, v, ref, 0.0, t=5 * T)
    np.testing.assert_allclose(held.push_estimate, state.push_estimate)


def test_the_fallback_follows_the_last_solution_for_a_bounded_number_of_periods():
    """Failed periods follow the last applied solution shifted to now for at most
    mpc.max_consecutive_failures periods in a row; then the brake (against the measured
    velocity, within the friction pyramid), not the stale horizon."""
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    T = mpc.dt
    c, v, _ = plan.sample(0.0)
    ref = np.tile(v, (mpc.horizon_samples, 1))
    state, applied = mpc.solve(mpc.initial_state(), c, v, ref, 0.0, t=0.0)
    assert applied.success
    moving = np.array([0.6, -0.3, 0.0])
    limit = scenario.mpc.max_consecutive_failures
    for n in range(limit + 2):
        t = (n + 1) * T
        state, sol = mpc.failure(state, "test", 0.0, t, t, com_velocity=moving, com_position=c)
        assert not sol.success
        if n < limit:
            np.testing.assert_allclose(sol.acceleration, applied.horizon.sample(t)[2])
        else:
            assert sol.acceleration[0] < 0 < sol.acceleration[1], sol.acceleration
            mu = scenario.robot.friction_coefficient
            assert np.linalg.norm(sol.acceleration[:2]) <= mu * (sol.acceleration[2] - GRAVITY[2])
    assert state.consecutive_failures == limit + 2
