"""The whole-body controller at split rate (`ControllerGains.force_every`,
`systems.controller_torque`): decisions every N ticks, torques from them at every tick
with that tick's kinematics."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import WALK_FLAT
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_locomotion.diagrams.multibody import add_multibody_loop
from drake_locomotion.multibody_world import standing_positions_for_plan
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import ScenarioError, load_scenario
from drake_locomotion.systems.plan_source import PlanSource
from drake_locomotion.systems.quadruped_controller import ControllerGains
from drake_locomotion.terrain import TerrainModel


@pytest.fixture(scope="module")
def walk_flat():
    scenario = load_scenario(WALK_FLAT)
    return scenario, plan_long_term(scenario, name="walk_flat").plan


def _played_back(scenario, plan, gains):
    """Plant + controller, the plan played back (no MPC)."""
    builder = DiagramBuilder()
    terrain = TerrainModel(scenario.terrain)
    loop = add_multibody_loop(builder, scenario, terrain, gains=gains)
    loop.plant.SetDefaultPositions(standing_positions_for_plan(loop.plant, plan, scenario, terrain))
    source = builder.AddSystem(PlanSource(plan))
    builder.Connect(source.mpc_solution_output, loop.controller.mpc_solution_input)
    push = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    builder.Connect(push.get_output_port(), loop.perturbation.disturbance_input)
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    return loop, simulator


def _actuation_log(scenario, plan, gains, until, every=0.01):
    loop, simulator = _played_back(scenario, plan, gains)
    context = loop.controller.GetMyContextFromRoot(simulator.get_mutable_context())
    log = []
    for t in np.arange(every, until + 1e-9, every):
        simulator.AdvanceTo(t)
        log.append(loop.controller.actuation_output.Eval(context).copy())
    return loop, simulator, np.array(log)


def test_a_torque_tick_at_the_decision_state_gives_the_decision_torques(walk_flat):
    """Stance forces, swing targets and kinematics all the decision tick's: a torque
    tick then reproduces the decision tick's torques."""
    scenario, plan = walk_flat
    loop, simulator = _played_back(scenario, plan, ControllerGains(force_every=2))
    simulator.AdvanceTo(0.6)  # mid-trot: two feet in stance, two in swing
    controller = loop.controller
    context = controller.GetMyContextFromRoot(simulator.get_context())
    decided = context.get_discrete_state().Clone()
    controller._update(context, decided)
    decision = controller._decision
    assert decision.t == context.get_time()
    assert decision.stance_rows is not None and len(decision.swing) == 2
    carried = context.get_discrete_state().Clone()
    assert controller._torque_tick(context, carried, context.get_time())
    group = controller._actuation_group
    np.testing.assert_allclose(carried.get_value(group), decided.get_value(group), atol=1e-9)
    # Half a tick later the swing targets have moved along their velocity: the torques
    # differ, on the swing legs only (the stance legs' kinematics are the same).
    later = context.get_discrete_state().Clone()
    assert controller._torque_tick(context, later, context.get_time() + 5e-4)
    moved = np.abs(later.get_value(group) - decided.get_value(group)) > 1e-9
    swing_legs = [leg for leg, _, _ in decision.swing]
    swing_v = np.concatenate([controller._leg_v[leg] for leg in swing_legs])
    swing_actuators = np.flatnonzero(np.isin(controller._u_v, swing_v))
    assert moved.any()
    assert not moved[np.setdiff1d(np.arange(12), swing_actuators)].any()


def test_split_rate_decides_every_other_tick_and_walks(walk_flat):
    """force_every = 2 on the plan played back: about half the ticks decide (contact
    changes add some), and the robot walks the plan upright."""
    scenario, plan = walk_flat
    loop, simulator, _ = _actuation_log(scenario, plan, ControllerGains(force_every=2), 1.5)
    ticks = round(1.5 / loop.controller._period) + 1
    share = loop.controller.decisions / ticks
    print(f"\nsplit rate: {loop.controller.decisions} decisions in {ticks} ticks")
    assert 0.5 <= share < 0.75
    plant = loop.plant
    plant_context = plant.GetMyContextFromRoot(simulator.get_context())
    rpy = RollPitchYaw(plant.EvalBodyPoseInWorld(plant_context, loop.controller._torso).rotation())
    assert max(abs(rpy.roll_angle()), abs(rpy.pitch_angle())) < np.radians(10.0)
    c = plant.CalcCenterOfMassPositionInWorld(plant_context)
    c_plan = plan.sample(1.5)[0]
    assert np.linalg.norm(c[:2] - np.asarray(c_plan)[:2]) < 0.05


def test_a_stressed_tick_makes_the_next_decide(walk_flat):
    """With split_torque_ratio 0 every tick with any torque is stressed, so every tick
    decides: the run is the every-tick controller's, torque for torque."""
    scenario, plan = walk_flat
    gains = ControllerGains(force_every=2, split_torque_ratio=0.0)
    _, _, split = _actuation_log(scenario, plan, gains, 0.3)
    _, _, every = _actuation_log(scenario, plan, ControllerGains(force_every=1), 0.3)
    np.testing.assert_array_equal(split, every)


def test_force_every_below_one_is_refused(walk_flat):
    scenario, plan = walk_flat
    with pytest.raises(ValueError, match="force_every"):
        _played_back(scenario, plan, ControllerGains(force_every=0))


