"""What removed the MPC's slow periods keeps its answers: the QP with slacks on the soft
(obstacle) rows gives the hard QP's step where the rows are feasible and names the rows
it relaxed where they are not; a solve after relaxed rows starts at the elastic QP and
gets the same answers; a re-plan takes over the structures whose key it shares; on a
step terrain the structures of the other piece near the edge are prebuilt."""

import copy
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from helpers import STEP_TRANSITION_OPTIONS_OFF
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.reactive.mpc import SOFT_FAMILIES, Mpc
from drake_locomotion.reactive.mpc_structures import HorizonStructures
from drake_locomotion.reactive.warm_footholds import foothold_at_predicted_com, nearer_foothold
from drake_locomotion.scenario import SqpOptions, load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(scope="module")
def obstacle_mpc():
    scenario = load_scenario(SCENARIOS / "obstacle_dead_ahead.yaml")
    return Mpc(scenario, plan_long_term(scenario).plan)


def test_soft_qp_gives_the_hard_qps_step_where_the_rows_are_feasible(obstacle_mpc):
    """On every prebuilt obstacle structure, at its build-time guess: the QP with slacks
    on the obstacle rows has zero slacks and the hard QP's step and multipliers within
    1e-5 (the QP tolerance is 1e-8; the exact ℓ1 penalty leaves the solution alone
    while the price, 1e4, is above the rows' multipliers)."""
    opts = obstacle_mpc.solver.sqp
    compared = 0
    for form in obstacle_mpc._cache.values():
        solver = form.sqp_solver()
        soft = solver._soft_columns()
        assert soft is not None and soft.shape[1] > 0
        qp = solver._first_qp(form.prog.GetInitialGuess(form.decision_variables), opts)
        d, y, z, zb, status, _ = solver._qp(opts, *qp, "hard")
        if d is None:  # this guess's linearization is infeasible: nothing to compare
            continue
        ds, ys, zs, zbs, status_s, _ = solver._qp(opts, *qp, "soft")
        assert ds is not None, status_s
        assert solver._last_relaxed.size == 0
        scale = 1.0 + np.abs(d).max()
        np.testing.assert_allclose(ds, d, atol=1e-5 * scale)
        np.testing.assert_allclose(ys, y, atol=1e-5 * (1.0 + np.abs(y).max()))
        np.testing.assert_allclose(zs, z, atol=1e-5 * (1.0 + np.abs(z).max()))
        compared += 1
    assert compared >= len(obstacle_mpc._cache) // 2


def test_obstacle_programs_start_piqp_at_a_larger_proximal_weight(obstacle_mpc):
    """The MPC's programs with obstacle rows set PIQP's delta_init to 3e-2 (1e-3
    elsewhere); on every prebuilt obstacle structure the hard QP's step is the one PIQP
    gives from 1e-3, within 1e-5 (the starting weight moves the iterates, not the
    optimum)."""
    from drake_locomotion.reactive.mpc_structures import OBSTACLE_DELTA_INIT

    opts = obstacle_mpc.solver.sqp
    for form in obstacle_mpc._cache.values():
        solver = form.sqp_solver()
        assert solver.delta_init == OBSTACLE_DELTA_INIT
        qp = solver._first_qp(form.prog.GetInitialGuess(form.decision_variables), opts)
        d, *_ = solver._qp(opts, *qp, "hard")
        assert solver._backends[("piqp", 1e-8, "hard", True)].solver.settings.delta_init == 3e-2
        reference = SqpSolver(form.prog)
        assert reference.delta_init == 1e-3
        d0, *_ = reference._qp(opts, *qp, "hard")
        assert (d is None) == (d0 is None)
        if d is not None:
            np.testing.assert_allclose(d, d0, atol=1e-5 * (1.0 + np.abs(d0).max()))


