"""The MPC period's kept arrays and shared work (round 18's glue cuts) give the numbers
the work done afresh gives: Eq. (9)'s measured first-stance bounds from one landing state
(`step_guess.measured_leg_bounds`) against each bound computed alone, the real-time
test's arrays past the first stage (`SqpAcceptance._past_stage`), the linear-cost slots
(`QpStructure._cost_slots`) and the push estimate's fade (`PushEstimate._push_fade`)."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import drake_locomotion.reactive.mpc_spec as mpc_spec
from drake_locomotion.planning.sqp_acceptance import SqpAcceptance
from drake_locomotion.reactive import step_guess as G
from drake_locomotion.reactive.push_estimate import PushEstimate

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


class _Acceptance(SqpAcceptance):
    """The real-time test on a given tolerance (array or float) past the first stage."""

    def __init__(self):
        self.tol = 0.1

    def _horizon_tolerances(self, opts):
        return self.tol


def _direct(viol, stage, tol, opts) -> bool:
    """The real-time test written out (the rows past the stage against `tol`)."""
    rest = viol[~stage]
    tol = tol if isinstance(tol, float) else tol[~stage]
    return float(viol[stage].max(initial=0.0)) <= opts.real_time_tolerance and bool(
        np.all(rest <= tol)
    )


def test_the_real_time_test_follows_its_stage_and_tolerances():
    """Calls with new stage masks and new tolerances (arrays and floats, in turn) give
    the test computed afresh: a kept array is never read for another stage or tol."""
    rng = np.random.default_rng(5)
    opts = SimpleNamespace(real_time_tolerance=0.05)
    acc = _Acceptance()
    stages = [rng.random(40) < 0.2 for _ in range(3)]
    tols = [0.1, 0.3, rng.uniform(0.05, 0.4, 40), rng.uniform(0.05, 0.4, 40)]
    outcomes = set()
    for _ in range(60):
        stage, acc.tol = stages[rng.integers(3)], tols[rng.integers(4)]
        viol = rng.uniform(0.0, 0.2, 40) * (rng.random(40) < 0.08)
        want = _direct(viol, stage, acc.tol, opts)
        assert acc._real_time_acceptable(viol, stage, opts) == want
        outcomes.add(want)
    assert outcomes == {True, False}  # both answers were tested


def test_the_push_fade_is_the_formula_at_every_horizon_length():
    """`_predicted_push` with the kept fade equals exp(-t_k / τ) ê at each N, the
    lengths alternating, and the kept fade is not writable."""
    est = PushEstimate()
    est.dt, est.push_estimate = 0.05, SimpleNamespace(fade_time=0.3)
    state = SimpleNamespace(push_estimate=np.array([0.4, -0.2, 0.0]))
    for n in (30, 42, 30, 1, 42):
        t_mid = (np.arange(n) + 0.5) * est.dt
        want = np.exp(-t_mid / 0.3)[:, None] * state.push_estimate[None, :]
        got = est._predicted_push(state, n)
        np.testing.assert_array_equal(got, want)
        assert got.shape == (n, 3)
    with pytest.raises(ValueError):
        est._push_fade(30)[0, 0] = 1.0


def test_the_linear_cost_slots_follow_the_offsets():
    """`set_linear_costs` through the kept slots writes where the offsets say, also
    after the offsets were replaced (a re-read of the costs) and for a new index array."""
    from drake_locomotion.planning.qp_structure import QpStructure

    S = QpStructure.__new__(QpStructure)
    S._lc_off = np.array([0, 2, 4, 6, 8])
    S._lc_vals = np.zeros(8)
    S._lc_const = np.zeros(4)
    S._lc_ids = np.arange(8) % 3
    S.n = 3
    S._costs_written = []
    S._cost_linear = [(np.zeros(2, int), np.zeros(2), 0.0)] * 4
    costs = np.array([1, 3])
    S.set_linear_costs((costs, np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([5.0, 6.0])))
    np.testing.assert_array_equal(S._lc_vals, [0, 0, 1, 2, 0, 0, 3, 4])
    S._lc_off = np.array([0, 2, 2, 4, 8])  # the costs re-read: other offsets
    S._lc_vals[:] = 0.0
    S.set_linear_costs((costs, np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([5.0, 6.0])))
    np.testing.assert_array_equal(S._lc_vals, [0, 0, 1, 2, 3, 4, 0, 0])
    np.testing.assert_array_equal(S.q, np.bincount(S._lc_ids, S._lc_vals, minlength=3))


@pytest.mark.slow
def test_measured_leg_bounds_from_one_landing_state_equal_each_bound_alone(monkeypatch):
    """Over point-mass jump_slope (landings and take-offs every stride) every period's
    Eq. (9) and Eq. (8) first-stance bounds equal those of `first_stance_leg_length_min`,
    `first_stance_height_min`, `takeoff_leg_length_max` and `landing_leg_length_max`
    called alone, as the MPC called them before; some periods are landings and some
    take-offs."""
    from dataclasses import replace

    from drake_locomotion.planning.long_term import plan_long_term
    from drake_locomotion.reactive.mpc import Mpc
    from drake_locomotion.scenario import load_scenario
    from drake_locomotion.simulation import run

    scenario = load_scenario(SCENARIOS / "jump_slope.yaml")
    scenario = replace(scenario, mpc=replace(scenario.mpc, landing_height_min=True))
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    seen = {"landing": 0, "takeoff": 0, "walking": 0}
    shared = mpc_spec.measured_leg_bounds

    def checked(spec, m, state, steps, fixed, guess):
        shared(spec, m, state, steps, fixed, guess)
        after = state.plan_step > 0 and m._step_layout(state.plan_step - 1)[1] > 0
        halves = 0.5 * np.asarray(spec.support_lines, dtype=float)[:, :2]
        c0, v0, robot, h = (
            spec.initial_position,
            spec.initial_velocity,
            spec.robot,
            spec.headings[0],
        )
        landing = (c0, v0, fixed, guess, robot, steps, m.dt, after, m.terrain)
        low = G.first_stance_leg_length_min(*landing, h, halves)
        height = G.first_stance_height_min(*landing, h)
        vz = G.plan_takeoff_vz(m.plan, state.plan_step)
        shift = G._shift(m.terrain, fixed, halves, 0, robot) if fixed is not None else 0.0
        takeoff = G.takeoff_leg_length_max(c0, v0, fixed, robot, steps, m.dt, vz, shift)
        landed = G.landing_leg_length_max(*landing, h, halves)
        uppers = [r for r in (takeoff, landed) if r is not None]
        assert spec.first_step_leg_length_min == low
        assert spec.first_step_height_min == height
        assert spec.first_step_leg_length_max == (max(uppers) if uppers else None)
        seen["landing" if low is not None else "walking"] += 1
        seen["takeoff"] += takeoff is not None

    monkeypatch.setattr(mpc_spec, "measured_leg_bounds", checked)
    result = run(scenario, plan, mpc=mpc, progress=False)
    assert result.mpc_failures == 0
    assert seen["landing"] > 0 and seen["takeoff"] > 0 and seen["walking"] > 0
