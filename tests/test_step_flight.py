"""The flight of a jump across a step's edge (`QuadrupedController` on a step terrain):
a swing foot held off the riser is flagged, and the flight attitude controller
(opt-in, `flight_attitude_kp`) leaves a flagged foot where it is (moved to turn the
torso, step_transition's free front foot struck the riser with 1.3 kN)."""

from __future__ import annotations

import math
import types

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_locomotion.multibody_world import add_multibody_quadruped, standing_positions
from drake_locomotion.quadruped import FOOT_RADIUS
from drake_locomotion.scenario import load_scenario
from drake_locomotion.systems.quadruped_controller import ControllerGains, QuadrupedController
from drake_locomotion.terrain import TerrainModel

EDGE, TOP = 1.2, 0.23
STEP = "{terrain: {kind: step, step_height: 0.23, step_x: 1.2, step_edge_margin: 0.05}}"


def _controller(gains=None):
    scenario = load_scenario(scenario_text=STEP)
    builder = DiagramBuilder()
    plant, _, _ = add_multibody_quadruped(builder, scenario)
    terrain = TerrainModel(scenario.terrain)
    return QuadrupedController(plant, scenario.robot, terrain, gains=gains), plant


def _swing(controller, p0, p1, leg=1, n=200):
    """Targets of a 0.5 s swing from contact point p0 to p1 (sphere centres) and
    whether the controller flagged the foot held off higher ground."""
    info = types.SimpleNamespace(
        foot=np.tile(np.asarray(p1, dtype=float), (11, 4, 1)), t0=0.0, dt=0.05
    )
    controller._swing_next[leg] = 10  # lands at 0.5 s
    rows = []
    for t in np.linspace(0.0, 0.5, n + 2)[1:-1]:
        controller._edge_held[leg] = False
        p, _ = controller._swing_target(info, 0, leg, t, 0.0, np.asarray(p0, float), np.zeros(3))
        rows.append((*p, controller._edge_held[leg]))
    return np.array(rows)


def test_a_swing_up_the_riser_is_flagged_while_it_is_held_off_it():
    controller, _ = _controller()
    up = _swing(controller, (EDGE - 0.1, -0.15, 0.0), (EDGE + 0.3, -0.15, TOP))
    x, z, held = up[:, 0], up[:, 2], up[:, 3].astype(bool)
    assert held.any() and not held.all()
    # Flagged only while below the top's level and behind the riser.
    assert np.all(x[held] + FOOT_RADIUS < EDGE)
    assert np.all(z[~held & (x + FOOT_RADIUS > EDGE)] - FOOT_RADIUS >= TOP - 0.01)
    # A swing on one level is never flagged.
    flat = _swing(controller, (EDGE + 0.1, 0.15, TOP), (EDGE + 0.4, 0.15, TOP))
    assert not flat[:, 3].any()


def test_the_flight_attitude_leaves_a_foot_held_off_the_riser_alone():
    controller, plant = _controller(ControllerGains(flight_attitude_kp=100.0))
    q = standing_positions(plant, com_xy=(EDGE - 0.2, 0.0))
    plant.SetPositions(controller._context, q)
    controller._swing_next[:] = (3, 6, 6, 3)  # FL and HR land next
    info = types.SimpleNamespace(foot=np.zeros((8, 4, 3)))
    info.foot[3, 0] = (EDGE + 0.25, 0.15, TOP)
    info.foot[3, 3] = (EDGE - 0.35, -0.15, 0.0)
    roll = math.radians(8.0)
    R = np.array(
        [[1.0, 0.0, 0.0], [0.0, math.cos(roll), -math.sin(roll)], [0.0, math.sin(roll), 0.0]]
    )
    R[2, 2] = math.cos(roll)
    nv = plant.num_velocities()
    c = plant.CalcCenterOfMassPositionInWorld(controller._context)
    changes = {}
    for held in (False, True):
        controller._edge_held[:] = False
        controller._edge_held[1] = held
        tau = np.zeros(nv)
        controller._flight_attitude(tau, np.zeros(nv), R, 0.0, c, info)
        changes[held] = {leg: float(np.abs(tau[controller._leg_v[leg]]).max()) for leg in range(4)}
    # Free, the front-right leg turns the torso; held, it is left (nearly) alone and
    # the hind-left leg does the work.
    assert changes[False][1] > 0.1
    assert changes[True][1] < 1e-2 * changes[False][1]
    assert changes[True][2] > changes[False][2]
