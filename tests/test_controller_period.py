"""`simulation.controller_period`: the whole-body controller updates (and holds its
torques) at that period, a whole multiple of the plant's time step, and the robot
stands on it; a period that is not a whole multiple is refused at load time."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_locomotion.diagrams.multibody import add_multibody_loop
from drake_locomotion.multibody_world import standing_positions
from drake_locomotion.scenario import ScenarioError, load_scenario


def _period(system) -> float:
    return system.GetUniquePeriodicDiscreteUpdateAttribute().period_sec()


@pytest.mark.parametrize("period", [0.001, 0.002])
def test_the_controller_runs_at_the_scenario_period_and_stands(period):
    scenario = load_scenario(
        scenario_text=f"{{simulation: {{plant: multibody, controller_period: {period}}}}}"
    )
    builder = DiagramBuilder()
    loop = add_multibody_loop(builder, scenario)
    push = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    builder.Connect(push.get_output_port(), loop.perturbation.disturbance_input)
    loop.plant.SetDefaultPositions(standing_positions(loop.plant, (0.0, 0.0)))
    assert _period(loop.controller) == pytest.approx(period)
    assert loop.plant.time_step() == pytest.approx(0.001)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.3)
    context = loop.plant.GetMyContextFromRoot(simulator.get_context())
    com = loop.plant.CalcCenterOfMassPositionInWorld(context)
    # Standing: the CoM stays over the feet, at its height within 2 cm.
    np.testing.assert_allclose(com[:2], 0.0, atol=0.02)
    assert (
        abs(
            com[2]
            - loop.plant.CalcCenterOfMassPositionInWorld(loop.plant.CreateDefaultContext())[2]
        )
        < 0.02
    )


def test_a_period_off_the_plant_step_is_refused():
    with pytest.raises(ScenarioError, match="simulation.controller_period"):
        load_scenario(scenario_text="{simulation: {controller_period: 0.0015}}")


@pytest.mark.parametrize("approximation", ["lagged", "similar", "tamsi"])
def test_the_plant_uses_the_scenario_contact_approximation(approximation):
    scenario = load_scenario(
        scenario_text=(
            f"{{simulation: {{plant: multibody, contact_approximation: {approximation}}}}}"
        )
    )
    builder = DiagramBuilder()
    loop = add_multibody_loop(builder, scenario)
    assert loop.plant.get_discrete_contact_approximation().name == f"k{approximation.title()}"


def test_an_unknown_contact_approximation_is_refused():
    with pytest.raises(ScenarioError, match="simulation.contact_approximation"):
        load_scenario(scenario_text="{simulation: {contact_approximation: sap2}}")
