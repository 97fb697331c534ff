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


@pytest.mark.parametrize("approximation", ["similar", "sap", "tamsi"])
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


# The pivoting spoke of `benchmarks/lagged_friction_repro.py`: at ω = 12 rad/s its
# contact's centripetal drift ω² L δt is 46 mm/s, past 1/d = 20 mm/s at d = 50 s/m.
from lagged_friction_repro import pivot_run  # noqa: E402


def _pivot(approximation, dissipation=None):
    rows = pivot_run(approximation, 12.0, 1e-3, dissipation, 1500.0, 0.2, 10)
    loaded = rows[rows[:, 0] > 200.0]
    assert len(loaded) == len(rows)  # loaded throughout (f_n 800-1400 N)
    return loaded


def test_lagged_friction_vanishes_on_a_loaded_pivoting_contact():
    # Drake's lagged bound μ k x0 (1 - d vn0)₊ with vn0 from the new configuration:
    # the contact slides with almost no friction under 800-1400 N ...
    lagged = _pivot("lagged")
    assert lagged[:, 2].max() > 0.05
    assert (lagged[:, 1] / lagged[:, 0]).mean() < 0.05
    # ... where Coulomb's law (similar) holds it still with the push it needs.
    similar = _pivot("similar")
    assert similar[:, 2].max() < 0.01
    assert (similar[:, 1] / similar[:, 0]).mean() > 0.2


def test_a_low_dissipation_keeps_lagged_friction_on_the_pivoting_contact():
    # d = 5 s/m moves lagged's zero to vn0 = 0.2 m/s, past the drift.
    lagged = _pivot("lagged", dissipation=5.0)
    assert lagged[:, 2].max() < 0.01
    assert (lagged[:, 1] / lagged[:, 0]).mean() > 0.2


def test_the_scenario_dissipation_reaches_every_contact_geometry():
    from pydrake.systems.framework import DiagramBuilder

    from drake_locomotion.multibody_world import add_multibody_quadruped

    scenario = load_scenario(
        scenario_text="{simulation: {plant: multibody, contact_dissipation: 7.5}}"
    )
    builder = DiagramBuilder()
    _, scene_graph, _ = add_multibody_quadruped(builder, scenario)
    # SceneGraph fills its default proximity properties into the context's geometry.
    context = scene_graph.GetMyContextFromRoot(builder.Build().CreateDefaultContext())
    inspector = scene_graph.get_query_output_port().Eval(context).inspector()
    values = [
        inspector.GetProximityProperties(g).GetPropertyOrDefault(
            "material", "hunt_crossley_dissipation", -1.0
        )
        for g in inspector.GetAllGeometryIds()
        if inspector.GetProximityProperties(g) is not None
    ]
    assert len(values) >= 5  # four feet and the ground
    assert values == [7.5] * len(values)
