"""step_walk under full physics: step_transition's 0.23 m step climbed by walking only
(no flight), with the two controller options its scenario sets (the swing's edge hold
on the measured foot, `simulation.swing_edge_measured`, and the straddle's pitch
reference, `simulation.straddle_pitch_time`; docs/notes/full_physics.md, round 19).
Short: from 0.6 m before the edge to 0.8 m past it."""

import sys

import numpy as np
import pytest
from helpers import ROOT

from drake_locomotion.quadruped import FOOT_RADIUS

# From a little before the edge (x 1.2 m) to the top, six walking steps.
SHORT = (
    "{task: {start: [0.6, 0.0], target: [2.0, 0.0]},"
    " gait: {segments: [{kind: walking_trot, steps: 6, stance_duration: 0.5}]}}"
)
# The target: the torso within 15° of level, the CoM within 5 cm [deg, m].
MAX_TILT_DEG, MAX_ERROR = 15.0, 0.05


@pytest.mark.slow
def test_walking_up_the_step_reaches_the_top_level():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from jump_diagnosis import GAP, diagnosis_case, diagnosis_parser, flown_flights, record
    from multibody_scenarios import planned_flights

    from drake_locomotion.terrain import TerrainModel

    args = diagnosis_parser("", 0.0, gains=False).parse_args(
        ["--scenario", "step_walk", "--scenario_text", SHORT]
    )
    scenario, plan = diagnosis_case(args)
    terrain = TerrainModel(scenario.terrain)
    assert not planned_flights(plan, terrain), "the plan flies"
    # The plan's time and 1.5 s more (the loop runs about 1.3 s late on the straddle).
    log = record(scenario, plan, plan.duration + 1.5, False)
    assert not log["fell"], log["fell"]
    tilt = np.degrees(np.abs(log["rpy"][:, :2]).max())
    assert tilt <= MAX_TILT_DEG, tilt
    assert log["u"].max() <= 1.0 + 1e-9  # every joint within its effort limit
    error = float(np.hypot(*(log["c"][-1][:2] - scenario.task.target[:2])))
    assert error <= MAX_ERROR, error
    # Every foot on the top at the end: past the edge, and the ones on the ground
    # (at least a pair) stand on the top's level.
    r = FOOT_RADIUS
    feet, gap = log["p"][-1], log["gap"][-1]
    edge, top = scenario.terrain.step_x, scenario.terrain.step_height
    assert np.all(feet[:, 0] - r > edge), feet[:, 0]
    on = gap < GAP
    assert on.sum() >= 2, gap
    np.testing.assert_allclose(feet[on, 2], top + r, atol=0.01)
    assert not flown_flights(log), "the run flew"
