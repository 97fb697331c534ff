"""The multibody fall check's ground under the torso (`simulation.torso_ground`):
the mean of the terrain under the torso's two ends, so that a robot standing across a
step's edge is measured from between the levels its legs stand on."""

from __future__ import annotations

import math

import numpy as np

from drake_locomotion.scenario import Robot, Terrain
from drake_locomotion.simulation import FALL_TORSO_HEIGHT_FRACTION, torso_ground
from drake_locomotion.terrain import TerrainModel


def _watch(terrain: Terrain):
    return TerrainModel(terrain)


def _step_and_fall_height():
    """step_transition's 0.23 m step at x = 1.2 m, and the torso height that is a fall."""
    step = _watch(Terrain(kind="step", step_height=0.23, step_x=1.2))
    return step, FALL_TORSO_HEIGHT_FRACTION * Robot().nominal_com_height


def _ground(terrain, p, yaw=0.0):
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return torso_ground(terrain, p, R, Robot().hip_half_length)


def test_a_torso_across_a_steps_edge_is_measured_from_between_the_levels():
    # step_transition's straddle under full physics: torso 0.5 m up, just past the
    # 0.23 m step's edge, its legs on both levels. From the top alone it would read
    # below the fall height; between the levels it stands.
    watch, fall = _step_and_fall_height()
    p = np.array([1.21, 0.0, 0.5])
    assert p[2] - 0.23 < fall
    assert _ground(watch, p) == 0.115
    assert p[2] - _ground(watch, p) > fall
    # Wholly over one level (the ends too), the torso is measured from that level: a
    # torso collapsed onto the top still falls.
    assert _ground(watch, np.array([1.6, 0.0, 0.3])) == 0.23
    assert 0.3 - _ground(watch, np.array([1.6, 0.0, 0.3])) < fall
    # Turned 90°, its ends lie along the edge: the level under it.
    assert _ground(watch, np.array([1.21, 0.0, 0.5]), yaw=math.pi / 2) == 0.23


def test_on_a_plane_the_ground_is_the_terrain_under_the_torso():
    watch = _watch(Terrain(kind="slope", slope_angle_deg=5.0))
    for p, yaw in (([0.4, 0.1, 0.6], 0.0), ([1.3, -0.2, 0.7], 0.7)):
        expected = float(watch.height(p[0], p[1]))
        assert math.isclose(_ground(watch, np.array(p), yaw), expected, abs_tol=1e-12)


def test_a_crouched_torso_before_the_edge_is_measured_from_the_ground_under_it():
    # step_transition's take-off stance under full physics: the torso 0.43 m up, 0.25 m
    # before the edge, its front end over the top. Between the levels it would read
    # below the fall height; the ground under it is the lower level.
    watch, fall = _step_and_fall_height()
    p = np.array([0.95, 0.0, 0.43])
    assert p[2] - 0.115 < fall
    assert _ground(watch, p) == 0.0
    assert p[2] - _ground(watch, p) > fall
