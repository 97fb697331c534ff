"""The contact schedule's flights (gait.aerial_spans) on a flying trot, and the spec's
support lines (gait.support_line per step)."""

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


def test_spec_support_lines_follow_the_headings_and_are_the_callers_own():
    """Eq. 13-14's r_trot per step, read from a spec whose headings change in place
    between reads (the MPC's spec memoizes them): each read is the lines at the
    headings of that moment (r_trot turned by each step's ψ, its length 2 (L, W) for a
    diagonal pair), and an array a caller writes into does not change the next read."""
    from pathlib import Path

    from drake_locomotion.planning.problem import long_term_spec
    from drake_locomotion.scenario import load_scenario

    root = Path(__file__).resolve().parents[1]
    spec = long_term_spec(load_scenario(root / "scenarios" / "walk_flat.yaml"))
    robot = spec.robot
    length = 2 * np.hypot(robot.hip_half_length, robot.hip_half_width)
    first = spec.support_lines
    np.testing.assert_allclose(np.hypot(first[:, 0], first[:, 1]), length)
    first[:] = 0.0  # the caller's own array
    again = spec.support_lines
    assert np.all(np.hypot(again[:, 0], again[:, 1]) > 0.5 * length)
    turn = 0.7
    spec.headings[:] = np.asarray(spec.headings) + turn  # in place, as a caller may
    turned = spec.support_lines
    for j, step in enumerate(spec.schedule.steps):
        c, s = np.cos(turn), np.sin(turn)
        x, y = again[j, 0], again[j, 1]
        np.testing.assert_allclose(turned[j, :2], [c * x - s * y, s * x + c * y], atol=1e-12)
        assert step.index == j
