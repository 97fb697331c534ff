"""The contact schedule's flights (gait.aerial_spans) on a flying trot."""

import numpy as np

from drake_locomotion.gait import aerial_spans, build_schedule
from drake_locomotion.scenario import Gait, GaitSegment


def test_aerial_spans_are_the_schedules_flights():
    gait = Gait(
        segments=[
            GaitSegment(kind="walking_trot", steps=2, stance_duration=0.5, aerial_duration=0.0),
            GaitSegment(kind="flying_trot", steps=4, stance_duration=0.4, aerial_duration=0.3),
        ]
    )
    schedule = build_schedule(gait, 0.05)
    sos = schedule.step_of_sample
    spans = aerial_spans(sos)
    # Every flying step but the plan's last has one flight of 0.3 s (6 samples).
    assert len(spans) == sum(1 for s in schedule.steps if s.kind == "flying_trot") - 1
    covered = np.zeros(len(sos), dtype=bool)
    for first, end in spans:
        assert end - first == 6
        assert sos[first - 1] >= 0 and (end == len(sos) or sos[end] >= 0)
        covered[first:end] = True
    np.testing.assert_array_equal(covered, sos < 0)
