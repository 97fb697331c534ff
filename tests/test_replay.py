"""The quadruped following the walk_flat plan: its feet stand on the footholds, never go
below the terrain, its joints stay within their limits; and the HTML replay, rendered in
headless Chromium, shows the robot's blue torso."""

from __future__ import annotations

import base64
import re
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from helpers import WALK_FLAT

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.quadruped import LEG_NAMES
from drake_locomotion.scenario import load_scenario
from drake_locomotion.visualization.replay import PlanOutputs, write_plan_outputs
from drake_locomotion.visualization.robot_replay import RobotReplay, robot_motion_from_plan
from drake_locomotion.visualization.screenshot import (
    SCREENSHOT_SIZE,
    chromium_path,
    replay_screenshot,
)

SCENARIO_FILE = WALK_FLAT


@pytest.fixture(scope="module")
def walk_flat():
    scenario = load_scenario(SCENARIO_FILE)
    return scenario, plan_long_term(scenario).plan


@pytest.fixture(scope="module")
def motion(walk_flat):
    scenario, plan = walk_flat
    return robot_motion_from_plan(plan, scenario)


def test_robot_motion_follows_walk_flat(walk_flat, motion):
    scenario, plan = walk_flat
    n = len(plan.times)
    assert motion.q.shape == (n, 19)
    assert motion.feet.shape == motion.feet_targets.shape == (n, 4, 3)
    assert motion.unreachable == []
    # Stance feet: each pair's midpoint on its foothold, each foot on its target.
    assert motion.max_foothold_error < 0.01, motion.max_foothold_error
    assert motion.max_stance_foot_error < 0.01, motion.max_stance_foot_error
    # No foot below the flat ground (z = 0): the contact point is the sphere's bottom.
    assert motion.min_foot_clearance > -1e-4, motion.min_foot_clearance
    assert np.all(motion.feet[..., 2] > -1e-4)
    # Every swing foot is lifted off the ground somewhere in its swing.
    swinging = ~motion.in_stance[:-1]
    assert swinging.any()
    for i, leg in enumerate(LEG_NAMES):
        if swinging[:, i].any():
            assert (
                motion.feet[:-1, i, 2][swinging[:, i]].max()
                > 0.5 * scenario.simulation.swing_height
            ), leg
    assert motion.joint_limits_ok
    assert motion.joint_limit_violation == 0.0 and motion.joint_limit_margin > 0.0
    # The IK of the 81 knots is fast enough for tests.
    assert motion.ik_time_s < 3.0, motion.ik_time_s
    figures = motion.figures()
    assert figures["num_unreachable"] == 0 and figures["joint_limits_ok"] is True


def decoded_commands(html: str) -> bytes:
    """The msgpack commands that StaticHtml embeds as base64 data URLs, concatenated."""
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return b"".join(base64.b64decode(b) for b in blobs)


def test_record_makes_the_meshcat_animation(walk_flat, motion, meshcat):
    _, plan = walk_flat
    replay = RobotReplay(meshcat, frames_per_second=1.0 / plan.dt)
    anim = replay.record(motion.times, motion.q)
    assert anim.frames_per_second() == pytest.approx(1.0 / plan.dt)
    assert meshcat.HasPath("robot_model/quadruped/torso")
    commands = decoded_commands(meshcat.StaticHtml())
    assert b"set_animation" in commands
    assert b"/drake/robot_model/quadruped/front_left_foot" in commands
    with pytest.raises(ValueError):
        replay.record(motion.times[:3], motion.q[:2])


def torso_pixels(rgb: np.ndarray) -> np.ndarray:
    """Pixels of the torso's blue (RGBA 0.1 0.45 0.85) under Meshcat's shading.

    Calibrated on the walk_flat render: the lit top face renders near (0.22, 0.59, 0.89)
    and the shaded sides near (0.0, 0.43, 0.80), both blue-dominant with green well above
    red. The plan's virtual legs (lines of RGBA 0.1 0.3 0.9) are also blue-dominant, but
    their anti-aliased blends with the grey background and the ground have g - r < 0.17;
    hence g - r > 0.25. A replay of the same plan without the robot has < 80 such pixels
    (the origin's z axis), the robot's 7000-10000."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (b > 0.55) & (b - r > 0.35) & (b - g > 0.15) & (g - r > 0.25)


def test_replay_html_shows_the_robot(walk_flat, tmp_path: Path, meshcat):
    if chromium_path() is None:
        pytest.skip("chromium not installed: apt-get install chromium")
    scenario, plan = walk_flat
    outputs = write_plan_outputs(plan, scenario, tmp_path / "out", meshcat=meshcat)
    assert isinstance(outputs, PlanOutputs)
    assert dict(outputs) == {
        "figure": tmp_path / "out" / "plan.png",
        "replay": tmp_path / "out" / "replay.html",
    }
    assert outputs.figure.is_file() and outputs.replay.stat().st_size > 100_000
    assert outputs.robot["num_unreachable"] == 0
    commands = decoded_commands(outputs.replay.read_text())
    for path in (
        b"/drake/robot/com",
        b"/drake/robot_model/quadruped/torso",
        b"/drake/plan/com_path",
    ):
        assert path in commands, path

    png = tmp_path / "replay.png"
    stderr = replay_screenshot(outputs.replay, png, timeout=120)
    assert png.is_file(), stderr[-2000:]

    rgb = matplotlib.image.imread(png)[..., :3]
    assert rgb.shape[:2] == SCREENSHOT_SIZE[::-1], rgb.shape
    assert rgb.var() > 1e-3, rgb.var()  # not a blank page
    torso = torso_pixels(rgb)
    assert torso.sum() > 2000, torso.sum()
    # The torso is in the view, not cut at an edge.
    rows, cols = np.nonzero(torso)
    assert 0 < rows.min() and rows.max() < 799 and 0 < cols.min() and cols.max() < 1279
