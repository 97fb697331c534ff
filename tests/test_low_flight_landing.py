"""A flight lower than its horizon's lands as soon as the landing pair's legs reach the
ground (`simulation.landing_low_flight_margin`, the gain
`ControllerGains.landing_low_flight_margin`): step_transition's second flight under full
physics took off early and slow, and its landing pair, following its swing arcs to the
planned touchdown, met the ground with the CoM 9 cm lower and 0.6 m/s faster than where
its legs first reached it (docs/notes/full_physics.md, round 20)."""

from __future__ import annotations

import types

import numpy as np
import pytest

from drake_locomotion.quadruped import FOOT_RADIUS
from drake_locomotion.scenario import Terrain
from drake_locomotion.systems.controller_flight import FlightPhases
from drake_locomotion.systems.quadruped_controller import ControllerGains
from drake_locomotion.terrain import TerrainModel

EDGE, TOP, LEG = 1.2, 0.23, 0.58
# The second landing of step_transition at offset 0, 3.30 s: the landing pair is
# front-right (leg 1, on the top) and hind-left (leg 2, below the edge); legs 0 and 3
# swing on through it. Hips and the swing arcs' targets (sphere centres) [m].
HIPS = {0: (1.60, 0.10, 0.70), 1: (1.62, -0.08, 0.66), 2: (1.01, 0.22, 0.60), 3: (1.02, -0.1, 0.56)}
ARCS = {0: (1.47, 0.2, 0.36), 1: (1.65, -0.08, 0.30), 2: (1.06, 0.22, 0.07), 3: (0.86, -0.1, 0.29)}


def _posture(margin: float, c_z: float, v_z: float, horizon_z: float = 0.76) -> dict:
    """The touchdown posture's targets of the four flying feet at 3.30 s, the planned
    touchdown of legs 1, 2 at 3.40 s and of legs 0, 3 at 4.10 s, the CoM (point mass)
    at height `c_z` falling at `v_z` and the horizon's at `horizon_z`."""
    terrain = TerrainModel(Terrain(kind="step", step_height=TOP, step_x=EDGE))

    class Pose:
        def __init__(self, p):
            self._p = np.array(p)

        def translation(self):
            return self._p

    stub = types.SimpleNamespace(
        _gains=ControllerGains(landing_low_flight_margin=margin),
        _leg_length=LEG,
        _foot_radius=FOOT_RADIUS,
        _terrain_height=lambda x, y: float(terrain.height(x, y)),
        _plant=types.SimpleNamespace(EvalBodyPoseInWorld=lambda ctx, body: Pose(HIPS[body])),
        _context=None,
        _hip_bodies=[0, 1, 2, 3],
        _swing_next=np.array([28, 14, 14, 28]),
        _schedule_lists=types.SimpleNamespace(any_stance=np.zeros(40, dtype=bool)),
    )
    stub._landing_pair = lambda flying: FlightPhases._landing_pair(stub, flying)
    stub._low_flight_reach = lambda *a: FlightPhases._low_flight_reach(stub, *a)
    n = 40
    info = types.SimpleNamespace(
        t0=2.70,
        dt=0.05,
        n=n,
        sample=lambda k, t: (np.array([1.3, 0.05, horizon_z]), None, None),
    )
    targets = {leg: (np.array(p), np.zeros(3)) for leg, p in ARCS.items()}
    c_dot = np.array([0.43, 0.05, v_z])
    FlightPhases._touchdown_posture(
        stub, targets, [0, 1, 2, 3], c_dot, 3.30, info, None, np.array([1.27, 0.06, c_z])
    )
    return {leg: p for leg, (p, _) in targets.items()}


def test_a_low_falling_flight_lowers_the_pair_to_its_reach():
    low = _posture(0.03, c_z=0.652, v_z=-1.15)
    arcs = _posture(0.0, c_z=0.652, v_z=-1.15)
    # Off: the arcs (above the common gap here), whatever the flight.
    for leg in range(4):
        np.testing.assert_allclose(arcs[leg], ARCS[leg])
    reach = ControllerGains().landing_reach * LEG
    # The hind-left foot (below the edge) at the lowest point of its reach sphere over
    # its target, lower than its arc; the front-right (on the top) as far above the top:
    # the pair touches together, as soon as the hind leg reaches the ground.
    hl, fr = low[2], low[1]
    assert np.linalg.norm(hl - np.array(HIPS[2])) == pytest.approx(reach)
    assert hl[2] < ARCS[2][2] - 0.015 and fr[2] < ARCS[1][2] - 0.015
    gap_hl = hl[2] - FOOT_RADIUS
    gap_fr = fr[2] - FOOT_RADIUS - TOP
    assert gap_fr == pytest.approx(gap_hl)
    assert gap_hl >= 0.0
    # The feet on the landing's footholds' verticals, and the swing-through pair as before.
    np.testing.assert_allclose(hl[:2], ARCS[2][:2])
    np.testing.assert_allclose(fr[:2], ARCS[1][:2])
    for leg in (0, 3):
        np.testing.assert_allclose(low[leg], arcs[leg])


@pytest.mark.parametrize(
    "c_z, v_z", [(0.74, -1.15), (0.652, 0.2)], ids=["as the horizon", "still rising"]
)
def test_a_flight_on_its_horizon_or_rising_keeps_its_arcs(c_z, v_z):
    for leg, p in _posture(0.03, c_z=c_z, v_z=v_z).items():
        np.testing.assert_allclose(p, ARCS[leg])
