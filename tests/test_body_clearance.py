"""The whole robot against the obstacle cylinders (`body_clearance`): the planar hull
distance, the gap of a shape to a cylinder's surface, and the monitor on the built-in
model standing at known heights under a horizontal cylinder and beside a vertical one."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_locomotion.body_clearance import (
    BodyClearanceMonitor,
    cylinder_gap,
    robot_shapes,
    signed_distance_to_hull_2d,
)
from drake_locomotion.multibody_world import add_multibody_quadruped, standing_positions
from drake_locomotion.robots.kinematics import robot_in_plant
from drake_locomotion.scenario import Obstacle, load_scenario
from drake_locomotion.torso import torso_box_from_model


def test_the_hull_distance_is_signed():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]])
    assert signed_distance_to_hull_2d(np.array([2.0, 0.5]), square) == pytest.approx(1.0)
    assert signed_distance_to_hull_2d(np.array([2.0, 2.0]), square) == pytest.approx(math.sqrt(2.0))
    assert signed_distance_to_hull_2d(np.array([0.5, 0.8]), square) == pytest.approx(-0.2)
    # A segment and a point.
    segment = np.array([[0.0, 0.0], [0.0, 1.0]])
    assert signed_distance_to_hull_2d(np.array([0.3, 0.5]), segment) == pytest.approx(0.3)
    assert signed_distance_to_hull_2d(np.array([0.3, 0.4]), segment[:1]) == pytest.approx(0.5)


def test_a_box_under_a_horizontal_cylinder():
    bar = Obstacle(kind="horizontal", center=[1.2, 0.67], radius=0.15, security_radius=0.05)
    # A box 0.8 x 0.3 x 0.15 centred at (1.2, 0, z): its top is z + 0.075.
    corners = np.array(
        [(x, y, z) for x in (0.8, 1.6) for y in (-0.15, 0.15) for z in (-0.075, 0.075)]
    )
    for z in (0.40, 0.445, 0.47):
        gap = cylinder_gap(bar, corners + (0.0, 0.0, z), 0.0)
        assert gap == pytest.approx((0.67 - 0.15) - (z + 0.075))
    # A sphere beside a vertical cylinder: centre distance less both radii.
    post = Obstacle(kind="vertical", center=[1.0, 0.0], radius=0.1)
    assert cylinder_gap(post, np.array([[1.0, 0.5, 0.3]]), 0.025) == pytest.approx(0.375)


def _standing(scenario_text: str, hip_height: float | None = None):
    scenario = load_scenario(scenario_text=scenario_text)
    builder = DiagramBuilder()
    plant, scene_graph, model = add_multibody_quadruped(builder, scenario)
    monitor = BodyClearanceMonitor(
        plant, scene_graph, model, robot_in_plant(plant).base, scenario.obstacles
    )
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, standing_positions(plant, (1.2, 0.0), hip_height=hip_height))
    return plant, context, monitor


def test_the_model_s_bodies_are_all_measured():
    scenario = load_scenario(scenario_text="{}")
    builder = DiagramBuilder()
    plant, scene_graph, model = add_multibody_quadruped(builder, scenario)
    names = {s.body_name for s in robot_shapes(plant, scene_graph, model)}
    parts = robot_in_plant(plant)
    assert parts.base.name() in names
    assert {b.name() for b in parts.feet} <= names
    assert any("thigh" in n for n in names) and any("shank" in n for n in names)


@pytest.mark.parametrize("hip_height", [0.54, 0.42])
def test_the_torso_decides_the_gap_under_a_bar(hip_height):
    bar = "{obstacles: [{kind: horizontal, center: [1.2, 0.67], radius: 0.15}]}"
    plant, context, monitor = _standing(bar, hip_height)
    monitor.update(context, 0.0)
    torso = robot_in_plant(plant).base
    top = plant.EvalBodyPoseInWorld(context, torso).translation()[2]
    top += torso_box_from_model().half_extents[2]
    # The torso is level and longer than the bar's shadow: its top is nearest.
    assert monitor.result.body == torso.name()
    assert monitor.result.gap == pytest.approx(0.52 - top, abs=1e-9)
    assert (monitor.result.contact_time is not None) == (top > 0.52)


def test_a_far_cylinder_is_not_measured():
    post = "{obstacles: [{kind: vertical, center: [6.0, 0.0], radius: 0.1}]}"
    _, context, monitor = _standing(post)
    monitor.update(context, 0.0)
    assert monitor.result.gap == math.inf


def test_the_hull_distance_matches_the_hull_s_edges_on_random_sets():
    from drake_locomotion.body_clearance import _hull_2d

    rng = np.random.default_rng(1)
    for _ in range(500):
        points = rng.normal(size=(rng.integers(3, 9), 2))
        q = 1.5 * rng.normal(size=2)
        hull = _hull_2d(points)
        edges = [(hull[k], hull[(k + 1) % len(hull)]) for k in range(len(hull))]

        def to_edge(a, b, q=q):
            s = np.clip((q - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
            return float(np.linalg.norm(q - (a + s * (b - a))))

        inside = all(
            (b[0] - a[0]) * (q[1] - a[1]) >= (b[1] - a[1]) * (q[0] - a[0]) for a, b in edges
        )
        expected = min(to_edge(a, b) for a, b in edges) * (-1.0 if inside else 1.0)
        assert signed_distance_to_hull_2d(q, points) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("gap", [0.03, -0.02])
def test_the_envelope_holds_the_hips_beside_a_post(gap):
    """A post beside the front-left hip, which sticks out of the torso box sideways:
    the envelope (torso.py, margin 0) measures the hip's gap the monitor measures, where
    the torso box alone would leave the hip's 5 cm out."""
    from drake_locomotion.torso import TorsoBox, box_clearance

    plant, context, _ = _standing("{}")
    X = plant.EvalBodyPoseInWorld(context, robot_in_plant(plant).base)
    p = X.translation()
    envelope = torso_box_from_model(margin=0.0)
    side = envelope.half_extents[1]
    centre = [float(p[0] + 0.3), float(p[1] + side + 0.1 + gap)]
    text = f"{{obstacles: [{{kind: vertical, center: {centre}, radius: 0.1, security_radius: 0}}]}}"
    plant, context, monitor = _standing(text)
    (post,) = monitor.obstacles
    monitor.update(context, 0.0)
    assert monitor.result.body == "front_left_hip"
    assert monitor.result.gap == pytest.approx(gap, abs=1e-6)
    com = p[None, :]
    assert box_clearance(envelope, post, com, 0.0)[0] == pytest.approx(gap, abs=1e-6)
    torso_only = TorsoBox((0.4, 0.15, 0.075), (0.0, 0.0, 0.0), margin=0.0)
    assert box_clearance(torso_only, post, com, 0.0)[0] == pytest.approx(gap + 0.05, abs=1e-6)
