"""The jump diagnoses (benchmarks/jump_diagnosis.py `diagnosis_case`, which every probe
of docs/notes/full_physics.md and benchmarks/jump_robustness.py run) diagnose the loop
`simulation.run` runs: a plan whose step durations were decisions (step_emergent) at
its solved durations on the MPC's sample grid (`simulation.closed_loop_timing`), not
the free plan, whose 0.047 s flights the MPC's 0.05 s samples cannot hold (round 17:
the free plan's loop fell at 2.9 s after a 0.33 s flight, the table's at 5.3 s)."""

from __future__ import annotations

import argparse
import sys

import numpy as np
from helpers import ROOT

from drake_locomotion.gait import aerial_spans


def benchmarks_on_path() -> None:
    if str(ROOT / "benchmarks") not in sys.path:
        sys.path.insert(0, str(ROOT / "benchmarks"))


def _case(name: str):
    benchmarks_on_path()
    from jump_diagnosis import diagnosis_case

    return diagnosis_case(argparse.Namespace(scenario=name, scenario_text="{}"))


def test_free_timing_case_runs_on_the_sample_grid():
    scenario, plan = _case("step_emergent")
    assert all(seg.timing is None for seg in scenario.gait.segments)
    dt = scenario.planner.sample_interval
    steps = np.diff(plan.times)
    assert np.allclose(steps, dt, atol=1e-9)
    flights = aerial_spans(plan.step_of_sample)
    assert flights, "step_emergent's plan flies at the edge"
    for k0, k1 in flights:
        # Every flight lasts whole samples, at least one.
        assert k1 - k0 >= 1
        assert abs((plan.times[k1] - plan.times[k0]) / dt - (k1 - k0)) < 1e-9


def test_fixed_timing_case_is_unchanged():
    scenario, plan = _case("step_transition")
    benchmarks_on_path()
    from multibody_scenarios import case_scenario

    from drake_locomotion.planning.long_term import plan_long_term

    direct = plan_long_term(case_scenario("step_transition"), name="step_transition").plan
    assert scenario.gait == case_scenario("step_transition").gait
    assert np.array_equal(plan.com_position, direct.com_position)
