"""The take-off held on the plan's along-path phase (scenario.MpcTakeoffPhase,
reactive/timing.takeoff_hold): a stance a flight follows is held one sample per period
while the CoM's long-term time trails the MPC's clock, within its bounds, and the
horizon that follows takes off that much later."""

import types

import numpy as np
import pytest

from drake_locomotion.reactive.mpc import Mpc, MpcState
from drake_locomotion.reactive.timing import takeoff_hold
from drake_locomotion.scenario import MpcTakeoffPhase, ScenarioError, load_scenario

DT = 0.05
# Four walking steps of 10 stance samples, then a flying step (8 stance, 6 aerial),
# then walking again.
LAYOUT = [(10, 0)] * 4 + [(8, 6)] + [(10, 0)] * 3


def _fake_mpc(layout=LAYOUT):
    starts = np.concatenate([[0.0], np.cumsum([(a + b) * DT for a, b in layout])[:-1]])

    def step_layout(j, plan_step=None):
        n_st, n_ae = layout[min(j if plan_step is None else plan_step, len(layout) - 1)]
        return n_st, n_ae, "trot", "diagonal", j % 2

    return types.SimpleNamespace(
        _step_layout=step_layout, _step_starts=starts, dt=DT, horizon_samples=30
    )


def _state(step, sample, held=0):
    return MpcState(step=step, plan_step=step, sample_in_step=sample, stance_cut=-held, held=held)


def _tau_behind(mpc, state, lag):
    """The long-term time of a CoM `lag` [s] behind the clock's phase."""
    return mpc._step_starts[state.step] + (state.sample_in_step - state.held) * DT - lag


def test_unset_changes_nothing():
    mpc, state = _fake_mpc(), _state(4, 2)
    assert takeoff_hold(None, mpc, state, _tau_behind(mpc, state, 0.2)) is state


def test_a_lagging_take_off_stance_is_held_and_takes_off_one_sample_later():
    mpc, phase = _fake_mpc(), MpcTakeoffPhase()
    state = _state(4, 2)
    held = takeoff_hold(phase, mpc, state, _tau_behind(mpc, state, 0.06))
    assert (held.stance_cut, held.held) == (-1, 1)
    before, after = Mpc._horizon_steps(mpc, state), Mpc._horizon_steps(mpc, held)
    # The stance in progress lasts one sample more; the flight that follows keeps its
    # length, and the horizon its number of samples.
    assert after[0][0] == before[0][0] + 1
    assert after[0][1] == before[0][1] == 6
    assert sum(s[0] + s[1] for s in after) == sum(s[0] + s[1] for s in before) == 30


def test_no_hold_within_the_lag_in_the_first_sample_or_in_the_push_off():
    mpc, phase = _fake_mpc(), MpcTakeoffPhase(min_lag=0.025, push_samples=3)
    on_time = _state(4, 2)
    assert takeoff_hold(phase, mpc, on_time, _tau_behind(mpc, on_time, 0.02)) is on_time
    first = _state(4, 0)
    assert takeoff_hold(phase, mpc, first, _tau_behind(mpc, first, 0.2)) is first
    # Samples 5-7 of the 8 are the push-off.
    push = _state(4, 5)
    assert takeoff_hold(phase, mpc, push, _tau_behind(mpc, push, 0.2)) is push
    last_before = _state(4, 4)
    assert takeoff_hold(phase, mpc, last_before, _tau_behind(mpc, last_before, 0.2)).held == 1


def test_holds_are_bounded_per_stance():
    mpc, phase = _fake_mpc(), MpcTakeoffPhase(max_hold_samples=2)
    state = _state(4, 1)
    for _ in range(5):  # one period at a time, the CoM staying behind
        new = takeoff_hold(phase, mpc, state, _tau_behind(mpc, state, 0.2))
        state = MpcState(**{**new.__dict__, "sample_in_step": new.sample_in_step + 1})
    assert state.held == 2 and state.stance_cut == -2
    # Its phase stood still for the two held samples.
    assert state.sample_in_step - state.held == 1 + 5 - 2


@pytest.mark.parametrize(("lead", "held"), [(0, 0), (1, 1)])
def test_a_walking_stance_is_held_only_within_the_lead(lead, held):
    mpc, phase = _fake_mpc(), MpcTakeoffPhase(lead_stances=lead)
    state = _state(3, 2)  # the walking stance before the flying step
    assert takeoff_hold(phase, mpc, state, _tau_behind(mpc, state, 0.2)).held == held


def test_a_walk_without_flights_is_never_held():
    mpc = _fake_mpc([(10, 0)] * 8)
    phase = MpcTakeoffPhase(lead_stances=10)
    for step in range(8):
        state = _state(step, 3)
        assert takeoff_hold(phase, mpc, state, _tau_behind(mpc, state, 0.5)) is state


def test_the_scenario_node_loads_and_bad_values_are_one_error():
    assert load_scenario().mpc.takeoff_phase is None
    s = load_scenario(scenario_text="{mpc: {takeoff_phase: {lead_stances: 3}}}")
    assert s.mpc.takeoff_phase == MpcTakeoffPhase(lead_stances=3)
    bad = ("{max_hold_samples: -1}", "{push_samples: -1}", "{min_lag: .nan}", "{hold: 1}")
    for text in (*bad, "{terminal_at_clock: 3}"):
        with pytest.raises(ScenarioError) as err:
            load_scenario(scenario_text=f"{{mpc: {{takeoff_phase: {text}}}}}")
        assert "mpc.takeoff_phase." in str(err.value) and "\n" not in str(err.value)


def test_the_clock_time_stands_still_over_held_samples():
    mpc = _fake_mpc()
    start = mpc._step_starts[4]
    assert Mpc._clock_time(mpc, _state(4, 3)) == pytest.approx(start + 3 * DT)
    assert Mpc._clock_time(mpc, _state(4, 5, held=2)) == pytest.approx(start + 3 * DT)
