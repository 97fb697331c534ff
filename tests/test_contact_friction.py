"""Coulomb friction of a loaded foot in the multibody plant: a foot sphere pressed onto
the ground by a push-off-like force (normal part 700 N sin(π t / T), tangential part
0.7 of it, under μ = 0.8) must stay put and feel the whole tangential push
(`benchmarks/contact_friction_check.py` has the probe; the lagged approximation lets
it slide with a fraction of the push, see that script's report)."""

from __future__ import annotations

import sys

import pytest
from helpers import ROOT

from drake_locomotion.scenario import load_scenario

sys.path.insert(0, str(ROOT / "benchmarks"))
from contact_friction_check import LOADED, heaviest_body_mass, press  # noqa: E402


@pytest.mark.parametrize("approximation", ["similar", "tamsi"])
def test_a_loaded_foot_sticks_under_coulomb_friction(approximation):
    scenario = load_scenario(scenario_text="{simulation: {plant: multibody}}")
    mu = scenario.robot.friction_coefficient
    ratio = 0.7
    assert ratio < mu
    rows = press(scenario, approximation, 700.0, 0.1, ratio, None, heaviest_body_mass(scenario))
    loaded = rows[rows[:, 1] > LOADED]
    assert len(loaded) > 50
    # The foot barely moves along the ground (the regularised friction's creep) ...
    assert loaded[:, 3].max() < 0.01
    assert rows[:, 4].max() < 0.01
    # ... and the ground's tangential force stays within the cone, near the push.
    assert (loaded[:, 2] <= mu * loaded[:, 1] + 1e-6).all()
    assert (loaded[:, 2] / loaded[:, 1]).mean() > 0.9 * ratio
