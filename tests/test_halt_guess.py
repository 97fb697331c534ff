"""The warm start of a halting MPC (`mpc.halt_foothold_at_com`): while the vector field
halts the robot (zero desired velocity, the terminal pull at the measured CoM), the
footholds the guess takes from the long-term plan keep the plan's foothold-to-CoM offset
about the CoM the horizon's reference predicts, instead of assuming the plan's speed
from the reference time on; outside a halt, and with the option off, the guess is
main's to the bit."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.reactive.warm_footholds import reference_foothold, xy_gap
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
ON = "{mpc: {halt_foothold_at_com: true}}"
# The plain guess: every halting guess option off (`halt_foothold_at_com_after_applied`
# is the default since round 19).
OFF = "{mpc: {halt_foothold_at_com_after_applied: false}}"


def _switched(scenario, on: bool):
    """`scenario` with `halt_foothold_at_com` set to `on` and the narrower options off."""
    mpc = replace(scenario.mpc, halt_foothold_at_com=on, halt_foothold_at_com_after_applied=False)
    return replace(scenario, mpc=mpc)


def test_a_halting_guess_keeps_the_plans_foothold_to_com_offset_about_the_measured_com():
    """walk_flat along the MPC's own prediction, then each period's warm start formed as
    a halt forms it (zero desired velocity): the plan-made footholds (the horizon's last
    step, and none of the footholds the last horizon planned before it) stand where the
    plan's foothold stands relative to the plan's CoM at that step's middle, about the
    measured CoM (a halted reference predicts no motion); not halting, or with the option
    off, the guess is the default's to the bit."""
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml", scenario_text=ON)
    mpc = Mpc(scenario, plan_long_term(scenario).plan)
    H = mpc.horizon_samples
    c, v, _ = mpc.plan.sample(0.0)
    state, t = mpc.initial_state(), 0.0
    checked = 0
    for _ in range(12):
        state, solution = mpc.solve(state, c, v, np.tile(v, (H, 1)), t, t=t)
        assert solution.success
        t += mpc.dt
        c, v, _ = solution.horizon.sample(t)
        steps = mpc._horizon_steps(state)
        fixed = state.foothold if state.sample_in_step > 0 or state.foothold_measured else None
        still = np.zeros((H, 3))
        args = (state, steps, c, v, still, t, fixed)
        halting = mpc._spec(*args, True).guess_footholds
        moving = mpc._spec(*args, False).guess_footholds
        mpc.scenario = _switched(scenario, False)
        off_halting = mpc._spec(*args, True).guess_footholds
        off_moving = mpc._spec(*args, False).guess_footholds
        mpc.scenario = scenario
        assert np.array_equal(moving, off_moving) and np.array_equal(off_halting, off_moving)
        last = len(steps) - 1
        mid = (sum(n_st + n_ae for n_st, n_ae, *_ in steps[:last]) + steps[last][0] / 2) * mpc.dt
        planned = reference_foothold(mpc.plan, t + mid)
        planned_com = mpc.plan.sample(t + mid)[0]
        np.testing.assert_allclose(
            halting[last][:2] - c[:2], planned[:2] - planned_com[:2], atol=1e-12
        )
        # The footholds the last horizon planned before its last one are its own.
        np.testing.assert_array_equal(halting[:last], moving[:last])
        checked += 1
    assert checked == 12


