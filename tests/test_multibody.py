"""Full physics: the quadruped as a MultibodyPlant with contact, its state estimator, its
controller (stance forces by Jacobian transpose, swing arcs) and pushes.

The run with the reactive planner (`simulation.run` on `plant: multibody`, also through
apps/simulate.py): summary keys, fall detection, the Meshcat recording.

Run with `-s` to see the measured figures (GRF error, walk distance, attitude, torque
use, real-time factor); the figures are printed, the physics is asserted.
"""

from __future__ import annotations

import base64
import dataclasses
import json
import re
import subprocess
import sys
import time

import numpy as np
import pytest
from helpers import ROOT, SCENARIOS, WALK_FLAT, contact_force_on_robot, foot_contact_forces
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_locomotion.control.swing import obstacle_detour
from drake_locomotion.diagrams.multibody import add_multibody_loop, build_multibody_diagram
from drake_locomotion.multibody_world import (
    add_multibody_quadruped,
    standing_com_offset,
    standing_positions,
)
from drake_locomotion.planning.plan import Plan
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.quadruped import FOOT_RADIUS, robot_in_plant
from drake_locomotion.run_result import MULTIBODY_SUMMARY_KEYS, SUMMARY_KEYS
from drake_locomotion.scenario import Push, load_scenario, scenario_names
from drake_locomotion.simulation import run
from drake_locomotion.systems.plan_source import PlanSource
from drake_locomotion.systems.quadruped_controller import ControllerGains, QuadrupedController
from drake_locomotion.systems.state_estimator import StateEstimator
from drake_locomotion.terrain import TerrainModel
from drake_locomotion.visualization.live import CONTACT_FORCES_PREFIX, ROBOT_MODEL_PREFIX

NOMINAL_HEIGHT = 0.54  # torso height standing [m]


@pytest.fixture(scope="module")
def walk_flat():
    return load_scenario(WALK_FLAT)


def _torso_roll_pitch(plant, context) -> tuple[float, float]:
    rpy = RollPitchYaw(plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("torso")).rotation())
    return abs(rpy.roll_angle()), abs(rpy.pitch_angle())


def _loop(scenario, *, grf=None, source=None, push=(0.0, 0.0, 0.0)):
    """Plant + estimator + controller + push converter, the controller driven by
    `source` (a system with an `mpc_solution` output) or standing, optionally on a
    commanded GRF; the robot standing with its CoM over the origin."""
    builder = DiagramBuilder()
    loop = add_multibody_loop(builder, scenario)
    accel = builder.AddSystem(ConstantVectorSource(np.asarray(push, dtype=float)))
    builder.Connect(accel.get_output_port(), loop.perturbation.disturbance_input)
    if grf is not None:
        command = builder.AddSystem(ConstantVectorSource(np.asarray(grf, dtype=float)))
        builder.Connect(command.get_output_port(), loop.controller.desired_grf_input)
    if source is not None:
        builder.AddSystem(source)
        builder.Connect(source.GetOutputPort("mpc_solution"), loop.controller.mpc_solution_input)
    loop.plant.SetDefaultPositions(standing_positions(loop.plant, (0.0, 0.0)))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    return loop, simulator


# Drawn pieces of the built-in model's torso and legs (torso box; hip, thigh and shank of
# each leg) that collide with obstacles when a scenario has some.
BODY_PIECES = 1 + 4 * 3


def test_plant_has_scenario_geometry():
    """Every scenario builds; feet + ground pieces + obstacles collide, and with
    obstacles the torso and legs too."""
    for path in sorted(SCENARIOS.glob("*.yaml")):
        for name in scenario_names(path):
            scenario = load_scenario(path, name)
            builder = DiagramBuilder()
            plant, _, _ = add_multibody_quadruped(builder, scenario)
            terrain = scenario.terrain
            ground = {"flat": 1, "slope": 1, "step": 2}.get(
                terrain.kind, np.size(terrain.map_heights)
            )
            expected = 4 + ground + len(scenario.obstacles)
            expected += BODY_PIECES if scenario.obstacles else 0
            assert plant.num_collision_geometries() == expected, f"{path.name}: {name}"
            assert plant.time_step() == scenario.simulation.multibody_time_step


