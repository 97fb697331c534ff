"""The touchdown posture's common landing gap from the landing pair alone:
`simulation.landing_gap_pair_only` (the gain `ControllerGains.landing_gap_pair_only`).
In step_transition's first flight the hind-left foot, swinging on through the landing,
sets the common gap from its own high hip and holds the landing pair 8-9 cm above the
ground at the plan's touchdown (`benchmarks/flight_swing_probe.py`)."""

import sys

import numpy as np
import pytest
from helpers import ROOT

from drake_locomotion.control.horizon import horizon_schedule
from drake_locomotion.scenario import load_scenario
from drake_locomotion.systems.controller_gains import ControllerGains, scenario_gains
from drake_locomotion.terrain import TerrainModel


def test_the_scenario_flag_sets_the_gain():
    gains = ControllerGains()
    assert not gains.landing_gap_pair_only
    assert scenario_gains(load_scenario(), gains) is gains
    on = load_scenario(scenario_text="{simulation: {landing_gap_pair_only: true}}")
    chosen = scenario_gains(on, gains)
    assert chosen.landing_gap_pair_only
    assert chosen.swing_kp == gains.swing_kp


def _landing_pair_gaps(pair_only: bool) -> np.ndarray:
    """step_transition under full physics to just past the plan's first touchdown: the
    landing pair's feet's heights above their ground at the plan's touchdown time [m]."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from jump_diagnosis import diagnosis_case, diagnosis_parser, planned_flights, record

    text = f"{{simulation: {{landing_gap_pair_only: {str(pair_only).lower()}}}}}"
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
