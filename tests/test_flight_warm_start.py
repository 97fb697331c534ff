"""The warm start of horizons with a flight (`mpc.flight_warm_start`,
`reactive/flight_guess`): the landing's c̈ past the last horizon's end taken by phase,
the samples it covers left as they were, walking horizons untouched, and on jump_slope
fewer first iterates refused on Eq. (7)'s moment rows."""

from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.reactive.flight_guess import landing_accelerations_eq1
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _with(mpc: Mpc, on: bool) -> None:
    mpc.scenario = replace(mpc.scenario, mpc=replace(mpc.scenario.mpc, flight_warm_start=on))


def _last(sos, dt, rng):
    """A last solution, one period ago at t = 0, of steps 5, 6, ... (`sos`)."""
    horizon = SimpleNamespace(
        times=np.arange(len(sos) + 1) * dt,
        duration=len(sos) * dt,
        step_of_sample=np.array(sos),
        com_acceleration=rng.normal(size=(len(sos), 3)),
    )
    return SimpleNamespace(horizon=horizon, time=0.0, first_step=5)


def test_landing_accelerations_take_the_step_befores_phase():
    """A last horizon of 3 steps of 4 stance + 3 aerial samples from t = 0, one period
    ago: the new horizon's samples it covers keep their c̈ (the input's); a step's first
    stance sample past its end takes the c̈ of the step before's first sample in the
    last horizon (the same phase); a later one the sample before's."""
    dt, rng = 0.05, np.random.default_rng(3)
    stride = [0, 0, 0, 0, -1, -1, -1]
    sos = [j if s >= 0 else -1 for j in range(3) for s in stride]
    last = _last(sos, dt, rng)
    steps = [(3, 3), (4, 3), (4, 3), (1, 0)]  # step 8 enters with its landing sample
    acc = np.zeros((21, 3))
    acc[:20] = last.horizon.com_acceleration[1:]
    out = landing_accelerations_eq1(acc, last, 5, steps, dt)
    np.testing.assert_array_equal(out[:20], acc[:20])
    before = sos.index(2)  # step 7's first sample, the step before step 8
    np.testing.assert_array_equal(out[20], last.horizon.com_acceleration[before])
    assert not acc[20].any()  # the input is kept
    # The last horizon held step 8's first sample: its second one holds that c̈.
    last = _last(sos + [3], dt, rng)
    steps = [(3, 3), (4, 3), (4, 3), (2, 0)]
    acc = np.zeros((22, 3))
    acc[:21] = last.horizon.com_acceleration[1:]
    out = landing_accelerations_eq1(acc, last, 5, steps, dt)
    np.testing.assert_array_equal(out[:21], acc[:21])
    np.testing.assert_array_equal(out[21], acc[20])


def _periods(mpc, periods):
    """MPC periods from the plan's start along the MPC's own prediction; yields the
    state and `_spec` arguments of each next period."""
    c, v, _ = mpc.plan.sample(0.0)
    state, t = mpc.initial_state(), 0.0
    for _ in range(periods):
        desired = np.tile(mpc.plan.sample(t)[1], (mpc.horizon_samples, 1))
        state, solution = mpc.solve(state, c, v, desired, t, t=t)
        assert solution.success
        t += mpc.dt
        c, v, _ = solution.horizon.sample(t)
        steps = mpc._kept_horizon_steps(state)
        fixed = state.foothold if state.sample_in_step > 0 or state.foothold_measured else None
        yield state, (state, steps, c, v, desired, t, fixed)


def test_walking_horizons_are_left_as_they_are():
    """walk_flat (no flight): the option changes neither the guess nor the shifted
    multipliers of any period."""
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    mpc = Mpc(scenario, plan_long_term(scenario).plan)
    for state, args in _periods(mpc, 12):
        specs, duals = [], []
        for on in (False, True):
            _with(mpc, on)
            spec = mpc._spec(*args)
            specs.append(spec)
            form = mpc._cache[mpc._key(args[1], args[6], spec)]
            form._dual_maps = {}
            duals.append(mpc._shifted_multipliers(form, state))
        _with(mpc, False)
        np.testing.assert_array_equal(specs[0].guess_accelerations, specs[1].guess_accelerations)
        np.testing.assert_array_equal(specs[0].guess_footholds, specs[1].guess_footholds)
        if duals[0] is not None:
            np.testing.assert_array_equal(duals[0], duals[1])


@pytest.fixture(scope="module")
def jump_mpc():
    scenario = load_scenario(SCENARIOS / "jump_slope.yaml")
    return Mpc(scenario, plan_long_term(scenario).plan)


def test_flight_guess_keeps_the_iterates_last_foothold_and_the_covered_samples(jump_mpc):
    """jump_slope (every horizon has a flight): with the option the guess's last
    foothold is the last horizon's own for that step, the c̈ of every sample the last
    horizon covers is the one without the option, and every multiplier the default
    shifts is shifted alike (the option only fills rows the default leaves at 0)."""
    mpc = jump_mpc
    checked = 0
    for state, args in _periods(mpc, 16):
        steps = args[1]
        out = {}
        for on in (False, True):
            _with(mpc, on)
            spec = mpc._spec(*args)
            form = mpc._cache[mpc._key(steps, args[6], spec)]
            form._dual_maps = {}
            out[on] = (spec, mpc._shifted_multipliers(form, state))
        _with(mpc, False)
        last = state.last
        j = state.step + len(steps) - 1 - last.first_step
        if j == len(last.horizon.footholds) - 1:
            np.testing.assert_array_equal(
                out[True][0].guess_footholds[-1][:2], last.horizon.footholds[j][:2]
            )
            checked += 1
        a_off, a_on = out[False][0].guess_accelerations, out[True][0].guess_accelerations
        changed = np.flatnonzero(np.any(a_off != a_on, axis=1))
        covered = int(round((last.horizon.times[-1] - last.time) / mpc.dt)) - 1
        assert changed.size == 0 or changed.min() >= covered, (changed, covered)
        d_off, d_on = out[False][1], out[True][1]
        if d_off is not None:
            kept = d_off != 0
            np.testing.assert_array_equal(d_on[kept], d_off[kept])
    assert checked >= 4


def test_fewer_first_iterates_refused_on_a_flying_trot(jump_mpc, monkeypatch):
    """Over jump_slope's first 30 periods (two strides, each a landing entering the
    horizon's end) the real-time test refuses fewer iterates with the option: the
    guess is nearer the QP's answer, so less linearization error stays on Eq. (7)'s
    moment rows."""
    refused = {}
    original = SqpSolver._real_time_acceptable

    def counted(self, viol, stage, opts):
        ok = original(self, viol, stage, opts)
        refused[key] += 0 if ok else 1
        return ok

    monkeypatch.setattr(SqpSolver, "_real_time_acceptable", counted)
    for key in (False, True):
        refused[key] = 0
        _with(jump_mpc, key)
        for _ in _periods(jump_mpc, 30):
            pass
    _with(jump_mpc, False)
    assert refused[True] < refused[False], refused
