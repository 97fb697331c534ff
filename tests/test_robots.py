"""Real robots (example-robot-data): each loads in Drake with its legs found, only foot
spheres colliding and twelve actuators; its point-mass parameters come from its
kinematics (and a scenario's own values win); the walk_flat scaled to it plans, checks
and is followed by the IK; its replay holds its meshes and renders in headless
Chromium. Without the extra installed the per-robot tests are skipped, and asking for a
real robot is a one-line error that says what to install."""

from __future__ import annotations

import importlib.metadata

import matplotlib.image
import numpy as np
import pytest
from helpers import SCENARIOS
from pydrake.geometry import Role
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder
from test_replay import decoded_commands

from drake_locomotion.planning.check import TOLERANCE
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.quadruped import add_quadruped, robot_in_plant
from drake_locomotion.robots.catalog import CATALOG
from drake_locomotion.robots.description import load_description, robots_available
from drake_locomotion.scenario import ScenarioError, load_scenario
from drake_locomotion.simulation import run
from drake_locomotion.visualization.replay import write_plan_outputs
from drake_locomotion.visualization.robot_replay import robot_motion_from_plan
from drake_locomotion.visualization.screenshot import (
    SCREENSHOT_SIZE,
    chromium_path,
    replay_screenshot,
)

ROBOTS = list(CATALOG)
ROBOT_SCENARIOS = SCENARIOS / "robots" / "walk_flat.yaml"
needs_robots = pytest.mark.skipif(
    not robots_available(),
    reason="example-robot-data is not installed: pip install 'drake_locomotion[robots]'",
)


def test_real_robot_without_the_extra_is_a_one_line_error(monkeypatch):
    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    with pytest.raises(ScenarioError) as err:
        load_scenario(ROBOT_SCENARIOS, "go1")
    message = str(err.value)
    assert "\n" not in message
    assert "robot.model" in message and "pip install" in message and "[robots]" in message


def test_unknown_robot_model_is_named():
    with pytest.raises(ScenarioError, match=r"robot\.model: unknown robot model 'go7'"):
        load_scenario(scenario_text="{robot: {model: go7}}")


def test_builtin_model_keeps_its_parameters():
    robot = load_scenario().robot
    assert robot.model == "builtin"
    assert robot.mass == 40.0 and robot.nominal_com_height == 0.54


@needs_robots
@pytest.mark.parametrize("model", ROBOTS)
def test_robot_loads_with_legs_feet_and_actuators(model):
    description = load_description(model)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=1e-3)
    add_quadruped(plant, description=description)
    plant.Finalize()
    parts = robot_in_plant(plant)
    assert parts.description is description
    assert parts.base.is_floating_base_body()
    assert plant.num_actuators() == 12
    # Each actuator drives one of the twelve leg joints.
    B = plant.MakeActuationMatrix()
    assert sorted(np.argmax(B, axis=0)) == sorted(parts.v_index.ravel())
    # Only the four foot spheres collide, one per foot body.
    inspector = scene_graph.model_inspector()
    colliding = [
        plant.GetBodyFromFrameId(inspector.GetFrameId(g))
        for g in inspector.GetAllGeometryIds(Role.kProximity)
    ]
    assert sorted(b.name() for b in colliding) == sorted(description.foot_bodies)
    # Standing posture: level base, the lowest foot sphere touching z = 0.
    context = plant.CreateDefaultContext()
    z = [plant.EvalBodyPoseInWorld(context, b).translation()[2] for b in parts.feet]
    np.testing.assert_allclose(min(z) - description.foot_radius, 0.0, atol=1e-9)
    # The model's visual meshes are kept.
    visuals = inspector.GetAllGeometryIds(Role.kIllustration)
    assert len(visuals) >= 12