def test_the_body_collides_with_obstacles_only():
    """The torso's and legs' collision geometry meets the obstacles and nothing else;
    the feet keep every contact they had."""
    scenario = load_scenario(SCENARIOS / "duck_under.yaml")
    builder = DiagramBuilder()
    plant, scene_graph, model = add_multibody_quadruped(builder, scenario)
    inspector = scene_graph.model_inspector()
    feet = {
        g
        for name in robot_in_plant(plant).description.foot_bodies
        for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name, model))
    }
    robot = {
        g
        for i in plant.GetBodyIndices(model)
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(i))
    }
    world = plant.GetCollisionGeometriesForBody(plant.world_body())
    obstacles = {g for g in world if inspector.GetName(g) == "obstacle_0"}
    assert len(obstacles) == 1 and len(robot - feet) == BODY_PIECES
    body_pairs = feet_pairs = 0
    for a, b in inspector.GetCollisionCandidates():
        pair = {a, b}
        if pair & (robot - feet):
            assert pair & obstacles, [inspector.GetName(g) for g in pair]
            body_pairs += 1
        elif pair & feet:
            feet_pairs += 1
    assert body_pairs == BODY_PIECES
    # Each foot against the ground and the obstacle, and the feet among themselves.
    assert feet_pairs == 4 * 2 + 6


def test_standing_positions_center_the_com_over_the_feet():
    builder = DiagramBuilder()
    plant, _, model = add_multibody_quadruped(builder, load_scenario())
    q = standing_positions(plant, (0.3, -0.2), yaw=0.4)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    feet = np.array(
        [
            plant.EvalBodyPoseInWorld(
                context, plant.GetBodyByName(f"{leg}_foot", model)
            ).translation()
            for leg in ("front_left", "front_right", "hind_left", "hind_right")
        ]
    )
    np.testing.assert_allclose(
        plant.CalcCenterOfMassPositionInWorld(context)[:2], (0.3, -0.2), atol=1e-4
    )
    np.testing.assert_allclose(feet[:, :2].mean(axis=0), (0.3, -0.2), atol=1e-6)
    np.testing.assert_allclose(feet[:, 2], 0.025, atol=1e-9)  # spheres resting on z = 0


def test_state_estimator_com_matches_plant(walk_flat):
    builder = DiagramBuilder()
    plant, _, _ = add_multibody_quadruped(builder, walk_flat)
    true_com = builder.AddSystem(StateEstimator(plant, com_height_offset=0.0))
    point_mass = builder.AddSystem(StateEstimator(plant))
    builder.ExportInput(true_com.plant_state_input, "x0")
    builder.ExportInput(point_mass.plant_state_input, "x1")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.CreateDefaultContext()
    rng = np.random.default_rng(0)
    q = plant.GetPositions(plant_context) + 0.1 * rng.standard_normal(plant.num_positions())
    q[:4] /= np.linalg.norm(q[:4])
    v = rng.standard_normal(plant.num_velocities())
    plant.SetPositionsAndVelocities(plant_context, np.concatenate([q, v]))
    x = plant.GetPositionsAndVelocities(plant_context)
    diagram.get_input_port(0).FixValue(context, x)
    diagram.get_input_port(1).FixValue(context, x)
    expected = np.concatenate(
        [
            plant.CalcCenterOfMassPositionInWorld(plant_context),
            plant.CalcCenterOfMassTranslationalVelocityInWorld(plant_context),
        ]
    )
    got = true_com.com_state_output.Eval(true_com.GetMyContextFromRoot(context))
    np.testing.assert_allclose(got, expected, atol=1e-12)
    shifted = point_mass.com_state_output.Eval(point_mass.GetMyContextFromRoot(context))
    offset = standing_com_offset(plant)
    assert 0.05 < offset < 0.11  # the legs carry 18 of the 40 kg
    np.testing.assert_allclose(shifted - got, [0, 0, offset, 0, 0, 0], atol=1e-12)


