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