@pytest.mark.slow
@pytest.mark.parametrize("on", [True, False])
def test_big_push_halting_guesses_land_near_the_solved_footholds(on):
    """Point-mass big_push: the push drives the CoM out of the convergence space and the
    robot halts for 0.75 s. In every halting period whose horizon's last foothold comes
    from the plan, the default guess (the plan's foothold offset to the measured CoM at
    the reference time: the plan's speed from there on) is 0.6-0.8 m from the foothold
    the MPC solves for; the halting guess lands within 0.15 m of it, and nearer than the
    default's in every such period but the first (whose other footholds are still the
    tracking horizon's)."""
    scenario = load_scenario(SCENARIOS / "big_push.yaml", scenario_text=ON if on else OFF)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    spec_of, solve = mpc._spec, mpc.solve
    seen: list = []
    current: dict = {}

    def spec(*args):
        out = spec_of(*args)
        if len(args) == 8 and args[7]:
            current["guess"] = np.array(out.guess_footholds)
            mpc.scenario = _switched(scenario, not on)
            current["other"] = np.array(spec_of(*args).guess_footholds)
            mpc.scenario = scenario
        return out

    def solved(*args, **kwargs):
        current.clear()
        state, solution = solve(*args, **kwargs)
        if "guess" in current:
            assert solution.success
            seen.append((current["guess"], current["other"], solution.horizon.footholds))
        return state, solution

    mpc._spec, mpc.solve = spec, solved
    result = run(scenario, plan, mpc=mpc, progress=False)
    assert result.success
    assert len(seen) >= 10
    for k, (guess, other, feet) in enumerate(seen):
        mine, default = (guess, other) if on else (other, guess)
        if len(mine) != len(feet):
            continue
        near, far = xy_gap(mine[-1], feet[-1]), xy_gap(default[-1], feet[-1])
        if on:
            assert near <= 0.15, (k, near)
            if k > 0:
                assert near < far, (k, near, far)
        else:
            assert far >= 0.5, (k, far)


