"""Every scenario in scenarios/ plans with the default solver, checks within tolerance on
every constraint family, and replays with the quadruped: feet on the footholds in
stance, no foot below the terrain, joint limits held, no foot out of reach."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import SCENARIOS

from drake_locomotion.planning.check import TOLERANCE
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario, scenario_names
from drake_locomotion.visualization.robot_replay import robot_motion_from_plan

CASES = [
    (path.stem, name) for path in sorted(SCENARIOS.glob("*.yaml")) for name in scenario_names(path)
]


@pytest.mark.parametrize(("stem", "name"), CASES, ids=[f"{s}:{n}" for s, n in CASES])
def test_scenario_plans_and_replays_with_the_robot(stem, name):
    scenario = load_scenario(SCENARIOS / f"{stem}.yaml", name)
    res = plan_long_term(scenario)
    bad = {family: v for family, v in res.violations.items() if v > TOLERANCE}
    assert res.result.success, res.result.status
    assert not bad, bad
    motion = robot_motion_from_plan(res.plan, scenario)
    figures = motion.figures()
    assert figures["num_unreachable"] == 0, motion.unreachable[:5]
    assert figures["max_stance_foot_error"] < 0.01
    assert figures["max_foothold_error"] < 0.01
    assert figures["min_foot_clearance"] > -1e-6
    assert figures["joint_limits_ok"], figures["joint_limit_violation"]
    np.testing.assert_array_less(0.0, np.diff(res.plan.times))
