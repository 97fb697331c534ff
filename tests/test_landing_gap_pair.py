"""The touchdown posture's common landing gap from the landing pair alone:
`simulation.landing_gap_pair_only` (the gain `ControllerGains.landing_gap_pair_only`).
In step_transition's first flight the hind-left foot, swinging on through the landing,
sets the common gap from its own high hip and holds the landing pair 8-9 cm above the
ground at the plan's touchdown (`benchmarks/flight_swing_probe.py`)."""

import sys

import numpy as np
import pytest
from helpers import ROOT, jump_slope_first_flight

from drake_locomotion.control.horizon import horizon_schedule
from drake_locomotion.scenario import load_scenario
from drake_locomotion.systems.controller_flight import touchdown_fall
from drake_locomotion.systems.controller_gains import ControllerGains, scenario_gains
from drake_locomotion.terrain import TerrainModel


def test_the_scenario_flag_sets_the_gain():
    gains = ControllerGains()
    assert not gains.landing_gap_pair_only
    assert scenario_gains(load_scenario(), gains) is gains
    on = load_scenario(scenario_text="{simulation: {landing_gap_pair_only: true}}")
    chosen = scenario_gains(on, gains)
    assert chosen.landing_gap_pair_only and not chosen.landing_gap_timed
    both = "{simulation: {landing_gap_pair_only: true, landing_gap_timed: true}}"
    assert scenario_gains(load_scenario(scenario_text=both), gains).landing_gap_timed
    assert chosen.swing_kp == gains.swing_kp


def _landing_pair_gaps(pair_only: bool) -> np.ndarray:
    """step_transition under full physics to just past the plan's first touchdown: the
    landing pair's feet's heights above their ground at the plan's touchdown time [m]."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from jump_diagnosis import diagnosis_case, diagnosis_parser, planned_flights, record

    # On the every-tick controller the option was measured on (round 16): under the
    # split rate (the default since round 18) the swing's tracking lag at this landing
    # is 3.9-4.2 cm, not 2 (README, "Full physics").
    text = f"{{simulation: {{landing_gap_pair_only: {str(pair_only).lower()}, force_every: 1}}}}"
    args = diagnosis_parser("", 3.0, gains=False).parse_args(
        ["--scenario", "step_transition", "--scenario_text", text]
    )
    scenario, plan = diagnosis_case(args)
    _, k1 = planned_flights(plan)[0]
    t_td = float(plan.times[k1])
    log = record(scenario, plan, t_td + 0.002, False)
    assert not log["fell"]
    i = int(np.searchsorted(log["t"], t_td - 1e-9))
    schedule = horizon_schedule(plan, 0, scenario.robot, TerrainModel(scenario.terrain).height)
    pair = np.flatnonzero(schedule.stance[k1])
    assert len(pair) == 2
    return log["gap"][i, pair]


@pytest.mark.slow
def test_the_landing_pair_reaches_its_ground_by_the_planned_touchdown():
    on = _landing_pair_gaps(True)
    off = _landing_pair_gaps(False)
    # Held by their own reach, both feet are within the swing's tracking lag (about
    # 2 cm at a 1.3 m/s fall) of their ground (one on the step's top, one below it).
    assert np.all(on < 0.03), on
    # Held by the free pair's reach, both are higher by more than that lag.
    assert np.all(off > on + 0.03), (off, on)


@pytest.mark.parametrize("v_z, T", [(-1.3, 0.05), (0.5, 0.2), (1.6, 0.3), (-0.2, 0.0)])
def test_the_touchdown_fall_is_the_ballistic_drop(v_z, T):
    g = 9.81
    # Eq. (8)'s flight, integrated: the CoM's drop over T, never a rise.
    steps = 2000
    z, v = 0.0, v_z
    for _ in range(steps):
        v -= g * T / steps
        z += v * T / steps
    assert touchdown_fall(v_z, T, g) == pytest.approx(max(0.0, -z), abs=1e-3)
    assert touchdown_fall(v_z, -T, g) == 0.0


@pytest.mark.slow
def test_timed_gap_lands_the_flying_trot_at_the_planned_touchdown():
    # jump_slope's first flight: held by the free pair's reach the pair lands 20-30 ms
    # early on the slope; held by its own reach (pair only) lower, so earlier still;
    # with the timed gap no earlier than the plan's touchdown less the tracking lag.
    off = jump_slope_first_flight()
    pair = jump_slope_first_flight(landing_gap_pair_only=True)
    timed = jump_slope_first_flight(landing_gap_pair_only=True, landing_gap_timed=True)
    early = {
        name: row["plan_touchdown_t"] - row["touchdown_t"]
        for name, row in (("off", off), ("pair", pair), ("timed", timed))
    }
    assert early["timed"] < 0.01, early
    assert early["pair"] > early["timed"] + 0.01, early


def _flying_target_margins(keep_airborne: bool) -> np.ndarray:
    """step_transition with both landing-gap flags to just past its second take-off
    (from the pair straddling the step's edge, which leaves early on the hind foot's
    reach): per tick with no foot standing, the lowest flying foot's target above its
    own ground less the foot radius after the touchdown posture [m]. Without
    `keep_airborne` the swing legs are not passed (the timed gap then runs to the
    early pair's own touchdown, a stance later)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from jump_diagnosis import diagnosis_case, diagnosis_parser, record

    from drake_locomotion.systems.controller_flight import FlightPhases

    text = "{simulation: {landing_gap_pair_only: true, landing_gap_timed: true}}"
    args = diagnosis_parser("", 3.06, gains=False).parse_args(
        ["--scenario", "step_transition", "--scenario_text", text]
    )
    scenario, plan = diagnosis_case(args)
    original, margins = FlightPhases._touchdown_posture, []

    def posture(self, targets, flying, c_dot, t=0.0, info=None, airborne=None, c=None):
        original(self, targets, flying, c_dot, t, info, airborne if keep_airborne else None, c)
        if airborne is not None and len(airborne) == 4 and t > 2.9:
            r = self._foot_radius
            margins.append(
                min(
                    targets[leg][0][2] - r - float(self._terrain_height(*targets[leg][0][:2]))
                    for leg in flying
                )
            )

    FlightPhases._touchdown_posture = posture
    try:
        record(scenario, plan, args.duration, False)
    finally:
        FlightPhases._touchdown_posture = original
    assert margins, "no tick in the air after the second take-off"
    return np.array(margins)


@pytest.mark.slow
def test_the_timed_gap_never_puts_a_flying_foot_under_its_ground():
    # The timed gap's fall ends at the first touchdown of any foot in the air: the
    # held targets stay above their ground (on the step's top too).
    assert _flying_target_margins(True).min() >= -1e-9
    # Timed to the early pair's own touchdown a stance later, the fall is metres and the
    # reach clamp put the front foot's target 0.2 m under the step's top.
    assert _flying_target_margins(False).min() < -0.1
