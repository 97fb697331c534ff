"""step_emergent under full physics (issue 12): the walk -> jump over the 0.23 m step
with the durations the optimizer picks, its flights at least 0.2 s
(`timing.flight_duration_min`) and step_walk's two controller options, as its scenario
file sets them (docs/notes/full_physics.md, round 21, helper emerg21)."""

import sys

import numpy as np
import pytest
from helpers import ROOT

# The target: the torso within 15° of level, the CoM within 5 cm [deg, m].
MAX_TILT_DEG, MAX_ERROR = 15.0, 0.05


@pytest.mark.slow
def test_the_emergent_jump_reaches_the_top():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from jump_diagnosis import diagnosis_case, diagnosis_parser, flown_flights, record
    from multibody_scenarios import planned_flights

    from drake_locomotion.planning.check import step_durations
    from drake_locomotion.terrain import TerrainModel

    args = diagnosis_parser("", 0.0, gains=False).parse_args(["--scenario", "step_emergent"])
    scenario, plan = diagnosis_case(args)
    terrain = TerrainModel(scenario.terrain)
    # The optimizer made the steps at the edge fly, each at least 0.2 s.
    assert planned_flights(plan, terrain), "the plan does not fly"
    _, aerial = step_durations(plan)
    assert aerial[aerial > 0].min() >= 0.2 - 1e-9
    # The loop arrives about 1 s after the plan's end.
    log = record(scenario, plan, plan.duration + 1.5, False)
    assert not log["fell"], log["fell"]
    assert flown_flights(log), "the run did not fly"
    tilt = np.degrees(np.abs(log["rpy"][:, :2]).max())
    assert tilt <= MAX_TILT_DEG, tilt
    assert log["u"].max() <= 1.0 + 1e-9  # every joint within its effort limit
    error = float(np.hypot(*(log["c"][-1][:2] - scenario.task.target[:2])))
    assert error <= MAX_ERROR, error
    # On the top at the end.
    assert log["c"][-1][2] > scenario.terrain.step_height + 0.3
