"""The torso box in obstacle avoidance (drake_locomotion/torso.py): its size from the robot
model as Drake loads it, the exact clearance against closed forms, the sampled rows
implying the exact clearance, the duck under a cylinder lower than the torso's top that
the CoM-point rows do not make, and the check catching a torso in a cylinder."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import SCENARIOS, copy_plan

from drake_locomotion.obstacles import clearance_radius
from drake_locomotion.planning.check import TOLERANCE, check_plan, torso_clearances
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.problem import body_robot, scenario_torso
from drake_locomotion.scenario import Obstacle, load_scenario
from drake_locomotion.torso import (
    TorsoBox,
    box_clearance,
    sample_offsets,
    torso_box_from_model,
)

DUCK = SCENARIOS / "duck_under_torso.yaml"


def test_the_envelope_holds_the_torso_and_hips_as_drake_loads_them():
    """The envelope is the smallest axis-aligned box in the torso frame that holds the
    torso's and the hips' drawn geometry (the hips at any hip_aa angle: it turns them
    about their own axis), as Drake loads the model (only the feet collide)."""
    from pydrake.geometry import SceneGraph
    from pydrake.multibody.plant import MultibodyPlant

    from drake_locomotion.body_clearance import robot_shapes
    from drake_locomotion.quadruped import add_quadruped

    plant = MultibodyPlant(0.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    model = add_quadruped(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    torso = plant.GetBodyByName("torso")
    box = torso_box_from_model()
    lo = np.asarray(box.offset) - box.half_extents
    hi = np.asarray(box.offset) + box.half_extents
    names = ("torso", "front_left_hip", "front_right_hip", "hind_left_hip", "hind_right_hip")
    shapes = [s for s in robot_shapes(plant, scene_graph, model) if s.body_name in names]
    assert {s.body_name for s in shapes} == set(names)
    touched = np.zeros((2, 3), dtype=bool)
    rng = np.random.default_rng(3)
    for angle in (0.0, *rng.uniform(-0.6, 0.6, 3)):
        for leg in ("front_left", "front_right", "hind_left", "hind_right"):
            plant.GetJointByName(f"{leg}_hip_aa").set_angle(context, angle)
        X_WT = plant.EvalBodyPoseInWorld(context, torso)
        for s in shapes:
            X_TB = X_WT.inverse() @ plant.EvalBodyPoseInWorld(
                context, plant.GetBodyByName(s.body_name)
            )
            # The piece's extreme points along the torso axes (a cylinder's rim, not
            # only its end centres: its radius perpendicular to its axis).
            points = (X_TB.rotation().matrix() @ s.points_B.T).T + X_TB.translation()
            axis = points[-1] - points[0] if len(points) == 2 else np.zeros(3)
            n = np.linalg.norm(axis)
            u = np.abs(axis / n) if n > 0 else np.zeros(3)
            reach = s.radius * np.sqrt(np.maximum(1 - u * u, 0.0)) if n > 0 else s.radius
            low, high = points.min(axis=0) - reach, points.max(axis=0) + reach
            assert np.all(low >= lo - 1e-9) and np.all(high <= hi + 1e-9), s.body_name
            touched |= np.stack([np.isclose(low, lo), np.isclose(high, hi)])
    # ... and the smallest one: every face of the envelope touches a piece.
    assert touched.all()
    # The hips stick out of the torso box sideways: the envelope is wider than it.
    assert box.half_extents[1] > 0.15 + 0.04


BOX = TorsoBox(half_extents=(0.4, 0.15, 0.075), offset=(0.0, 0.0, 0.0), sample_spacing=0.1)


def test_box_clearance_matches_closed_forms():
    horizontal = Obstacle(kind="horizontal", center=[1.0, 0.8], radius=0.15, security_radius=0.05)
    R = clearance_radius(horizontal)
    # Right under the axis: the gap between the torso's top and the axis, less R.
    c = np.array([[1.0, 0.0, 0.54]])
    np.testing.assert_allclose(box_clearance(BOX, horizontal, c, 0.0), 0.8 - 0.615 - R)
    # Turned 90°: the box's shadow in x-z is its width, so at 0.3 m from the axis in x
    # the corner (0.15, 0.075) away is what is nearest.
    c = np.array([[0.7, 0.0, 0.54]])
    expected = np.hypot(0.3 - 0.15, 0.8 - 0.615) - R
    np.testing.assert_allclose(box_clearance(BOX, horizontal, c, np.pi / 2), expected)
    vertical = Obstacle(kind="vertical", center=[0.0, 0.5], radius=0.1, security_radius=0.05)
    # Heading along x: the side face is 0.15 m from the CoM; heading along y: the front
    # face is 0.4 m from it.
    c = np.zeros((1, 3))
    np.testing.assert_allclose(box_clearance(BOX, vertical, c, 0.0), 0.5 - 0.15 - 0.15)
    np.testing.assert_allclose(box_clearance(BOX, vertical, c, np.pi / 2), 0.5 - 0.4 - 0.15)
    # The axis inside the box: negative, deeper than the clearance radius.
    assert box_clearance(BOX, vertical, np.array([[0.0, 0.45, 0.5]]), 0.0)[0] < -0.15


@pytest.mark.parametrize("kind", ["horizontal", "vertical"])
@pytest.mark.parametrize("radius", [0.05, 0.12, 0.15, 0.2])
def test_sampled_rows_imply_the_exact_clearance(kind, radius):
    """Wherever every sample point of the box is R' from the axis (what the program's
    rows hold), the whole box is R from it; and the rows do not give much away."""
    ob = Obstacle(kind=kind, center=[0.0, 0.0], radius=radius, security_radius=0.0)
    rng = np.random.default_rng(1)
    held, worst = 0, np.inf
    for psi in (0.0, 0.3, 1.2):
        offsets, R_rows = sample_offsets(BOX, ob, psi)
        axes = [0, 1] if kind == "vertical" else [0, 2]
        com = np.zeros((4000, 3))
        com[:, axes] = rng.uniform(-0.8, 0.8, size=(4000, 2))
        points = com[:, axes][:, None, :] + offsets[None]
        rows_hold = np.all(np.linalg.norm(points, axis=-1) >= R_rows, axis=1)
        exact = box_clearance(BOX, ob, com, psi)
        held += int(rows_hold.sum())
        worst = min(worst, float(exact[rows_hold].min()))
        # Conservative by at most the sagitta R' - R.
        assert np.all(exact[~rows_hold] < R_rows - radius + 1e-12)
    assert held > 500
    assert worst >= -1e-12


def test_the_centre_line_replaces_the_interior_grid_when_the_disk_barely_fits():
    """m / 2 < R <= m (m the short half-extent): the boundary and the long axis' centre
    line; R <= m / 2: the whole grid; R > m: the boundary alone."""
    counts = {}
    for radius in (0.05, 0.12, 0.2):
        ob = Obstacle(kind="vertical", center=[0.0, 0.0], radius=radius, security_radius=0.0)
        offsets, _R = sample_offsets(BOX, ob, 0.0)
        counts[radius] = len(offsets)
        inner = np.all(np.abs(offsets) < np.array(BOX.half_extents[:2]) - 1e-9, axis=1)
        if radius == 0.12:
            assert np.allclose(offsets[inner, 1], 0.0) and inner.sum() == 7
    assert counts[0.05] == 9 * 4 and counts[0.12] == 2 * 9 + 2 * 2 + 7 and counts[0.2] == 22


@pytest.fixture(scope="module")
def duck_plans():
    scenario = load_scenario(DUCK)
    upright = dataclasses.replace(
        scenario, obstacle_avoidance=dataclasses.replace(scenario.obstacle_avoidance, torso=False)
    )
    return scenario, plan_long_term(scenario), plan_long_term(upright)


def test_the_torso_ducks_under_a_cylinder_the_com_point_clears(duck_plans):
    scenario, torso, point = duck_plans
    ob = scenario.obstacles[0]
    box = scenario_torso(scenario)
    # With the torso: feasible on every family (the torso's included), the box clear
    # of the cylinder at every knot, and the CoM below where the torso's top touches.
    assert torso.success, torso.result.status
    assert torso.violations["torso_obstacles_eq16"] <= TOLERANCE
    assert torso_clearances(torso.plan, torso.spec).min() >= -TOLERANCE
    top_clear = ob.center[1] - clearance_radius(ob) - box.half_extents[2]
    assert torso.plan.com_position[:, 2].min() < top_clear
    # The CoM point alone clears the cylinder walking upright, with the torso in it.
    assert point.success, point.result.status
    assert point.plan.com_position[:, 2].min() > top_clear + 0.02
    spec = dataclasses.replace(point.spec, torso=box)
    assert check_plan(point.plan, spec)["torso_obstacles_eq16"] > 0.02


def test_check_catches_a_torso_in_the_cylinder(duck_plans):
    _, torso, _ = duck_plans
    plan = copy_plan(torso.plan)
    k = int(np.argmin(np.abs(plan.com_position[:, 0] - 1.2)))
    plan.com_position[k, 2] += 0.05
    assert check_plan(plan, torso.spec)["torso_obstacles_eq16"] > 0.03


@pytest.mark.slow
@pytest.mark.parametrize("stem", ["duck_under_torso", "online_duck_torso"])
def test_the_mpc_keeps_the_torso_clear_in_closed_loop(stem):
    """Known to the long-term plan (which ducks) or only to the MPC (the plan walks
    upright under it): the MPC's own torso rows keep the box clear."""
    from drake_locomotion.simulation import run

    scenario = load_scenario(SCENARIOS / f"{stem}.yaml")
    plan = plan_long_term(scenario).plan
    result = run(scenario, plan, progress=False)
    assert result.success, result.termination
    box = scenario_torso(scenario)
    clear = box_clearance(box, scenario.obstacles[0], result.com_position, plan.headings[0])
    # Every logged CoM state keeps the box clear, within the MPC's accept_violation.
    assert clear.min() >= -scenario.mpc.accept_violation
    assert result.com_position[:, 2].min() < 0.505
    if not scenario.obstacles[0].known_to_planner:
        assert plan.com_position[:, 2].min() > 0.53  # the ducking is the MPC's alone