def _recorded_big_push(text):
    """Point-mass big_push with `text` merged over it: per solve the halting flag, the
    applied c̈, and in halting periods the warm start's footholds with the option as
    given and with both halt options off, and the solved footholds."""
    scenario = load_scenario(SCENARIOS / "big_push.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    spec_of, solve = mpc._spec, mpc.solve
    off = replace(
        scenario.mpc,
        halt_foothold_at_com=False,
        halt_foothold_at_com_after_first=False,
        halt_foothold_at_com_after_applied=False,
    )
    periods: list = []
    current: dict = {}

    def spec(*args):
        out = spec_of(*args)
        if len(args) == 8 and args[7]:
            current["guess"] = np.array(out.guess_footholds)
            mpc.scenario = replace(scenario, mpc=off)
            current["default"] = np.array(spec_of(*args).guess_footholds)
            mpc.scenario = scenario
        return out

    def solved(*args, halt=False, **kwargs):
        current.clear()
        state, solution = solve(*args, halt=halt, **kwargs)
        assert solution.success
        periods.append((halt, solution.acceleration.copy(), dict(current), solution))
        return state, solution

    mpc._spec, mpc.solve = spec, solved
    result = run(scenario, plan, mpc=mpc, progress=False)
    return result, periods


@pytest.mark.slow
def test_after_first_halting_period_the_guess_stands_about_the_measured_com():
    """`mpc.halt_foothold_at_com_after_first` on point-mass big_push (the push drives the
    CoM out of the convergence space; the robot halts for 0.75 s): the run reaches the
    target; every solve up to and including the halt's first period applies the
    plain guess's c̈ to the bit (every halting guess option off) and that period's guess
    is the plain one (the warm start is the tracking horizon's); in every later halting
    period whose last foothold the plan gives, the guess of that foothold lands within
    0.15 m of the solved one and nearer than the plain guess (0.6-0.8 m off)."""
    result, periods = _recorded_big_push("{mpc: {halt_foothold_at_com_after_first: true}}")
    default, base = _recorded_big_push(OFF)
    assert result.success and default.success
    halting = [k for k, p in enumerate(periods) if p[0]]
    assert len(halting) >= 10 and halting[0] == [k for k, p in enumerate(base) if p[0]][0]
    first = halting[0]
    for k in range(first + 1):
        np.testing.assert_array_equal(periods[k][1], base[k][1])
    np.testing.assert_array_equal(periods[first][2]["guess"], periods[first][2]["default"])
    checked = 0
    for k in halting[1:]:
        guess, other = periods[k][2]["guess"], periods[k][2]["default"]
        feet = periods[k][3].horizon.footholds
        if len(guess) != len(feet) or np.array_equal(guess[-1], other[-1]):
            continue
        near, far = xy_gap(guess[-1], feet[-1]), xy_gap(other[-1], feet[-1])
        assert near <= 0.15 and near < far, (k, near, far)
        checked += 1
    assert checked >= 5


def _halting_end_speeds(text):
    """Point-mass big_push with `text` merged over it: per halting period after the
    halt's first, the measured CoM speed |v0| and the solved horizon's end speed |v_N|
    (xy) [m/s]; and whether the run reached its target."""
    scenario = load_scenario(SCENARIOS / "big_push.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    solve, out, previous = mpc.solve, [], [False]

    def solved(state, c0, v0, *args, halt=False, **kwargs):
        state, solution = solve(state, c0, v0, *args, halt=halt, **kwargs)
        if halt and previous[0]:
            assert solution.success
            end = np.linalg.norm(solution.horizon.com_velocity[-1, :2])
            out.append((float(np.linalg.norm(np.asarray(v0)[:2])), float(end)))
        previous[0] = halt
        return state, solution

    mpc.solve = solved
    return run(scenario, plan, mpc=mpc, progress=False).success, out


@pytest.mark.slow
def test_with_the_com_guess_after_the_first_every_halting_horizon_stops_the_com():
    """`mpc.halt_foothold_at_com_after_first` on point-mass big_push: every halting
    period after the halt's first applies a horizon that brings the CoM to rest within
    it from the measured state (end speed at most 0.3 of the measured speed; 0.18-0.27
    measured); the plain guess's accepted iterates, whose last foothold is still being
    pulled back from the plan's 0.7-0.8 m ahead, do not in every period (up to 1.7 of
    the measured speed at the halt's end). Both runs reach."""
    reached, on = _halting_end_speeds("{mpc: {halt_foothold_at_com_after_first: true}}")
    reached_main, off = _halting_end_speeds(OFF)
    assert reached and reached_main
    assert len(on) >= 10 and len(off) == len(on)
    for k, (v0, end) in enumerate(on):
        assert end <= 0.3 * v0, (k, v0, end)
    assert any(end > 0.3 * v0 for v0, end in off)


def test_after_a_failed_halting_period_the_guess_is_the_default_again():
    """`mpc.halt_foothold_at_com_after_applied` on walk_flat halted (zero desired
    velocity) after a few tracking periods: while each halting solve is applied, the
    next halting guess is `halt_foothold_at_com_after_first`'s (its last foothold about
    the measured CoM, with the plan's foothold-to-CoM offset); once a period counts as
    failed (or carries an unapplied iterate), the guess is the default's to the bit."""
    text = "{mpc: {halt_foothold_at_com_after_applied: true}}"
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml", scenario_text=text)
    mpc = Mpc(scenario, plan_long_term(scenario).plan)
    H = mpc.horizon_samples
    c, v, _ = mpc.plan.sample(0.0)
    state, t = mpc.initial_state(), 0.0
    first = replace(scenario.mpc, halt_foothold_at_com_after_applied=False)
    options = {
        "after_first": replace(first, halt_foothold_at_com_after_first=True),
        "default": first,
    }
    still = np.zeros((H, 3))
    moved = 0
    for k in range(14):
        halting = k >= 6
        desired = still if halting else np.tile(v, (H, 1))
        state, solution = mpc.solve(state, c, v, desired, t, t=t, halt=halting)
        assert solution.success
        t += mpc.dt
        c, v, _ = solution.horizon.sample(t)
        if not halting:
            continue
        steps = mpc._horizon_steps(state)
        fixed = state.foothold if state.sample_in_step > 0 or state.foothold_measured else None
        failed = replace(state, consecutive_failures=1)
        guesses = {}
        for name, opts in [("applied", scenario.mpc), *options.items()]:
            mpc.scenario = replace(scenario, mpc=opts)
            for which, s in [("ok", state), ("failed", failed)]:
                spec = mpc._spec(s, steps, c, v, still, t, fixed, True)
                guesses[name, which] = spec.guess_footholds
        mpc.scenario = scenario
        np.testing.assert_array_equal(guesses["applied", "ok"], guesses["after_first", "ok"])
        np.testing.assert_array_equal(guesses["applied", "failed"], guesses["default", "ok"])
        last = len(steps) - 1
        if not np.array_equal(guesses["applied", "ok"][last], guesses["default", "ok"][last]):
            mid = (sum(n + a for n, a, *_ in steps[:last]) + steps[last][0] / 2) * mpc.dt
            planned = reference_foothold(mpc.plan, t + mid)
            planned_com = mpc.plan.sample(t + mid)[0]
            np.testing.assert_allclose(
                guesses["applied", "ok"][last][:2] - c[:2],
                planned[:2] - planned_com[:2],
                atol=1e-12,
            )
            moved += 1
    assert moved >= 3
