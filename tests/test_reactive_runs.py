"""The paper's reactive scenarios closed-loop on the point mass (Sec. 5.3, Fig. 10-11):
what the README reports for them is checked here, and a push the model cannot absorb
ends the run within a bounded number of re-plans."""

from pathlib import Path

import numpy as np
import pytest

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

pytestmark = pytest.mark.slow


def _run(name: str, text: str = "{}"):
    scenario = load_scenario(SCENARIOS / f"{name}.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    return scenario, plan, run(scenario, plan, progress=False)


def test_push_recovery_reaches_the_target_with_every_mpc_solve_applied():
    scenario, plan, result = _run("push_recovery")
    assert result.success, result.termination
    assert result.final_position_error < scenario.simulation.target_tolerance
    assert result.mpc_failures == 0
    assert result.replans == 0
    assert result.max_deviation < scenario.vector_field.convergence_distance
    # The pushes did act, and the robot is late by less than the paper's ~2 s.
    assert np.any(result.push_active)
    assert result.time_shift_s < 2.0


def test_online_obstacle_is_never_entered():
    scenario, plan, result = _run("online_obstacle")
    assert result.success, result.termination
    assert result.mpc_failures == 0
    assert result.smallest_obstacle_clearance is not None
    assert result.smallest_obstacle_clearance >= -1e-6


def test_big_push_halts_replans_and_reaches_the_target():
    scenario, plan, result = _run("big_push")
    assert result.success, result.termination
    assert len(result.halt_times) >= 1
    assert result.replans >= 1
    assert result.max_deviation > scenario.vector_field.convergence_distance
    # Every MPC period after the lateral push applies a solution of its own: the CoP
    # stays within the foot radius of the support line (mpc.support_line).
    assert result.mpc_failures == 0


# push_levels' case c0036 (scenarios/sweeps/push_levels.yaml): 3x the paper's push,
# forward-left, for one step, on a 10-step walk.
_PUSH_3X = (
    "{gait: {segments: [{kind: walking_trot, steps: 10, stance_duration: 0.5}]},"
    " task: {target: [2.5, 0.0]}, simulation: {time_limit: 10.0, pushes:"
    " [{time_window: [1.0, 1.5], acceleration: [0.779422863, 0.45, 0.0]}]}}"
)


def test_a_3x_push_across_the_support_line_is_recovered_with_every_solve_applied():
    """With the foot's strip (mpc.support_line) every period applies its own solution
    and the target is reached; with the long-term plan's narrower strip (12.5 mm) in
    the MPC the same push makes its horizon infeasible within a step (the robot fell,
    2026-12-16)."""
    scenario, plan, result = _run("push_recovery", _PUSH_3X)
    assert result.success, result.termination
    assert result.mpc_failures == 0
    assert result.replans == 0
    narrow = (
        _PUSH_3X[:-1] + ", mpc: {support_line: {half_width: 0.0125,"
        " current_sample_half_width: 0.0125}}}"
    )
    scenario, plan, result = _run("push_recovery", narrow)
    assert result.mpc_failures > 0


def test_an_unrecoverable_push_ends_within_the_replan_budget():
    """A shove far beyond the CoP box and step bounds, again after every re-plan: the run
    stops re-planning after mpc.max_replans and ends, saying why, long before its time
    limit."""
    text = (
        "{mpc: {max_replans: 2}, simulation: {time_limit: 60.0, pushes: ["
        "{time_window: [0.5, 60.0], acceleration: [0.0, 3.0, 0.0]}]}}"
    )
    scenario, plan, result = _run("big_push", text)
    assert not result.success
    assert result.replans + result.replan_failures <= 2
    assert result.sim_time_s < 2 * plan.duration + 10.0
    assert "gave up" in result.termination or "fell" in result.termination, result.termination