def test_standing_contact_forces_sum_to_commanded_grf(walk_flat):
    """Four feet in stance realize f = (0, 0, m g): the plant's contact forces sum to it,
    and each foot's contact force is the one the controller commanded."""
    mass = 40.0
    command = -mass * GRAVITY
    loop, simulator = _loop(walk_flat, grf=command)
    simulator.AdvanceTo(0.5)
    plant_context = loop.plant.GetMyContextFromRoot(simulator.get_context())
    total = contact_force_on_robot(loop.plant, plant_context, loop.model)
    error = np.linalg.norm(total - command) / np.linalg.norm(command)
    print(f"\nstanding: contact force {total.round(2)} N vs {command} N, error {100 * error:.3f} %")
    np.testing.assert_allclose(
        total, command, rtol=0.02, atol=0.02 * mass * np.linalg.norm(GRAVITY)
    )
    per_foot = foot_contact_forces(loop.plant, plant_context, loop.model)
    np.testing.assert_allclose(
        per_foot, loop.controller.last_grf, atol=0.03 * mass * np.linalg.norm(GRAVITY)
    )
    # The stance QP's regularization leaves ~1e-5 of the force unmet.
    np.testing.assert_allclose(loop.controller.last_net_force, command, rtol=1e-3, atol=1e-3)
    torso = loop.plant.GetPositions(plant_context)[4:7]
    assert abs(torso[2] - NOMINAL_HEIGHT) < 0.01
    assert max(_torso_roll_pitch(loop.plant, plant_context)) < np.radians(1.0)


def test_push_changes_com_velocity_by_a_dt(walk_flat):
    """In the air (no contact), with the legs limp, a push a = F / m changes the CoM
    velocity by (g + a) Δt exactly: F = m a acts on the torso."""
    a = np.array([3.0, -1.5, 2.0])
    dt = 0.2
    builder = DiagramBuilder()
    loop = add_multibody_loop(builder, walk_flat)
    loop.plant.SetDefaultFloatingBaseBodyPose(
        loop.plant.GetBodyByName("torso"), RigidTransform([0.0, 0.0, 5.0])
    )
    builder.Connect(
        builder.AddSystem(ConstantVectorSource(a)).get_output_port(),
        loop.perturbation.disturbance_input,
    )
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    # Limp legs: replace the controller's actuation by zero torques.
    plant_context = loop.plant.GetMyContextFromRoot(context)
    loop.plant.get_actuation_input_port().FixValue(plant_context, np.zeros(12))
    estimator_context = loop.estimator.GetMyContextFromRoot(context)
    v0 = loop.estimator.com_state_output.Eval(estimator_context)[3:].copy()
    simulator.AdvanceTo(dt)
    v1 = loop.estimator.com_state_output.Eval(estimator_context)[3:]
    np.testing.assert_allclose(loop.perturbation.mass, 40.0)
    np.testing.assert_allclose(v1 - v0, (GRAVITY + a) * dt, rtol=1e-3, atol=1e-4)


def _in_place_plan(steps: int = 6, samples_per_step: int = 10, dt: float = 0.05) -> Plan:
    """A trot in place: CoM at rest 0.54 m over the origin, every foothold at it."""
    n = steps * samples_per_step
    return Plan(
        dt=dt,
        mass=40.0,
        times=np.arange(n + 1) * dt,
        com_position=np.tile([0.0, 0.0, NOMINAL_HEIGHT], (n + 1, 1)),
        com_velocity=np.zeros((n + 1, 3)),
        com_acceleration=np.zeros((n, 3)),
        footholds=np.zeros((steps, 3)),
        step_of_sample=np.repeat(np.arange(steps), samples_per_step),
        headings=np.zeros(steps),
        support_lines=np.zeros((steps, 3)),
        supports=["diagonal"] * steps,
        gait_kinds=["walking_trot"] * steps,
        initial_foothold=np.zeros(3),
    )