def test_auto_keeps_the_envelope_out_under_multibody_only():
    """obstacle_avoidance.torso auto (the default): the point mass keeps the paper's
    CoM-point rows only, the multibody robot its body envelope too, with its own margin
    from the cylinder's surface when torso_margin is set (else the security radius)."""
    from drake_locomotion.scenario import ScenarioError
    from drake_locomotion.torso import torso_radius

    duck = SCENARIOS / "duck_under.yaml"
    point_mass = load_scenario(duck)
    assert point_mass.obstacle_avoidance.torso == "auto"
    assert scenario_torso(point_mass) is None
    multibody = load_scenario(duck, scenario_text="{simulation: {plant: multibody}}")
    box = scenario_torso(multibody)
    ob = multibody.obstacles[0]
    avoid = multibody.obstacle_avoidance
    assert box is not None and box.margin == avoid.torso_margin
    # Eq. 9's r_low for the crouch under the bar: the multibody robot's only.
    assert body_robot(multibody).leg_length_min == avoid.torso_leg_length_min
    assert body_robot(point_mass) is point_mass.robot
    assert torso_radius(box, ob) == pytest.approx(ob.radius + box.margin)
    off = load_scenario(
        duck, scenario_text="{simulation: {plant: multibody}, obstacle_avoidance: {torso: false}}"
    )
    assert scenario_torso(off) is None
    no_margin = dataclasses.replace(box, margin=None)
    assert torso_radius(no_margin, ob) == pytest.approx(clearance_radius(ob))
    with pytest.raises(ScenarioError, match="obstacle_avoidance.torso"):
        load_scenario(duck, scenario_text="{obstacle_avoidance: {torso: sometimes}}")
    with pytest.raises(ScenarioError, match="obstacle_avoidance.torso_margin"):
        load_scenario(duck, scenario_text="{obstacle_avoidance: {torso_margin: -0.1}}")


