"""Durations and the number of steps as decisions (issue 13): the dynamics rows at a
variable interval are exact, check.py evaluates every family at the plan's own
intervals, fixed timing builds the program it always built, free durations never cost
more than the fixed ones, flight emerges where walking cannot climb, and the step
count search stops at the fewest steps that plan."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest
from helpers import ROOT, SCENARIOS, WALK_FLAT

from drake_locomotion.gait import build_schedule
from drake_locomotion.planning.check import TOLERANCE, check_plan, step_durations
from drake_locomotion.planning.formulation import build_program
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.problem import long_term_spec
from drake_locomotion.planning.step_count import fewest_steps, with_segment_steps
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.scenario import ScenarioError, load_scenario

FREE = SCENARIOS / "walk_flat_free.yaml"
EMERGENT = SCENARIOS / "step_emergent.yaml"


def _short_walk(timing: str = "", steps: int = 4, target: float = 0.8):
    """A short walking trot on flat ground, with an optional `timing` node."""
    node = f", timing: {timing}" if timing else ""
    return load_scenario(
        WALK_FLAT,
        scenario_text=(
            f"{{gait: {{segments: [{{kind: walking_trot, steps: {steps},"
            f" stance_duration: 0.5{node}}}]}}, task: {{target: [{target}, 0.0]}}}}"
        ),
    )


def _row_values(form, family: str, z: np.ndarray) -> np.ndarray:
    prog = form.prog
    out = []
    for b in form.bindings[family]:
        ids = prog.FindDecisionVariableIndices(b.variables())
        out.append(np.atleast_1d(b.evaluator().Eval(z[ids])) - b.evaluator().lower_bound())
    return np.concatenate(out)


def test_free_dynamics_rows_vanish_on_an_exact_integration():
    """Random piecewise-constant accelerations integrated in closed form over random
    intervals within the bounds make every dynamics row zero (stance rows bilinear in
    (h, c̈), aerial rows with c̈ = g)."""
    scenario = _short_walk("{stance_duration: [0.3, 0.7], aerial_duration: [0.0, 0.2]}")
    spec = long_term_spec(scenario)
    form = build_program(spec)
    x, sched = form.x, spec.schedule
    rng = np.random.default_rng(3)
    h = np.array([rng.uniform(f.interval_min, f.interval_max) for f in sched.free_phases])
    phase = sched.phase_of_sample
    dt = np.where(phase >= 0, h[np.maximum(phase, 0)], sched.dt)
    a = rng.normal(size=(x.num_samples, 3))
    a[~sched.stance] = GRAVITY
    c = np.zeros((x.num_samples + 1, 3))
    v = np.zeros_like(c)
    c[0], v[0] = rng.normal(size=3), rng.normal(size=3)
    for k in range(x.num_samples):
        c[k + 1] = c[k] + dt[k] * v[k] + 0.5 * dt[k] ** 2 * a[k]
        v[k + 1] = v[k] + dt[k] * a[k]
    z = np.array(form.prog.GetInitialGuess(form.decision_variables))
    z[[x.ic(k, i) for k in range(len(c)) for i in range(3)]] = c.ravel()
    z[[x.iv(k, i) for k in range(len(v)) for i in range(3)]] = v.ravel()
    z[[x.ia(k, i) for k in range(len(a)) for i in range(3)]] = a.ravel()
    z[[x.ih(f) for f in range(len(h))]] = h
    np.testing.assert_allclose(_row_values(form, "dynamics", z), 0.0, atol=1e-12)
    # ... and a wrong interval breaks them.
    z[x.ih(0)] *= 1.1
    assert np.max(np.abs(_row_values(form, "dynamics", z))) > 1e-3


def test_fixed_timing_builds_the_fixed_program():
    """No segment with `timing`: no interval variables, one linear dynamics row set,
    no timing rows or duration cost, uniform knot times."""
    spec = long_term_spec(load_scenario(WALK_FLAT))
    assert not spec.schedule.is_timed
    form = build_program(spec)
    assert form.x.h.size == 0
    assert form.bindings["timing"] == [] and form.bindings["duration"] == []
    assert len(form.bindings["dynamics"]) == 1
    np.testing.assert_array_equal(
        spec.schedule.times, np.arange(spec.schedule.num_samples + 1) * spec.schedule.dt
    )
    assert form.prog.num_vars() == form.x.num_vars


def test_pinned_durations_give_the_fixed_plan():
    """Free timing with every bound pinned at the fixed duration plans what fixed
    timing plans (the same optimum, to the solver's tolerance)."""
    fixed = plan_long_term(_short_walk())
    pinned = plan_long_term(_short_walk("{stance_duration: [0.5, 0.5]}"))
    assert fixed.success and pinned.success
    np.testing.assert_allclose(pinned.plan.times, fixed.plan.times, atol=1e-9)
    np.testing.assert_allclose(pinned.plan.com_position, fixed.plan.com_position, atol=1e-5)
    np.testing.assert_allclose(pinned.plan.footholds, fixed.plan.footholds, atol=1e-5)
    np.testing.assert_allclose(pinned.result.cost, fixed.result.cost, rtol=1e-5)


def test_free_durations_cost_no_more_than_fixed_and_check_at_their_intervals():
    fixed = plan_long_term(load_scenario(WALK_FLAT))
    free = plan_long_term(load_scenario(FREE, "walk_flat_free"))
    assert fixed.success and free.success, free.result.status
    # The fixed plan is a point of the free program with the same cost.
    assert free.result.cost <= fixed.result.cost + 1e-9
    stance, aerial = step_durations(free.plan)
    assert np.all((stance >= 0.3 - 1e-9) & (stance <= 0.7 + 1e-9))
    assert np.ptp(np.diff(free.plan.times)) > 1e-3  # the intervals differ
    np.testing.assert_allclose(free.plan.duration, stance.sum() + aerial.sum())
    assert max(free.violations.values()) <= TOLERANCE
    # The check reads the plan's intervals: stretching one knot time breaks dynamics and
    # the timing bounds of the step it falls in.
    broken = dataclasses.replace(free.plan, times=free.plan.times.copy())
    broken.times[5:] += 0.01
    bad = check_plan(broken, free.spec)
    assert bad["dynamics"] > 1e-4
    broken.times[5:] += 0.3
    assert check_plan(broken, free.spec)["timing"] > 0.1


def test_flight_emerges_at_the_step_where_walking_cannot_climb():
    scenario = load_scenario(EMERGENT, "step_emergent")
    res = plan_long_term(scenario)
    assert res.success, (res.result.status, res.violations)
    flights = res.plan.metadata["step_timing"]["flight_steps"]
    assert flights, "no step flies"
    edge, rise = scenario.terrain.step_x, scenario.terrain.step_height
    for j in flights:
        # A flight goes from a lower foothold to a higher one.
        before, after = res.plan.footholds[j], res.plan.footholds[j + 1]
        assert after[2] > before[2] + 0.05
        assert abs(0.5 * (before[0] + after[0]) - edge) < 0.5
        assert res.plan.gait_kinds[j] == "flying_trot"
    # Every flight has c̈ = g (no contact force) over its samples.
    air = ~res.plan.stance
    np.testing.assert_allclose(res.plan.com_acceleration[air], np.tile(GRAVITY, (air.sum(), 1)))
    assert res.plan.footholds[-1, 2] == pytest.approx(rise)
    np.testing.assert_allclose(res.plan.com_position[-1, :2], scenario.task.target, atol=0.05)
    # With the flights taken away the same robot does not climb.
    walking = load_scenario(
        EMERGENT,
        "step_emergent",
        scenario_text="{gait: {segments: [{kind: walking_trot, steps: 11, stance_duration: 0.5,"
        " timing: {stance_duration: [0.3, 0.6]}}]}, solver: {sqp: {max_iterations: 25}}}",
    )
    assert not plan_long_term(walking).success


def test_free_aerial_phases_follow_the_bounds():
    sched = build_schedule(_short_walk("{aerial_duration: [0.0, 0.12]}").gait, 0.05, first_pair=0)
    aerial = [f for f in sched.free_phases if f.aerial]
    # Every step but the last may fly; 0.12 s takes three samples of at most 0.04 s.
    assert [f.step for f in aerial] == [0, 1, 2]
    assert all(f.num_samples == 3 and f.interval_max == pytest.approx(0.04) for f in aerial)
    assert all(f.interval_guess == 0.0 for f in aerial)
    assert not any(f for f in sched.free_phases if not f.aerial)


def test_step_count_search_stops_at_the_fewest_steps_that_plan():
    scenario = _short_walk(steps=5, target=1.0)
    search = fewest_steps(scenario)
    assert search.best is not None and search.best.success
    n = search.scenario.gait.segments[-1].steps
    assert [t.segment_steps for t in search.tries] == list(range(5, 5 - len(search.tries), -1))
    assert search.tries[-1].success is False or n == search.lower_bound
    if search.failed is not None:
        # One step fewer does not plan, also from the scenario's own guess.
        assert not plan_long_term(with_segment_steps(scenario, -1, n - 1)).success
    summary = search.summary()
    assert summary["fewest_steps"] == n
    assert summary["total_time_s"] == pytest.approx(search.best.plan.duration)


@pytest.mark.parametrize(
    ("timing", "words"),
    [
        ("{stance_duration: [0.6, 0.3]}", ["timing.stance_duration", "above max"]),
        ("{stance_duration: [0.3]}", ["timing.stance_duration", "[min, max]"]),
        ("{stance_duration: [0.6, 0.7]}", ["timing.stance_duration", "outside"]),
        ("{aerial_duration: [0.0, 20.0]}", ["timing.aerial_duration"]),
        ("{duration_weight: -1.0}", ["timing.duration_weight"]),
        ("{stance: [0.3, 0.7]}", ["timing.stance", "unknown field"]),
    ],
)
def test_bad_timing_is_one_line_naming_the_field(timing, words, tmp_path):
    text = (
        "walk:\n  gait:\n    segments:\n      - {kind: walking_trot, steps: 4,"
        f" stance_duration: 0.5, timing: {timing}}}\n"
    )
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    for word in words:
        assert word in str(info.value)
    run = subprocess.run(
        [sys.executable, str(ROOT / "apps" / "plan.py"), "--scenario_file", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "bad.yaml" in lines[0]


def test_simulate_runs_free_timing_at_the_solved_durations(tmp_path):
    # apps/simulate.py no longer refuses a free-timing plan: it runs the solved durations
    # on the MPC's grid (simulation.closed_loop_timing) and says which.
    summary = tmp_path / "summary.json"
    run = subprocess.run(
        [
            sys.executable,
            str(ROOT / "apps" / "simulate.py"),
            "--scenario_file",
            str(FREE),
            "--scenario_name",
            "walk_flat_free",
            "--no_figures",
            "--no_progress",
            "--summary_json",
            str(summary),
        ],
        capture_output=True,
        text=True,
        timeout=900,
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr
    line = next(x for x in run.stdout.splitlines() if x.startswith("free timing:"))
    assert "solved (stance, aerial) per step" in line and "0.05 s grid" in line
    assert json.loads(summary.read_text())["success"] is True


def test_plan_app_searches_the_step_count(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text(
        "short:\n  gait:\n    segments:\n      - {kind: walking_trot, steps: 5,"
        " stance_duration: 0.5}\n  task: {start: [0.0, 0.0], target: [1.0, 0.0]}\n"
    )
    summary = tmp_path / "s.json"
    run = subprocess.run(
        [
            sys.executable,
            str(ROOT / "apps" / "plan.py"),
            "--scenario_file",
            str(path),
            "--fewest_steps",
            "--no_figures",
            "--summary_json",
            str(summary),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr
    data = json.loads(summary.read_text())
    search = data["step_count_search"]
    tries = search["tries"]
    assert tries[0]["segment_steps"] == 5 and tries[0]["success"]
    assert search["fewest_steps"] == data["num_steps"] < 5
    assert search["total_time_s"] == pytest.approx(data["duration_s"])
    assert data["success"]
