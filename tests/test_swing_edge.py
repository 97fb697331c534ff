"""A swing foot up a step's edge is held off the riser until it is above the top
(`control.swing.edge_clearance_progress`, used by the controller's swing arc)."""

from __future__ import annotations

import math

import numpy as np

from drake_locomotion.control.swing import EDGE_TOLERANCE, edge_clearance_progress
from drake_locomotion.quadruped import FOOT_RADIUS
from drake_locomotion.scenario import Terrain
from drake_locomotion.systems.quadruped_controller import ControllerGains
from drake_locomotion.terrain import TerrainModel

EDGE, TOP, SWING_HEIGHT = 1.2, 0.23, 0.08


def _arc(x0, z0, x1, z1, s):
    """The controller's swing arc (QuadrupedController._swing_target) at phase s:
    horizontal progress σ(s) and the sphere bottom's height [m]."""
    sigma = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
    z_top = max(z0, z1) + SWING_HEIGHT
    z_from = z0 if s <= 0.5 else z1
    return sigma, z_from + (z_top - z_from) * math.sin(math.pi * s)


def _held_path(terrain, x0, z0, x1, z1):
    clearance = ControllerGains().swing_edge_clearance
    height = lambda x, y: float(terrain.height(x, y))  # noqa: E731
    rows = []
    for s in np.linspace(0.0, 1.0, 201)[1:-1]:
        sigma, bottom = _arc(x0, z0, x1, z1, s)
        bottom = max(
            bottom, height(x0 + sigma * (x1 - x0), 0.0) + SWING_HEIGHT * math.sin(math.pi * s)
        )
        held = edge_clearance_progress(
            x0,
            0.0,
            x1,
            0.0,
            sigma,
            bottom,
            clearance * math.sin(math.pi * s),
            FOOT_RADIUS + clearance,
            height,
        )
        rows.append((s, sigma, held, x0 + held * (x1 - x0), bottom))
    return np.array(rows)


def test_swing_up_the_edge_stays_off_the_riser():
    # step_transition's flight under full physics: lift-off 8.4 cm before the edge, the
    # next foothold 63 cm ahead on the top. The unheld arc meets the riser below the top.
    terrain = TerrainModel(Terrain(kind="step", step_height=TOP, step_x=EDGE))
    x0, x1 = EDGE - 0.084, EDGE + 0.55
    path = _held_path(terrain, x0, 0.0, x1, TOP)
    s, sigma, held, x, bottom = path.T
    free_x = x0 + sigma * (x1 - x0)
    assert np.any((free_x + FOOT_RADIUS > EDGE) & (bottom < TOP)), "the case holds nothing"
    # The held sphere: never within its radius of the riser while below the top.
    near = x + FOOT_RADIUS > EDGE
    assert np.all(bottom[near] >= TOP - EDGE_TOLERANCE), bottom[near].min()
    assert np.all(held <= sigma + 1e-12)
    # Once above the top it follows the arc again, and it reaches the foothold.
    assert held[-1] == sigma[-1]
    assert np.all(np.diff(held[s > 0.5]) >= -1e-12)


def test_swing_off_a_step_and_on_a_slope_are_not_held():
    # Down the edge the arc starts on the top; on a 5° slope the ground's own rise
    # within the window stays within the tolerance: neither swing is moved.
    step = TerrainModel(Terrain(kind="step", step_height=TOP, step_x=EDGE))
    down = _held_path(step, EDGE + 0.3, TOP, EDGE - 0.2, 0.0)
    np.testing.assert_array_equal(down[:, 2], down[:, 1])
    slope = TerrainModel(Terrain(kind="slope", slope_angle_deg=5.0))
    up = _held_path(slope, 0.0, 0.0, 0.4, 0.4 * math.tan(math.radians(5.0)))
    np.testing.assert_array_equal(up[:, 2], up[:, 1])


def _controller_target(measured: bool, foot_z: float, s: float) -> np.ndarray:
    """`SwingTargets._swing_target` of front-right (leg 1) on step_walk's edge, lifted
    off 5 cm before the riser toward a foothold on the top, at swing phase s, with its
    measured sphere centre at height `foot_z` [m] (the arc's lag under full physics)."""
    import types

    from drake_locomotion.systems.controller_swing import SwingTargets

    terrain = TerrainModel(Terrain(kind="step", step_height=TOP, step_x=EDGE))
    x0, x1 = EDGE - 0.05, EDGE + 0.5
    feet = np.zeros((4, 3))
    feet[1] = (x0, 0.0, foot_z)
    stub = types.SimpleNamespace(
        _foot_radius=FOOT_RADIUS,
        _swing_next=np.array([-1, 0, -1, -1]),
        _pillars=[],
        _flat=False,
        _height_at=lambda x, y: float(terrain.height(x, y)),
        _swing_apex=lambda info, k, kn: SWING_HEIGHT,
        _gains=ControllerGains(swing_edge_measured=measured),
        _edge_held=np.zeros(4, dtype=bool),
        _reaching=np.zeros(4, dtype=bool),
        _p_feet=feet,
    )
    foot = np.zeros((1, 4, 3))
    foot[0, 1] = (x1, 0.0, TOP)
    info = types.SimpleNamespace(foot=foot, t0=0.5, dt=0.05, final_foot=foot[0], t_end=0.5)
    target, _ = SwingTargets._swing_target(
        stub, info, 0, 1, s * 0.5, 0.0, np.array([x0, 0.0, 0.0]), np.zeros(2)
    )
    return target


def test_the_measured_foot_holds_the_swing_off_the_riser():
    # At phase 0.27 the arc's bottom is above the top by the hold's clearance, but the
    # foot under full physics lags 9 cm below its arc (step_walk's front-right swing,
    # round 19): on its arc alone the target moves past the riser while the sphere is
    # below the top; on the measured sphere it stays held off the riser.
    s = 0.27
    arc = _controller_target(False, 0.1, s)
    z_arc = arc[2] - FOOT_RADIUS
    assert z_arc > TOP + 0.04 * math.sin(math.pi * s) - EDGE_TOLERANCE, "the arc is not released"
    assert arc[0] + FOOT_RADIUS > EDGE
    held = _controller_target(True, 0.1, s)
    assert held[0] + FOOT_RADIUS < EDGE and held[0] < arc[0], held[0]
    assert held[2] == arc[2]  # the height is the arc's either way
    # Once the measured sphere is above the top too, the target is the arc's.
    np.testing.assert_array_equal(_controller_target(True, arc[2], s), arc)
