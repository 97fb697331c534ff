"""Eq. (13) for point feet in a program with a flight (`ProblemSpec.flight_mean_half_width`,
scenario.MpcSupportLine): the mean of each stance sample's two end moments about the
support line is held within w̄ (c̈_z + g), one row per sample, in the program's rows and
in `check_plan` alike; a program without a flight gets no such row."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import WALK_FLAT

from drake_locomotion.planning.check import check_plan, moments_within_samples, support_feet_3d
from drake_locomotion.planning.formulation import build_program
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario

SCENARIO_DIR = WALK_FLAT.parent


@pytest.fixture(scope="module")
def jump_slope_plan():
    return plan_long_term(load_scenario(SCENARIO_DIR / "jump_slope.yaml"), name="jump_slope")


def _mean_moments(plan, spec) -> np.ndarray:
    """Per stance sample, ½ (μ_i + μ⁺_i) · r_trot / |r_xy| from the plan's arrays, by hand."""
    ks, js, _, _, start = moments_within_samples(plan, 0.0)
    end = moments_within_samples(plan, 1.0)[4]
    feet = support_feet_3d(plan.footholds, plan.support_lines, spec.terrain)
    lines = feet[:, 0] - feet[:, 1]
    return np.array(
        [
            0.5 * (start[i] + end[i]) @ lines[j] / np.linalg.norm(lines[j, :2])
            for i, j in enumerate(js)
        ]
    )


def _linear_row_violation(form) -> float:
    """The largest violation of the support-line binding at the program's lifted guess."""
    binding = form.bindings["support_line_eq13"][0]
    e = binding.evaluator()
    z = form.prog.GetInitialGuess(binding.variables())
    value = e.Eval(z)
    return float(np.max(np.maximum(e.lower_bound() - value, value - e.upper_bound()).clip(0)))


def test_the_mean_moment_row_holds_a_flight_plans_stances_on_the_line(jump_slope_plan):
    """The long-term flying trot relies on its 12.5 mm strip: its samples' mean moment
    about the line is not zero. With w̄ = 0 the program's rows and the check both see
    exactly that moment (less nothing: the end rows hold), with w̄ = 5 cm neither sees
    a violation, and the rows grow by one per stance sample (two for a strip)."""
    res = jump_slope_plan
    assert res.success
    plan, spec = res.plan, res.spec
    assert spec.flight_mean_half_width is None
    assert check_plan(plan, spec)["support_line_eq13"] <= 1e-6
    mean = _mean_moments(plan, spec)
    assert np.max(np.abs(mean)) > 1e-2  # [m²/s²]: the plan uses its strip
    guessed = dataclasses.replace(
        spec, guess_accelerations=plan.com_acceleration, guess_footholds=plan.footholds
    )
    counts = {}
    for w in (None, 0.0, 0.05):
        s = dataclasses.replace(guessed, flight_mean_half_width=w)
        form = build_program(s)
        counts[w] = form.bindings["support_line_eq13"][0].evaluator().num_constraints()
        expected = np.max(np.abs(mean)) if w == 0.0 else 0.0
        np.testing.assert_allclose(check_plan(plan, s)["support_line_eq13"], expected, atol=1e-6)
        np.testing.assert_allclose(_linear_row_violation(form), expected, atol=1e-6)
    stance_samples = int(np.count_nonzero(spec.schedule.stance))
    assert counts[0.0] == counts[None] + stance_samples  # an equality
    assert counts[0.05] == counts[None] + 2 * stance_samples  # the strip's two sides


def test_a_program_without_a_flight_gets_no_mean_row(walk_flat_sqp):
    """Walking is untouched: without an aerial sample `strip_mean_half_widths` is NaN
    everywhere and the program's rows are the same."""
    spec = walk_flat_sqp.spec
    s = dataclasses.replace(spec, flight_mean_half_width=0.0)
    assert np.all(np.isnan(s.strip_mean_half_widths(np.arange(5))))
    rows = [
        build_program(x).bindings["support_line_eq13"][0].evaluator().num_constraints()
        for x in (spec, s)
    ]
    assert rows[0] == rows[1]
