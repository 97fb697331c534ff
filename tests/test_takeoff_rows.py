"""The long-term plan's take-off rows (`planner.takeoff_rows`, planning/takeoff_rows.py):
with them every straddling take-off of step_transition has each stance leg within the
controller's reach from its own hip, and the take-off's vertical speed within what the
stroke from the stance's lowest CoM gives at a_leg; without them the plan's lower leg
is far beyond that reach. The legs are measured here from the robot's geometry
(hips on the pitched torso, feet on the terrain), not with the module's offsets."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import ROOT

from drake_locomotion.gait import aerial_spans
from drake_locomotion.planning.constraints import supporting_feet
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import TakeoffRows, load_scenario

STEP_FILE = ROOT / "scenarios" / "step_transition.yaml"
# step_transition with 0.2 s flights (the paper's hand timing is 0.3 s, which the rows
# make infeasible: test below) and round 9's Eq. (9) for the straddling pair.
SHORT_FLIGHTS = (
    "terrain: {straddle_leg_rows: true}, gait: {segments: ["
    "{kind: walking_trot, steps: 4, stance_duration: 0.5},"
    " {kind: flying_trot, steps: 3, stance_duration: 0.4, aerial_duration: 0.2},"
    " {kind: walking_trot, steps: 4, stance_duration: 0.5}]}"
)
ROWS = "planner: {takeoff_rows: {}}"


def _plan(text: str):
    return plan_long_term(load_scenario(STEP_FILE, "step_transition", "{" + text + "}"))


def _straddling_takeoffs(res, rows: TakeoffRows):
    """Per take-off from a pair on two levels: (hip-to-foot distance of each stance leg
    with the torso pitched as the rows assume, v_z at take-off, the stance's lowest
    CoM height and v_z there, the take-off height, the stance's largest c̈_z)."""
    plan, terrain = res.plan, res.spec.terrain
    L = res.spec.robot.hip_half_length
    sos = np.asarray(plan.step_of_sample)
    c, v, a = plan.com_position, plan.com_velocity, plan.com_acceleration
    out = []
    for k_to, _end in aerial_spans(sos):
        j = int(sos[k_to - 1])
        feet = supporting_feet(plan.footholds, plan.support_lines)[j].copy()  # front, hind
        feet[:, 2] = terrain.height(feet[:, 0], feet[:, 1])
        rise = feet[0, 2] - feet[1, 2]
        if abs(rise) < 1e-6:
            continue
        pitch = np.sign(rise) * min(np.arctan2(abs(rise), 2 * L), np.radians(rows.torso_pitch_deg))
        legs = []
        for side, foot in zip((1.0, -1.0), feet, strict=True):
            half_y = 0.5 * (feet[0, 1] - feet[1, 1])
            hip = c[k_to] + side * np.array([L * np.cos(pitch), half_y, L * np.sin(pitch)])
            legs.append(float(np.linalg.norm(hip - foot)))
        samples = np.flatnonzero(sos == j)
        knots = np.append(samples, k_to)
        low = knots[np.argmin(c[knots, 2])]
        out.append((legs, v[k_to, 2], c[low, 2], v[low, 2], c[k_to, 2], a[samples, 2].max()))
    return out


@pytest.fixture(scope="module")
def short_flights():
    return _plan(SHORT_FLIGHTS), _plan(SHORT_FLIGHTS + ", " + ROWS)


def test_with_the_rows_each_straddling_takeoff_is_within_the_legs_reach_and_stroke(
    short_flights,
):
    _without, res = short_flights
    rows = TakeoffRows()
    assert res.success, res.violations
    takeoffs = _straddling_takeoffs(res, rows)
    assert takeoffs, "step_transition's plan crosses the edge on a straddling pair"
    for legs, v_to, c_low, v_low, c_to, a_max in takeoffs:
        assert max(legs) <= rows.reach + 1e-6
        # The energy row, from the stance's lowest CoM.
        assert v_to > 0.5  # a take-off, not a step
        assert v_to**2 <= v_low**2 + 2 * rows.acceleration * (c_to - c_low) + 1e-6
        assert a_max <= rows.acceleration + 1e-9


def test_without_the_rows_the_lower_leg_is_beyond_reach(short_flights):
    without, _res = short_flights
    assert without.success
    legs = [max(t[0]) for t in _straddling_takeoffs(without, TakeoffRows())]
    assert max(legs) > TakeoffRows().reach + 0.04


def test_the_papers_03s_flights_are_beyond_the_rows():
    """The hand-timed 0.3 s flights cannot be flown from a straddle within reach: the
    program is infeasible (SNOPT says so too: docs/notes/full_physics.md, round 18)."""
    paper = _plan("")
    assert paper.success
    assert max(max(t[0]) for t in _straddling_takeoffs(paper, TakeoffRows())) > 0.65
    res = _plan(ROWS)
    assert not res.success
    assert res.violations["takeoff_reach_eq9"] > 0.01


def test_the_rows_are_off_by_default():
    scenario = load_scenario(STEP_FILE, "step_transition")
    assert scenario.planner.takeoff_rows is None
    res = plan_long_term(scenario)
    assert "takeoff_reach_eq9" not in res.violations
    assert not res.form.bindings["takeoff_reach_eq9"]