def test_soft_rows_are_the_obstacle_families(obstacle_mpc):
    form = next(iter(obstacle_mpc._cache.values()))
    S = form.sqp_solver().structure
    expected = sum(len(form.bindings.get(f) or []) for f in SOFT_FAMILIES)
    assert expected > 0
    # One slack per finite side: the obstacle rows are lower bounds only.
    assert form.sqp_solver()._soft_columns().shape[1] == expected
    lb, ub = S._row_bounds()
    rows = np.concatenate([S.rows_of(b) for b in form.bindings["obstacles_eq16_17"]])
    assert np.all(np.isfinite(lb[rows])) and not np.any(np.isfinite(ub[rows]))


def _outside_circle_inside_a_box():
    """min ||x||² s.t. ||x||² >= 1 (soft) and |x_i| <= 0.5 (bounds): infeasible, and
    so is every linearization from x = (0.3, 0)."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticCost(np.eye(2), np.zeros(2), x, is_convex=True)
    circle = prog.AddQuadraticConstraint(2 * np.eye(2), np.zeros(2), 1.0, np.inf, x)
    prog.AddBoundingBoxConstraint(-0.5, 0.5, x)
    return prog, circle


def test_infeasible_soft_rows_are_reported_as_relaxed():
    prog, circle = _outside_circle_inside_a_box()
    solver = SqpSolver(prog)
    solver.set_soft_rows([circle])
    out = solver.solve(np.array([0.3, 0.0]), SqpOptions(max_iterations=20))
    assert not out.success
    assert "infeasible" in out.status
    assert out.info["elastic_steps"] >= 1
    # The soft QP answered (no elastic QP on every row was needed) and named the row.
    assert out.info["relaxed_rows"] == solver.structure.rows_of(circle).tolist()
    assert not [k for k in solver._backends if k[:3] == ("piqp", 1e-8, "elastic")]
    assert out.info["max_violation"] > 0.5


def test_a_solve_after_relaxed_rows_starts_at_the_elastic_qp():
    """Once the elastic QP relaxed rows, the next iterations and the next solve
    (qp_mode from the last one) skip the hard QP, which would only be proven infeasible
    again; the answers are the same. After the soft QP relaxed its rows, the next
    solve starts hard."""
    prog, circle = _outside_circle_inside_a_box()
    solver = SqpSolver(prog)  # no soft rows: the circle's relaxed by the elastic QP
    # Real-time mode (the converged one always starts hard); one hard QP per iteration.
    opts = SqpOptions(max_iterations=3, hessian="projected", real_time=True, elastic_start=True)
    hard = solver._backend("piqp", 1e-8, "hard")
    calls = []
    original = hard.solve
    hard.solve = lambda *a: calls.append(1) or original(*a)
    first = solver.solve(np.array([0.3, 0.0]), opts)
    assert first.info["qp_mode"] == "elastic"
    assert len(calls) == 1  # the first iteration's; the later ones start elastic
    again = solver.solve(np.array([0.3, 0.0]), opts, qp_mode=first.info["qp_mode"])
    assert len(calls) == 1
    np.testing.assert_allclose(again.z, first.z, atol=1e-6)
    assert again.info["relaxed_rows"] == first.info["relaxed_rows"]
    # The converged mode tries the hard QP first in every iteration, whatever qp_mode says.
    converged = solver.solve(
        np.array([0.3, 0.0]), replace(opts, real_time=False), qp_mode="elastic"
    )
    assert converged.info["qp_mode"] == "hard"
    assert len(calls) == 1 + converged.info["iterations"] > 2
    # Off (the default), every iteration tries the hard QP first.
    n = len(calls)
    off = solver.solve(np.array([0.3, 0.0]), replace(opts, elastic_start=False), qp_mode="elastic")
    assert len(calls) - n == off.info["iterations"]
    soft = SqpSolver(prog)
    soft.set_soft_rows([circle])
    assert soft.solve(np.array([0.3, 0.0]), opts).info["qp_mode"] == "hard"


def test_the_soft_qp_start_gives_the_hard_solution_where_the_rows_are_feasible():
    """min ||x - (2, 1)||² s.t. ||x||² <= 1 from qp_mode elastic (and soft, with the
    row soft): the hard QP's solution (x on the circle toward (2, 1)), nothing relaxed,
    and the next solve starts hard again."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticErrorCost(np.eye(2), np.array([2.0, 1.0]), x)
    circle = prog.AddQuadraticConstraint(2 * np.eye(2), np.zeros(2), -np.inf, 1.0, x)
    for mode, soft_rows in (("elastic", []), ("soft", [circle])):
        solver = SqpSolver(prog)
        solver.set_soft_rows(soft_rows)
        opts = SqpOptions(
            max_iterations=20, real_time=True, real_time_tolerance=1e-9, elastic_start=True
        )
        out = solver.solve(np.array([0.1, 0.0]), opts, qp_mode=mode)
        assert out.success, out.status
        np.testing.assert_allclose(out.z, np.array([2.0, 1.0]) / np.sqrt(5.0), atol=1e-6)
        assert out.info["elastic_steps"] == 0
        assert out.info["qp_mode"] == "hard"