@pytest.mark.slow
def test_trot_in_place(walk_flat):
    """Played back, a trot in place lifts each pair in turn and keeps the torso level
    and over its start."""
    loop, simulator = _loop(walk_flat, source=PlanSource(_in_place_plan(), start_time=0.2))
    context = simulator.get_context()
    plant_context = loop.plant.GetMyContextFromRoot(context)
    foot = loop.plant.GetBodyByName("front_left_foot")
    worst, highest = 0.0, 0.0
    for t in np.arange(0.05, 2.0 + 1e-9, 0.01):
        simulator.AdvanceTo(t)
        worst = max(worst, *_torso_roll_pitch(loop.plant, plant_context))
        highest = max(highest, loop.plant.EvalBodyPoseInWorld(plant_context, foot).translation()[2])
    c = loop.estimator.com_state_output.Eval(loop.estimator.GetMyContextFromRoot(context))
    print(f"\ntrot in place: max roll/pitch {np.degrees(worst):.1f} deg, CoM {c[:3].round(3)}")
    assert highest > 0.025 + 0.05  # the swing arc lifted the foot (swing height 0.08 m)
    assert worst < np.radians(10.0)
    np.testing.assert_allclose(c[:3], [0.0, 0.0, NOMINAL_HEIGHT], atol=0.05)


@pytest.mark.slow
def test_walk_flat_closed_loop(walk_flat, walk_flat_sqp):
    """The reactive loop on the multibody robot: 2 s of walk_flat (four steps) stay
    upright, at height, and move forward; torques stay within the effort limits."""
    built = build_multibody_diagram(walk_flat, walk_flat_sqp.plan, TerrainModel(walk_flat.terrain))
    plant, model = built.loop.plant, built.loop.model
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(context)
    limits = built.loop.controller.effort_limits
    worst, lowest, torque_use = 0.0, np.inf, 0.0
    torso = plant.GetBodyByName("torso", model)
    x0 = plant.EvalBodyPoseInWorld(plant_context, torso).translation()[0]
    duration = 2.0
    start = time.perf_counter()
    for t in np.arange(0.01, duration + 1e-9, 0.01):
        simulator.AdvanceTo(t)
        worst = max(worst, *_torso_roll_pitch(plant, plant_context))
        lowest = min(lowest, plant.EvalBodyPoseInWorld(plant_context, torso).translation()[2])
        u = plant.get_actuation_input_port().Eval(plant_context)
        torque_use = max(torque_use, float(np.max(np.abs(u) / limits)))
    wall = time.perf_counter() - start
    distance = plant.EvalBodyPoseInWorld(plant_context, torso).translation()[0] - x0
    mpc = built.planner.mpc
    stats = mpc.get_stats(mpc.GetMyContextFromRoot(context))
    print(
        f"\nmultibody walk_flat {duration} s: forward {distance:.3f} m, max roll/pitch "
        f"{np.degrees(worst):.1f} deg, lowest torso {lowest:.3f} m, max |u|/limit "
        f"{torque_use:.2f}, real-time factor {duration / wall:.2f}, MPC median solve "
        f"{1e3 * np.median(stats.solve_times):.0f} ms, failures {stats.failures}"
    )
    assert worst < np.radians(20.0)
    assert lowest > 0.6 * NOMINAL_HEIGHT
    assert distance > 0.3
    assert torque_use <= 1.0 + 1e-9


# ----------------------------------------------------------------------------------
# The run (simulation.run) and apps/simulate.py with `simulation.plant: multibody`.


@pytest.mark.slow
def test_simulate_app_runs_the_multibody_plant(tmp_path):
    """apps/simulate.py on walk_flat with a multibody plant for 2 s: the summary JSON has
    the usual keys and the multibody ones, and the robot did not fall."""
    summary_path = tmp_path / "summary.json"
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "apps" / "simulate.py"),
            "--scenario_file",
            str(WALK_FLAT),
            "--scenario_text",
            "{simulation: {plant: multibody, time_limit: 2.0}}",
            "--no_figures",
            "--no_progress",
            "--summary_json",
            str(summary_path),
            "--output_dir",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 1, done.stderr[-2000:]  # 2 s: not at the target yet
    assert "reactive run (multibody)" in done.stdout
    summary = json.loads(summary_path.read_text())
    assert list(summary) == [*SUMMARY_KEYS, *MULTIBODY_SUMMARY_KEYS]
    print(f"\napp, multibody walk_flat 2 s: {summary}")
    assert summary["fell"] is False and summary["success"] is False
    assert 0.0 < summary["max_roll_pitch_deg"] < 20.0
    assert 0.0 < summary["max_torque_ratio"] <= 1.0
    assert summary["realtime_factor"] > 0.0
    assert summary["steps_taken"] >= 4
    assert summary["final_position_error"] < 2.0 - 0.3  # it walked toward (2, 0)