def test_the_long_term_plan_keeps_more_margin_round_a_post_than_the_mpc():
    """obstacle_avoidance.torso_plan_margin: the long-term program's envelope rows hold a
    vertical cylinder that much farther (the MPC's, `scenario_torso`, do not); a
    horizontal one is not moved (the crouch under a bar has no room for it)."""
    from drake_locomotion.planning.problem import long_term_spec
    from drake_locomotion.scenario import ScenarioError
    from drake_locomotion.torso import torso_radius

    text = "{simulation: {plant: multibody}, obstacle_avoidance: {torso_plan_margin: 0.04}}"
    post = load_scenario(SCENARIOS / "obstacle_target.yaml", scenario_text=text)
    extra = post.obstacle_avoidance.torso_plan_margin
    assert extra == 0.04
    ob = post.obstacles[0]
    mpc_box, plan_box = scenario_torso(post), long_term_spec(post).torso
    assert torso_radius(mpc_box, ob) == pytest.approx(clearance_radius(ob))
    assert torso_radius(plan_box, ob) == pytest.approx(clearance_radius(ob) + extra)
    offsets, R_plan = sample_offsets(plan_box, ob, 0.0)
    R = clearance_radius(ob)
    R_mpc = sample_offsets(mpc_box, ob, 0.0)[1]
    assert R_plan**2 - R_mpc**2 == pytest.approx((R + extra) ** 2 - R**2)
    bar = load_scenario(SCENARIOS / "duck_under.yaml", scenario_text=text)
    plan_bar = long_term_spec(bar).torso
    assert torso_radius(plan_bar, bar.obstacles[0]) == torso_radius(
        scenario_torso(bar), bar.obstacles[0]
    )
    with pytest.raises(ScenarioError, match="obstacle_avoidance.torso_plan_margin"):
        load_scenario(
            SCENARIOS / "obstacle_target.yaml",
            scenario_text="{obstacle_avoidance: {torso_plan_margin: -0.1}}",
        )