def test_a_slack_start_that_relaxes_nothing_takes_the_regular_qps_step():
    """From qp_mode elastic on feasible rows, the elastic QP relaxes nothing, so the
    iteration takes the regular QP's step, as a start at the regular QP does: the same
    iterate to the last bit (the elastic QP's own step differs in the last digits, and
    on the MPC's ill-conditioned QPs by up to 2e-4)."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticErrorCost(np.eye(2), np.array([2.0, 1.0]), x)
    prog.AddQuadraticConstraint(2 * np.eye(2), np.zeros(2), -np.inf, 1.0, x)
    opts = SqpOptions(max_iterations=1, hessian="projected", real_time=True, elastic_start=True)
    z0 = np.array([0.1, 0.0])
    hard = SqpSolver(prog).solve(z0, opts)
    started = SqpSolver(prog)
    out = started.solve(z0, opts, qp_mode="elastic")
    assert [k for k in started._backends if k[:3] == ("piqp", 1e-8, "elastic")]  # started there
    assert np.array_equal(out.z, hard.z)
    assert out.info["elastic_steps"] == 0 and out.info["qp_mode"] == "hard"


def test_after_rows_out_of_reach_the_next_qps_start_at_the_soft_qp():
    """Rows no QP can hold (the circle inside the box) relaxed by the elastic QP: with
    soft rows, the next iterations start at the soft QP (where the ladder from the
    regular QP would go next), not at the regular one, and the next solve does too."""
    prog, circle = _outside_circle_inside_a_box()
    x = prog.decision_variables()
    row = prog.AddLinearConstraint(np.array([[1.0, 0.0]]), [-np.inf], [10.0], x)
    solver = SqpSolver(prog)
    solver.set_soft_rows([row])
    # Every elastic QP on the elastic backend (not the smaller one, elastic_known_rows).
    opts = SqpOptions(
        max_iterations=3,
        hessian="projected",
        real_time=True,
        elastic_start=True,
        elastic_known_rows=False,
    )
    counts = {"hard": 0, "soft": 0, "elastic": 0}
    for mode in counts:
        backend = solver._backend("piqp", 1e-8, mode)
        original = backend.solve
        backend.solve = lambda *a, _o=original, _m=mode: (
            counts.__setitem__(_m, counts[_m] + 1) or _o(*a)
        )
    first = solver.solve(np.array([0.3, 0.0]), opts)
    assert first.info["qp_mode"] == "soft"
    n = first.info["iterations"]
    assert n >= 2 and counts == {"hard": 1, "soft": n, "elastic": n}
    assert first.info["relaxed_rows"] == solver.structure.rows_of(circle).tolist()
    again = solver.solve(np.array([0.3, 0.0]), opts, qp_mode=first.info["qp_mode"])
    m = n + again.info["iterations"]
    assert counts == {"hard": 1, "soft": m, "elastic": m}


def test_equality_rows_cannot_be_soft():
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticCost(np.eye(2), np.zeros(2), x, is_convex=True)
    row = prog.AddLinearEqualityConstraint(np.array([[1.0, 1.0]]), [1.0], x)
    solver = SqpSolver(prog)
    solver.set_soft_rows([row])
    with pytest.raises(ValueError, match="equality"):
        solver.solve(np.zeros(2))


def test_a_replan_takes_over_the_structures_it_shares():
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    before = dict(mpc._cache)
    mpc.reset(plan)  # the same plan: every structure taken over, none built
    assert mpc._cache.keys() == before.keys()
    assert all(mpc._cache[k] is before[k] for k in before)
    turned = copy.deepcopy(plan)
    turned.headings = plan.headings + 0.1  # another heading: the programs' numbers
    mpc.reset(turned)  # written (`heading_rows`; tests/test_heading_rows.py)
    assert len(mpc._cache) == len(before)
    assert {id(f) for f in mpc._cache.values()} == {id(f) for f in before.values()}
    assert all(np.allclose(f.spec.headings, plan.headings[0] + 0.1) for f in mpc._cache.values())


def _solve_behind_the_plan(mpc, plan, step: int, sample: int, lag: float, foothold=None) -> bool:
    """One solve on step_transition in `step`'s `sample`, the robot `lag` seconds
    behind the plan (on the plan's path at the reference time), standing on `foothold`
    (default the plan's); whether it built a structure."""
    start = float(plan.times[np.flatnonzero(plan.step_of_sample == step)[0]])
    state = replace(
        mpc.initial_state(),
        step=step,
        plan_step=step,
        sample_in_step=sample,
        foothold=np.array(plan.footholds[step] if foothold is None else foothold, dtype=float),
        previous_foothold=plan.footholds[step - 1].copy(),
    )
    tau = start + sample * mpc.dt - lag
    c0, v0, _ = plan.sample(tau)
    before = len(mpc._cache)
    mpc.solve(state, c0, v0, np.tile(v0, (mpc.horizon_samples, 1)), tau, t=tau + lag)
    return len(mpc._cache) > before


def test_the_structures_of_the_other_terrain_piece_are_prebuilt(monkeypatch):
    """step_transition, 0.1 s behind the plan in the third step: the step entering the
    horizon is guessed a step back, one of its feet on the lower piece where the plan
    has it on the upper one. The prebuilt structure of that piece is the one used (no
    build in the period); without the edge variants the period builds it."""
    # The warm start's own pieces (the file's `step_pieces_from_plan` off).
    scenario = load_scenario(
        SCENARIOS / "step_transition.yaml", scenario_text=STEP_TRANSITION_OPTIONS_OFF
    )
    plan = plan_long_term(scenario).plan
    cases = [(2, 5, 0.1), (2, 7, 0.1)]
    mpc = Mpc(scenario, plan)
    assert not any(_solve_behind_the_plan(mpc, plan, *case) for case in cases)
    monkeypatch.setattr(HorizonStructures, "_edge_variants", lambda self, spec: [])
    plain = Mpc(scenario, plan)
    assert len(plain._cache) < len(mpc._cache)
    assert all(_solve_behind_the_plan(plain, plan, *case) for case in cases)


def test_a_fixed_foothold_straddling_the_edge_has_its_structure_prebuilt(monkeypatch):
    """step_transition: the feet stand on a pair straddling the step's edge where the
    plan has both feet on one piece (the MPC's guess keeps a pair straddling one step
    more). The structure with that first step's pieces is prebuilt; without the
    first-step placements the period builds it."""
    scenario = load_scenario(SCENARIOS / "step_transition.yaml")
    plan = plan_long_term(scenario).plan
    t = scenario.terrain
    mpc = Mpc(scenario, plan)
    pieces = [
        tuple(
            mpc.terrain.foothold_region(*(p[:2] + s * 0.5 * np.asarray(line)[:2])).z0
            for s in (1, -1)
        )
        for p, line in zip(plan.footholds, plan.support_lines, strict=True)
    ]
    # A step of the plan near the edge with both feet on one piece.
    j = next(
        j
        for j, p in enumerate(plan.footholds)
        if j > 0 and abs(p[0] - t.step_x) < 0.4 and pieces[j][0] == pieces[j][1]
    )
    straddling = plan.footholds[j].copy()
    straddling[0] = t.step_x
    straddling[2] = t.height + 0.5 * t.step_height
    assert not _solve_behind_the_plan(mpc, plan, j, 2, 0.0, straddling)
    monkeypatch.setattr(HorizonStructures, "_first_step_placements", lambda self, spec: [])
    plain = Mpc(scenario, plan)
    assert len(plain._cache) < len(mpc._cache)
    assert _solve_behind_the_plan(plain, plan, j, 2, 0.0, straddling)


def _builds_in_periods(scenario, plan) -> tuple[int, int, bool]:
    """The point-mass closed loop of `scenario`: the structures its MPC prebuilt, the
    ones it built inside control periods, and whether it reached its target."""
    from drake_locomotion.simulation import run

    mpc = Mpc(scenario, plan)
    prebuilt = len(mpc._cache)
    result = run(scenario, plan, mpc=mpc, progress=False)
    return prebuilt, len(mpc._cache) - prebuilt, result.success


@pytest.mark.slow
def test_two_pairs_straddling_the_edge_in_a_row_are_prebuilt(monkeypatch):
    """step_walk (the step climbed by walking): the robot a little behind the plan
    guesses the second foothold of its horizon at the edge, so that two pairs in a row
    straddle where the plan has one. Those structures are prebuilt (at most one build
    in a control period over the whole run); without `_second_straddle` the loop builds
    them period after period."""
    scenario = load_scenario(SCENARIOS / "step_walk.yaml")
    plan = plan_long_term(scenario).plan
    prebuilt, built, reached = _builds_in_periods(scenario, plan)
    assert reached and built <= 1, built
    monkeypatch.setattr(HorizonStructures, "_second_straddle", lambda self, spec: [])
    plain, plain_built, plain_reached = _builds_in_periods(scenario, plan)
    assert plain_reached and plain < prebuilt
    assert plain_built >= 5, plain_built


def test_a_horizon_with_a_flight_starts_at_the_hard_qp(monkeypatch):
    """The elastic start is for walking horizons only: a horizon with aerial samples
    solves with `elastic_start` off from the hard QP, even after relaxed rows."""
    import drake_locomotion.reactive.mpc as mpc_module

    scenario = load_scenario(SCENARIOS / "jump_slope.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    assert mpc.solver.sqp.elastic_start
    seen = []
    real_solve = mpc_module.solve

    def spy(form, config, **kwargs):
        seen.append((config.sqp.elastic_start, kwargs["qp_mode"]))
        return real_solve(form, config, **kwargs)

    monkeypatch.setattr(mpc_module, "solve", spy)
    state = replace(mpc.initial_state(), qp_mode="elastic")
    steps = mpc._horizon_steps(state)
    assert any(n_aerial > 0 for _n, n_aerial, *_ in steps)
    c0, v0, _ = plan.sample(0.0)
    new_state, _ = mpc.solve(state, c0, v0, np.tile(v0, (mpc.horizon_samples, 1)), 0.0)
    assert seen == [(False, "hard")]
    # A walking horizon keeps the carried mode.
    walk = load_scenario(SCENARIOS / "walk_flat.yaml")
    walk_plan = plan_long_term(walk).plan
    walk_mpc = Mpc(walk, walk_plan)
    state = replace(walk_mpc.initial_state(), qp_mode="elastic")
    assert not any(n_aerial > 0 for _n, n_aerial, *_ in walk_mpc._horizon_steps(state))
    c0, v0, _ = walk_plan.sample(0.0)
    walk_mpc.solve(state, c0, v0, np.tile(v0, (walk_mpc.horizon_samples, 1)), 0.0)
    assert seen[-1] == (True, "elastic")


@pytest.fixture(scope="module")
def walking_mpc():
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    return Mpc(scenario, plan_long_term(scenario).plan)


def test_walking_programs_take_the_condensed_kkt_solver_with_the_plain_ldlt_step(walking_mpc):
    """With condensed_kkt the walking programs' hard QPs are factored with the inequality
    rows condensed; on every prebuilt walk_flat structure, at its build-time guess, the
    step and multipliers are the plain LDLᵀ's within 1e-6, and with condensed_kkt off
    (the default) the plain LDLᵀ is the one used."""
    import piqp

    assert not walking_mpc.solver.sqp.condensed_kkt
    opts = replace(walking_mpc.solver.sqp, condensed_kkt=True)
    compared = 0
    for form in walking_mpc._cache.values():
        solver = form.sqp_solver()
        assert not solver.condensed_kkt  # the program does not ask: the option does
        qp = solver._first_qp(form.prog.GetInitialGuess(form.decision_variables), opts)
        d, y, *_ = solver._qp(opts, *qp, "hard")
        kkt = solver._backends[("piqp", 1e-8, "hard", True)].solver.settings.kkt_solver
        assert kkt == piqp.KKTSolver.sparse_ldlt_cond
        plain = SqpSolver(form.prog)
        d0, y0, *_ = plain._qp(replace(opts, condensed_kkt=False), *qp, "hard")
        kkt0 = plain._backends[("piqp", 1e-8, "hard", False)].solver.settings.kkt_solver
        assert kkt0 == piqp.KKTSolver.sparse_ldlt
        assert (d is None) == (d0 is None)
        if d is None:
            continue
        np.testing.assert_allclose(d, d0, atol=1e-6 * (1.0 + np.abs(d0).max()))
        np.testing.assert_allclose(y, y0, atol=1e-6 * (1.0 + np.abs(y0).max()))
        compared += 1
    assert compared >= 1


def test_a_real_time_hard_qp_at_piqps_iteration_limit_goes_to_the_elastic_qp(walking_mpc):
    """In real-time mode a hard QP that stops at PIQP's iteration limit is followed by
    the QP with slacks, without a retry on Clarabel; in the converged mode Clarabel is
    still the retry."""
    form = next(iter(walking_mpc._cache.values()))
    opts = walking_mpc.solver.sqp
    qp = form.sqp_solver()._first_qp(form.prog.GetInitialGuess(form.decision_variables), opts)
    for real_time in (True, False):
        solver = SqpSolver(form.prog)
        options = replace(opts, real_time=real_time)
        hard = solver._backend("piqp", 1e-8, "hard", options.condensed_kkt)
        hard.solver.settings.max_iter = 1
        d, *_, status, used = solver._qp(options, *qp, "hard")
        clarabel = [k for k in solver._backends if k[0] == "clarabel"]
        if real_time:
            assert d is None and "MAX_ITER" in status.upper() and not clarabel
        else:
            assert clarabel and used == "clarabel" and d is not None


def _periods(mpc, desired_at, periods: int = 12):
    """`periods` MPC periods from the plan's start, each from the state the last
    horizon predicts, with the reference `desired_at(t)`; yields, after each, its
    solution and the next period's `Mpc._spec` arguments (state, steps, c, v, desired,
    t, fixed), the reference the one just solved with."""
    c, v, _ = mpc.plan.sample(0.0)
    state, t = mpc.initial_state(), 0.0
    for _ in range(periods):
        desired = desired_at(t)
        state, solution = mpc.solve(state, c, v, desired, t, t=t)
        assert solution.success
        t += mpc.dt
        c, v, _ = solution.horizon.sample(t)
        steps = mpc._horizon_steps(state)
        fixed = state.foothold if state.sample_in_step > 0 or state.foothold_measured else None
        yield solution, (state, steps, c, v, desired, t, fixed)


@pytest.mark.parametrize("keep", [True, False])
def test_the_warm_start_keeps_the_last_horizons_footholds_its_last_steps_too(keep):
    """With mpc.keep_last_foothold the next period's guess takes every foothold the last
    horizon planned, the horizon's last step's included (re-seeding that one at the
    long-term reference put it 0.78 m off the iterate after big_push, every period);
    without it (the default) that one is the long-term plan's, not the iterate's.
    Periods of walk_flat along the MPC's own prediction, until a horizon plans its last
    step's foothold."""
    text = "{mpc: {keep_last_foothold: %s}}" % ("true" if keep else "false")
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml", scenario_text=text)
    mpc = Mpc(scenario, plan_long_term(scenario).plan)
    v0 = mpc.plan.sample(0.0)[1]
    checked = 0
    for solution, args in _periods(mpc, lambda t: np.tile(v0, (mpc.horizon_samples, 1))):
        state, steps = args[0], args[1]
        spec = mpc._spec(*args)
        last = len(steps) - 1
        j = state.step + last - solution.first_step
        if j == len(solution.horizon.footholds) - 1:
            gap = np.abs(spec.guess_footholds[last] - solution.horizon.footholds[j]).max()
            assert (gap <= 1e-12) if keep else (gap > 1e-6), gap
            checked += 1
    assert checked >= 1


def test_the_predicted_com_guess_keeps_the_plans_foothold_to_com_offset():
    """`foothold_at_predicted_com`: the plan's foothold keeps its x-y offset from the
    plan's CoM about the CoM the reference velocity predicts. A robot on the plan's CoM
    path gets the plan's foothold; one whose reference is slower by Δv for k samples gets
    it Δv k dt behind; z is the plan's."""
    planned_foothold = np.array([1.6, 0.1, 0.02])
    planned_com = np.array([1.4, 0.0, 0.45])
    dt, k = 0.05, 8
    v = np.tile([0.5, 0.0, 0.0], (12, 1))
    start = planned_com[:2] - k * dt * v[0, :2]  # reaches the plan's CoM in k samples
    on_path = foothold_at_predicted_com(planned_foothold, planned_com, start, v, dt, k)
    np.testing.assert_allclose(on_path, planned_foothold, atol=1e-12)
    slow = v - np.array([0.3, -0.1, 0.0])
    behind = foothold_at_predicted_com(planned_foothold, planned_com, start, slow, dt, k)
    np.testing.assert_allclose(behind[:2] - planned_foothold[:2], [-0.3 * k * dt, 0.1 * k * dt])
    assert behind[2] == planned_foothold[2]
    iterate = np.array([0.9, 0.1, 0.0])
    assert np.array_equal(nearer_foothold(iterate, on_path, behind), behind)
    assert np.array_equal(nearer_foothold(on_path, on_path, on_path), on_path)


def test_the_predicted_com_reseed_is_never_farther_from_the_iterate():
    """With mpc.reseed_at_predicted_com 0 the warm start's last foothold (the horizon's
    last step, when the last horizon planned it too) is no farther from the iterate's
    foothold than the default's guess; with a reference at half the plan's speed (a
    robot held back, as after big_push's push) it is nearer at least once. With 10 m
    (never farther than that) it is the default's guess to the bit. Periods of walk_flat
    along the MPC's own prediction."""
    text = "{mpc: {reseed_at_predicted_com: 0.0}}"
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml", scenario_text=text)
    default = replace(scenario, mpc=replace(scenario.mpc, reseed_at_predicted_com=None))
    far = replace(scenario, mpc=replace(scenario.mpc, reseed_at_predicted_com=10.0))
    mpc = Mpc(scenario, plan_long_term(scenario).plan)
    H = mpc.horizon_samples

    def half_speed(t):
        """The reference: the plan's velocity over the horizon, at half its speed."""
        return 0.5 * np.array([mpc.plan.sample(t + k * mpc.dt)[1] for k in range(H)])

    checked = nearer = 0
    for solution, args in _periods(mpc, half_speed):
        state, steps = args[0], args[1]
        guess = mpc._spec(*args).guess_footholds
        mpc.scenario = default
        plain = mpc._spec(*args).guess_footholds
        mpc.scenario = far
        assert np.array_equal(mpc._spec(*args).guess_footholds, plain)
        mpc.scenario = scenario
        last = len(steps) - 1
        j = state.step + last - solution.first_step
        if j == len(solution.horizon.footholds) - 1:
            iterate = solution.horizon.footholds[j][:2]
            mine = np.hypot(*(guess[last][:2] - iterate))
            theirs = np.hypot(*(plain[last][:2] - iterate))
            assert mine <= theirs + 1e-12
            nearer += int(mine < theirs - 1e-9)
            checked += 1
    assert checked >= 1 and nearer >= 1, (checked, nearer)