@pytest.mark.slow
def test_run_multibody_records_the_robot_and_contact_forces(walk_flat, walk_flat_sqp, meshcat):
    """With a Meshcat, a short run records the robot (MeshcatVisualizer) and the contact
    force arrows (ContactVisualizer) into one animation with the reactive CoM, and keeps
    the point-mass drawing (environment, long-term plan)."""
    scenario = dataclasses.replace(
        walk_flat,
        simulation=dataclasses.replace(walk_flat.simulation, plant="multibody", time_limit=0.6),
    )
    result = run(scenario, walk_flat_sqp.plan, meshcat=meshcat, progress=False)
    assert result.plant == "multibody" and not result.fell
    np.testing.assert_allclose(result.sim_time_s, 0.6)
    assert result.target_tolerance == pytest.approx(max(0.10, scenario.simulation.target_tolerance))
    for path in (
        f"{ROBOT_MODEL_PREFIX}/quadruped/torso",
        CONTACT_FORCES_PREFIX,
        "reactive/com",
        "long_term",
        "environment",
    ):
        assert meshcat.HasPath(path), path
    html = meshcat.StaticHtml()
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    commands = b"".join(base64.b64decode(b) for b in blobs)
    assert commands.count(b"set_animation") == 1
    animation = commands[commands.index(b"set_animation") :]
    for path in (
        b"/drake/robot_model/quadruped/front_left_foot",
        b"/drake/contact_forces/point/",
        b"/drake/reactive/com",
    ):
        assert path in animation, path


@pytest.mark.slow
def test_a_hard_shove_is_a_fall(walk_flat, walk_flat_sqp):
    """A 0.5 s lateral shove of 12 m/s² (480 N) topples the robot: the run stops as
    fallen (torso tilt over 20° or torso below 60 % of its height), not a success."""
    shove = Push(steps=[0], acceleration=[0.0, 12.0, 0.0])
    scenario = dataclasses.replace(
        walk_flat,
        simulation=dataclasses.replace(
            walk_flat.simulation, plant="multibody", time_limit=3.0, pushes=[shove]
        ),
    )
    result = run(scenario, walk_flat_sqp.plan, progress=False)
    print(f"\nshove: {result.termination} at {result.sim_time_s:.2f} s")
    assert result.fell and not result.success
    assert result.termination.startswith("fell")
    assert result.sim_time_s < 3.0
    assert result.summary()["fell"] is True


def test_swing_detour_goes_around_a_pillar():
    """A swing between two footholds beside a pillar, whose straight path crosses it,
    is bent so that the foot sphere keeps the margin from the pillar's surface; a swing
    far from it is left straight."""
    scenario = load_scenario(
        scenario_text="{obstacles: [{kind: vertical, center: [0.5, 0.1], radius: 0.15}]}"
    )
    builder = DiagramBuilder()
    plant, _, _ = add_multibody_quadruped(builder, scenario)
    controller = QuadrupedController(
        plant, scenario.robot, TerrainModel(scenario.terrain), obstacles=scenario.obstacles
    )
    gains = ControllerGains()
    clear = 0.15 + FOOT_RADIUS + gains.swing_obstacle_margin
    p0, p1 = np.array([0.2, -0.05, 0.0]), np.array([0.8, -0.05, 0.0])
    pillars = controller._pillars
    bump, n = obstacle_detour(p0, p1, pillars, gains.swing_max_detour)
    assert 0.0 < bump <= gains.swing_max_detour
    np.testing.assert_allclose(n, [0.0, -1.0])  # away from the pillar, on the -y side
    s = np.linspace(0.0, 1.0, 401)
    sigma = s**3 * (10 - 15 * s + 6 * s * s)
    path = p0[:2] + sigma[:, None] * (p1 - p0)[:2] + bump * np.sin(np.pi * s)[:, None] * n
    gap = np.hypot(path[:, 0] - 0.5, path[:, 1] - 0.1)
    assert gap.min() > clear - 2e-3, gap.min()
    far = obstacle_detour(p0 - (0, 1, 0), p1 - (0, 1, 0), pillars, gains.swing_max_detour)
    assert far[0] == 0.0