@needs_robots
@pytest.mark.parametrize("model", ROBOTS)
def test_point_mass_parameters_come_from_the_kinematics(model):
    robot = load_scenario(ROBOT_SCENARIOS, model).robot
    plant_mass = robot.mass
    assert 1.0 < plant_mass < 200.0
    assert robot.leg_length_min < robot.nominal_com_height < robot.leg_length_max
    assert robot.com_height_min < robot.nominal_com_height < robot.com_height_max
    # The step box reaches farther forward than back; the CoP box is inside the feet's
    # reach at the nominal height.
    assert robot.step_forward_min < 0.0 < robot.step_forward_max
    reach = np.sqrt(robot.leg_length_max**2 - robot.nominal_com_height**2)
    assert robot.cop_forward_max < reach and robot.step_forward_max < 2 * reach
    # A scenario's own value wins over the derived one.
    own = load_scenario(ROBOT_SCENARIOS, model, "{robot: {mass: 7.5}}").robot
    assert own.mass == 7.5 and own.nominal_com_height == robot.nominal_com_height


@needs_robots
@pytest.mark.parametrize("model", ROBOTS)
def test_scaled_walk_flat_plans_and_the_robot_follows(model):
    scenario = load_scenario(ROBOT_SCENARIOS, model)
    res = plan_long_term(scenario)
    assert res.result.success, res.result.status
    bad = {family: v for family, v in res.violations.items() if v > TOLERANCE}
    assert not bad, bad
    np.testing.assert_allclose(res.plan.com_position[-1][:2], scenario.task.target, atol=0.05)
    motion = robot_motion_from_plan(res.plan, scenario)
    figures = motion.figures()
    assert figures["num_unreachable"] == 0, motion.unreachable[:5]
    assert figures["max_stance_foot_error"] < 0.01
    assert figures["max_foothold_error"] < 0.01
    assert figures["min_foot_clearance"] > -1e-6
    assert figures["joint_limits_ok"], figures["joint_limit_violation"]


@needs_robots
@pytest.mark.slow
@pytest.mark.parametrize("model", ROBOTS)
def test_replay_with_meshes_renders_in_chromium(model, tmp_path, meshcat):
    if chromium_path() is None:
        pytest.skip("chromium not installed: apt-get install chromium")
    scenario = load_scenario(ROBOT_SCENARIOS, model)
    plan = plan_long_term(scenario).plan
    outputs = write_plan_outputs(plan, scenario, tmp_path / "out", meshcat=meshcat)
    description = load_description(model)
    commands = decoded_commands(outputs.replay.read_text())
    base = f"/drake/robot_model/{description.model_name}/{description.base_body}"
    assert base.encode() in commands
    assert commands.count(b"_meshfile_geometry") >= 12
    png = tmp_path / "replay.png"
    stderr = replay_screenshot(outputs.replay, png, timeout=300)
    assert png.is_file(), stderr[-2000:]
    rgb = matplotlib.image.imread(png)[..., :3]
    assert rgb.shape[:2] == SCREENSHOT_SIZE[::-1]
    assert rgb.var() > 1e-3


# Robots known to fall under full physics, model: reason (strict xfail). ANYmal C fell
# in its second step with the Jacobian-transpose split; with the stance QP it walks.
PHYSICS_FAILS: dict = {}


@needs_robots
@pytest.mark.slow
@pytest.mark.parametrize(
    "model",
    [
        pytest.param(m, marks=pytest.mark.xfail(strict=True, reason=PHYSICS_FAILS[m]))
        if m in PHYSICS_FAILS
        else m
        for m in ROBOTS
    ],
)
def test_robot_walks_a_few_steps_under_full_physics(model):
    base = load_scenario(ROBOT_SCENARIOS, model)
    stance = base.gait.segments[0].stance_duration
    # Four steps of the scaled walk, half its distance.
    target = [0.5 * base.task.target[0], 0.0]
    text = (
        f"{{gait: {{segments: [{{kind: walking_trot, steps: 4, stance_duration: {stance}}}]}},"
        f" task: {{target: {target}}}, simulation: {{plant: multibody, time_limit: 8.0}}}}"
    )
    scenario = load_scenario(ROBOT_SCENARIOS, model, text)
    plan = plan_long_term(scenario).plan
    result = run(scenario, plan, progress=False)
    assert not result.fell, result.termination
    assert result.final_position_error < 0.05, (result.termination, result.final_position_error)
    assert result.max_torque_ratio <= 1.0 + 1e-9
