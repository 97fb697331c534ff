"""The long-term plan's own forward step bound (`planner.step_forward_max`): Eq. (10)'s
l_upp of the plan tighter than the robot's, which the MPC keeps, and on a step terrain
the plan's guessed footholds spaced within it (`problem.plan_step_box_guess`), so that
Eq. (15)'s pieces assigned from the guess can be reached within the tighter box."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import ROOT

from drake_locomotion.planning.check import TOLERANCE
from drake_locomotion.planning.constraints import pair_pieces, supporting_feet
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.problem import (
    body_robot,
    long_term_spec,
    plan_robot,
    plan_step_box_guess,
)
from drake_locomotion.scenario import ScenarioError, load_scenario
from drake_locomotion.terrain import TerrainModel

STEP_FILE = ROOT / "scenarios" / "step_transition.yaml"
# step_transition with a fourth flight: the edge can be crossed with two straddling pairs.
FOUR_FLIGHTS = (
    "gait: {segments: [{kind: walking_trot, steps: 4, stance_duration: 0.5},"
    " {kind: flying_trot, steps: 4, stance_duration: 0.4, aerial_duration: 0.3},"
    " {kind: walking_trot, steps: 4, stance_duration: 0.5}]}"
)
BOUND = 0.32
TIGHT = f"planner: {{step_forward_max: {BOUND}}}"


def _scenario(text: str):
    return load_scenario(STEP_FILE, "step_transition", text)


def test_the_plan_keeps_its_own_step_bound_and_the_mpc_the_robots():
    scenario = _scenario("{" + FOUR_FLIGHTS + ", " + TIGHT + "}")
    assert plan_robot(scenario).step_forward_max == pytest.approx(BOUND)
    assert body_robot(scenario).step_forward_max == pytest.approx(scenario.robot.step_forward_max)
    res = plan_long_term(scenario)
    assert res.success, res.violations
    plan = res.plan
    heading = np.array([np.cos(plan.headings[0]), np.sin(plan.headings[0])])
    ahead = np.diff(plan.footholds[:, :2], axis=0) @ heading
    # Eq. (10) with the plan's bound, so every step leaves the MPC's box at least
    # robot.step_forward_max - BOUND of slack.
    assert np.all(ahead <= BOUND + TOLERANCE)
    # The edge is crossed in steps within the bound: the last pair with both feet on
    # the ground and the first with both on the top are more than two steps apart, with
    # straddling pairs (one foot on each level) between them.
    terrain = scenario.terrain
    feet = supporting_feet(plan.footholds, plan.support_lines)
    ground = TerrainModel(terrain).height(feet[:, :, 0].ravel(), feet[:, :, 1].ravel())
    on_top = ground.reshape(feet.shape[:2]) > 0.5 * terrain.step_height
    low = np.flatnonzero(~on_top.any(axis=1))[-1]
    high = np.flatnonzero(on_top.all(axis=1))[0]
    assert high - low >= 3
    assert np.all(on_top[low + 1 : high].sum(axis=1) == 1)
    # Each foot stands on its piece, off the edge by the scenario's margin (Eq. 15).
    margin = abs(feet[:, :, 0] - terrain.step_x)
    np.testing.assert_array_less(terrain.step_edge_margin - 1e-6, margin)


def test_the_guess_is_spaced_within_the_bound_both_ways():
    rng = np.random.default_rng(3)
    footholds = np.column_stack(
        [np.cumsum(rng.uniform(0.0, 0.6, 12)), rng.uniform(-0.05, 0.05, 12), np.zeros(12)]
    )
    heading = 0.3
    rotation = np.array([[np.cos(heading), -np.sin(heading)], [np.sin(heading), np.cos(heading)]])
    footholds[:, :2] = footholds[:, :2] @ rotation.T
    scenario = _scenario("{" + TIGHT + "}")
    out = plan_step_box_guess(footholds, np.zeros(2), heading, plan_robot(scenario))
    e = rotation[:, 0]
    ahead = np.diff(np.vstack([np.zeros(2), out[:, :2]]), axis=0) @ e
    assert np.all(ahead <= BOUND + 1e-12)
    # Across the heading and in z nothing moves.
    normal = rotation[:, 1]
    np.testing.assert_allclose(out[:, :2] @ normal, footholds[:, :2] @ normal, atol=1e-12)
    np.testing.assert_allclose(out[:, 2], footholds[:, 2])


def test_the_guess_rule_gives_the_plan_pieces_it_can_reach():
    """A ground pair stands at most step_x - margin - half its line from the edge, a top
    pair as far past it: one straddling pair between them makes two steps of at least
    0.70 m, beyond 2 x BOUND. With a fourth flight the default guess still has one; with
    the bound its pieces put two straddling pairs there."""
    scenario = _scenario("{" + FOUR_FLIGHTS + ", " + TIGHT + "}")
    spec = long_term_spec(scenario)
    straddles = sum(a != b for a, b in pair_pieces(spec))
    assert straddles == 2
    unset = long_term_spec(_scenario("{" + FOUR_FLIGHTS + "}"))
    assert sum(a != b for a, b in pair_pieces(unset)) == 1


def test_on_flat_ground_the_guess_is_left_alone():
    walk = load_scenario(scenario_text="{}")
    tight = load_scenario(scenario_text="{planner: {step_forward_max: 0.3}}")
    np.testing.assert_array_equal(
        long_term_spec(walk).guess_footholds, long_term_spec(tight).guess_footholds
    )


@pytest.mark.parametrize("value", ["0.4", "-0.2", "far"])
def test_a_bad_bound_names_the_field(value):
    with pytest.raises(ScenarioError, match="planner.step_forward_max"):
        _scenario("{planner: {step_forward_max: " + value + "}}")
