"""The QP path's per-iteration numbers on their nonzero contributions (`qp_nonzeros`,
`qp_patterns.matvec`, `QpStructure.evaluate` with known values) are the full sums to the
bit, and the full sums are the curvature and the products they stand for; the MPC's
kept horizons and schedules are the ones it would make again."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from drake_locomotion.gait import schedule_from_steps
from drake_locomotion.planning.formulation import build_program
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.qp_nonzeros import JacobianGather
from drake_locomotion.planning.qp_patterns import matvec
from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.reactive.mpc import Mpc, MpcState
from drake_locomotion.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(scope="module")
def walk():
    """The long-term walk_flat program's QP structure, its plan and the point of its guess."""
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    result = plan_long_term(scenario)
    form = build_program(result.spec)
    S = SqpSolver(form.prog).structure
    return scenario, result.plan, S, form.prog.GetInitialGuess(form.prog.decision_variables())


def _all_contributions(S, nu, delta):
    """H's projected data summed over every contribution, zeros included (the sum the
    nonzero path must equal)."""
    q, o = S.quad, S._h_offsets
    assert not S.generic and len(o) == 5  # cost, rows, augmentation, diagonal
    values = np.zeros(o[-1])
    values[o[0] : o[1]] = S._cost_values
    er, ei, ej = S._quad_entries
    Qp, Qm = q.Q_plus[er, ei, ej], q.Q_minus[er, ei, ej]
    values[o[1] : o[2]] = np.abs(nu[er]) * np.where(nu[er] > 0.0, Qp, Qm)
    values[o[3] : o[4]] = delta + 0.0
    return S.H.assemble(values)


def _same_bits(a, b) -> bool:
    return a.shape == b.shape and bool(
        np.all((a == b) | (np.isnan(a) & np.isnan(b))) and np.all(np.signbit(a) == np.signbit(b))
    )


def test_the_projected_hessian_is_every_contributions_sum_and_the_psd_curvature(walk):
    _scenario, _plan, S, z = walk
    g, _jac, grads, G_gen = S.evaluate(z)
    rng = np.random.default_rng(3)
    nu = rng.normal(size=S.quad.m)
    nu[::7] = 0.0  # rows without a multiplier
    for delta in (1e-6, 0.0, 1e-6):  # the diagonal rewritten when δ changes
        data = S.hessian_data("projected", nu, np.zeros(0), grads, G_gen, 0.0, delta)
        assert _same_bits(data, _all_contributions(S, nu, delta))
    # The sum is H = P + Σ_i PSD(ν_i Q_i) + δ I, the PSD part by eigendecomposition.
    n, q = S.n, S.quad
    H = S.P.toarray() + 1e-6 * np.eye(n)
    for i in range(q.m):
        ids = q.idx[i][q.mask[i]]
        w, V = np.linalg.eigh(nu[i] * q.Q[i][: len(ids), : len(ids)])
        H[np.ix_(ids, ids)] += (V * np.maximum(w, 0.0)) @ V.T
    U = S.H.matrix(data).toarray()
    np.testing.assert_allclose(np.triu(U) + np.triu(U, 1).T, H, atol=1e-9)
    # Non-finite multipliers take every contribution (NaN where the full sum has it).
    nu[0] = np.nan
    data = S.hessian_data("projected", nu, np.zeros(0), grads, G_gen, 0.0, 1e-6)
    assert _same_bits(data, _all_contributions(S, nu, 1e-6)) and np.isnan(data).any()


def test_the_gathered_jacobians_are_the_assembled_ones(walk):
    _scenario, _plan, S, z = walk
    _g, jac, *_ = S.evaluate(z)
    assert JacobianGather.make(S) is not None  # one contribution per slot here
    jac = jac.copy()
    jac[::5] = -0.0  # a -0.0 sums to +0.0
    jE, jI = S.jacobians(jac)
    assert _same_bits(jE.data, S.JE.assemble(jac[S._jac_is_eq]))
    assert _same_bits(jI.data, S.JI.assemble(jac[~S._jac_is_eq]))


def test_matvec_is_scipys_product_to_the_bit():
    rng = np.random.default_rng(1)
    A = sp.random(40, 30, density=0.2, random_state=2, format="csr")
    x = rng.normal(size=30)
    for M in (A, A.tocsc()):
        assert _same_bits(matvec(M, x), M @ x)
        np.testing.assert_allclose(matvec(M, x), M.toarray() @ x, rtol=1e-12)
    strided = np.repeat(x, 2)[::2]  # not contiguous: scipy's `@` itself
    assert _same_bits(matvec(A, strided), A @ strided)
    assert _same_bits(matvec(A.tocoo(), x), A @ x)


def test_an_evaluation_with_known_values_is_the_full_one(walk):
    _scenario, _plan, S, z = walk
    full = S.evaluate(z)
    known = S.evaluate(z, S.values(z))
    for a, b in zip(full[:3], known[:3]):
        assert _same_bits(a, b)


def test_replaced_state_is_dataclasses_replace():
    state = MpcState(step=3, foothold=np.ones(3), qp_mode="soft")
    a, b = state.replaced(step=4, held=1), replace(state, step=4, held=1)
    assert type(a) is MpcState and a.__dict__.keys() == b.__dict__.keys()
    assert all(a.__dict__[k] is b.__dict__[k] for k in ("foothold", "last", "qp_mode"))
    assert (a.step, a.held, state.step) == (4, 1, 3)
    with pytest.raises(TypeError, match="no field"):
        state.replaced(stepp=1)


def test_kept_horizons_and_schedules_are_the_ones_made_again(walk):
    scenario, plan, _S, _z = walk
    mpc = Mpc(scenario, plan)
    for step in range(3):
        for sample in range(6):
            state = MpcState(step=step, plan_step=step, sample_in_step=sample)
            steps = mpc._kept_horizon_steps(state)
            assert steps == mpc._horizon_steps(state)
            schedule = mpc._schedule_of(steps)
            assert schedule is mpc._schedule_of(list(steps))
            fresh = schedule_from_steps(steps, mpc.dt)
            assert schedule.steps == fresh.steps
            np.testing.assert_array_equal(schedule.step_of_sample, fresh.step_of_sample)
            with pytest.raises(ValueError):
                schedule.step_of_sample[0] = 0  # shared between periods: read-only
    layouts, horizons = mpc._layouts, mpc._horizons
    assert layouts and horizons
    mpc.reset(plan)  # a new plan: its layouts and horizons made again
    assert mpc._layouts is not layouts and mpc._horizons is not horizons


def test_a_partial_refresh_keeps_the_written_linear_costs(walk):
    """`set_linear_costs` writes the velocity references without touching the program;
    a later `refresh` of another cost binding sums the linear costs again, from the
    written numbers (not the program's)."""
    scenario, plan, _S, _z = walk
    mpc = Mpc(scenario, plan)
    form = next(iter(mpc._cache.values()))
    S, writer = form.sqp_solver().structure, form._qp_writer
    spec = form.spec
    moved = replace(spec, reference_velocity=spec.reference_velocity * 1.3 + 0.01)
    built_q = S.q.copy()
    assert mpc._write(form, moved)
    written_q = S.q.copy()
    assert not np.array_equal(written_q, built_q)
    other = next(
        b
        for i, (b, _ids) in enumerate(S._costs)
        if i not in set(writer.velocity) | set(writer.terminal)
    )
    assert S.refresh([other])
    np.testing.assert_array_equal(S.q, written_q)