def test_the_scenario_field_sets_the_split_rate(walk_flat):
    """`simulation.force_every` reaches the controller of a built loop (no gains
    passed): at 2 (also the default, unset) about half of its ticks decide; at 1 every
    tick decides."""
    _, plan = walk_flat
    for text in ("{simulation: {force_every: 2}}", "{}"):
        split = load_scenario(WALK_FLAT, scenario_text=text)
        loop, simulator = _played_back(split, plan, None)
        simulator.AdvanceTo(0.3)
        ticks = round(0.3 / loop.controller._period)  # the ticks at 0, ..., 0.299 s
        assert loop.controller._force_every == 2
        assert ticks // 2 <= loop.controller.decisions < 0.75 * ticks
    every = load_scenario(WALK_FLAT, scenario_text="{simulation: {force_every: 1}}")
    loop, simulator = _played_back(every, plan, None)
    simulator.AdvanceTo(0.3)
    assert loop.controller.decisions == ticks


@pytest.mark.parametrize("value", [0, 11, 1.5, "two", True])
def test_a_bad_force_every_is_one_error_naming_the_field(value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{simulation: {{force_every: {value}}}}}")
    assert "simulation.force_every" in str(err.value)
    assert "\n" not in str(err.value)


def _tick_log(scenario, plan, gains, until, monkeypatch):
    """Per controller tick of the plan played back: (t, decided, the MPC solution it
    read), and the loop."""
    from drake_locomotion.systems.quadruped_controller import QuadrupedController

    ticks = []
    update = QuadrupedController._update

    def logged(self, context, discrete_state):
        before = self.decisions
        update(self, context, discrete_state)
        solution = self.mpc_solution_input.Eval(context)
        ticks.append((context.get_time(), self.decisions > before, solution))

    # The controller binds its update when it is built.
    monkeypatch.setattr(QuadrupedController, "_update", logged)
    loop, simulator = _played_back(scenario, plan, gains)
    simulator.AdvanceTo(until)
    return loop, simulator, ticks


def _trigger_ticks(controller, ticks, window):
    """Per tick: whether one of `split_adaptive`'s triggers covers it (a new solution,
    or within `window` after a planned contact change of the played-back plan)."""
    info = controller._info
    changed = np.flatnonzero((info.stance[1:] != info.stance[:-1]).any(axis=1)) + 1
    switches = info.t0 + changed * info.dt
    covered = []
    for i, (t, _, solution) in enumerate(ticks):
        new = i > 0 and solution is not ticks[i - 1][2]
        near = bool(np.any((t >= switches - 1e-9) & (t < switches + window - 1e-9)))
        covered.append(new or near)
    return np.array(covered)


@pytest.mark.parametrize("adaptive", [True, False])
def test_adaptive_split_decides_at_every_trigger_tick_and_every_other_tick_elsewhere(
    walk_flat, monkeypatch, adaptive
):
    """With `split_adaptive` every tick that sees a new solution, and every tick of the
    10 ms after a planned contact change, decides; the ticks outside those windows
    (contact changes and stressed ticks aside) decide about every other tick, and the
    robot walks the plan. Without it some of those ticks do not decide."""
    scenario, plan = walk_flat
    gains = ControllerGains(force_every=2, split_adaptive=adaptive)
    loop, _, ticks = _tick_log(scenario, plan, gains, 1.5, monkeypatch)
    covered = _trigger_ticks(loop.controller, ticks, gains.split_step_window)
    decided = np.array([d for _, d, _ in ticks])
    assert covered.sum() >= 40  # both triggers fire in 1.5 s of trot
    if adaptive:
        assert decided[covered].all()
        assert decided[~covered].mean() < 0.6
    else:
        assert not decided[covered].all()


def test_a_failed_period_decides_every_tick(walk_flat, monkeypatch):
    """While the decision's solution is a failed period's, every tick decides; with the
    same decision not failed, a tick off the period grid and outside the windows does
    not."""
    scenario, plan = walk_flat
    gains = ControllerGains(force_every=2, split_adaptive=True)
    loop, simulator, _ = _tick_log(scenario, plan, gains, 0.7, monkeypatch)
    controller = loop.controller
    decision = controller._decision
    context = controller.GetMyContextFromRoot(simulator.get_context())
    # An odd tick after an even tick's decision.
    period = controller._period
    decision.t = 2 * (round(decision.t / period) // 2) * period
    t = decision.t + period
    decision.switches = (-np.inf, np.inf)
    decision.solution = controller.mpc_solution_input.Eval(context)
    decision.stressed = False
    assert not controller._decision_due(context, t)
    decision.failed = True
    assert controller._decision_due(context, t)


def test_the_adaptive_field_reaches_the_controller(walk_flat):
    """`simulation.force_every_adaptive` sets the built loop's controller's adaptive
    triggers: true or unset (the default), on; false, off."""
    _, plan = walk_flat
    text = "{simulation: {force_every: 2, force_every_adaptive: true}}"
    loop, _ = _played_back(load_scenario(WALK_FLAT, scenario_text=text), plan, None)
    assert loop.controller._split_adaptive
    loop, _ = _played_back(load_scenario(WALK_FLAT), plan, None)
    assert loop.controller._split_adaptive
    text = "{simulation: {force_every_adaptive: false}}"
    loop, _ = _played_back(load_scenario(WALK_FLAT, scenario_text=text), plan, None)
    assert not loop.controller._split_adaptive


@pytest.mark.parametrize(
    "text",
    [
        "{simulation: {force_every: 1, force_every_adaptive: true}}",
        "{simulation: {force_every: 2, force_every_adaptive: 2}}",
        "{simulation: {force_every: 2, force_every_adaptive: yes please}}",
    ],
)
def test_a_bad_force_every_adaptive_is_one_error_naming_the_field(text):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=text)
    assert "simulation.force_every_adaptive" in str(err.value)
    assert "\n" not in str(err.value)
