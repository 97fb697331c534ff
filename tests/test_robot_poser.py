"""The robot view of a point-mass run: feet from the MPC's stepping clock, the quadruped
in the reactive Diagram's Meshcat recording."""

from __future__ import annotations

import numpy as np
from helpers import WALK_FLAT
from pydrake.systems.analysis import Simulator

from drake_locomotion.diagrams.point_mass import build_point_mass_diagram
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.quadruped import FRONT_LEFT, FRONT_RIGHT, HIND_LEFT, HIND_RIGHT
from drake_locomotion.reactive.mpc import StepClock
from drake_locomotion.scenario import Robot, Terrain, load_scenario
from drake_locomotion.systems.robot_poser import feet_of_clock
from drake_locomotion.terrain import TerrainModel


def _clock(**kw):
    base = dict(
        step=3,
        sample_in_step=0,
        stance_samples=10,
        aerial_samples=0,
        support="diagonal",
        parity=1,
        heading=0.0,
        previous_foothold=np.array([0.5, 0.0, 0.0]),
        next_foothold=np.array([1.0, 0.0, 0.0]),
        previous_support="diagonal",
        next_support="diagonal",
    )
    base.update(kw)
    return StepClock(**base)


def test_stance_pair_on_the_foothold_and_swing_pair_between():
    robot, terrain = Robot(), TerrainModel(Terrain())
    L, W = robot.hip_half_length, robot.hip_half_width
    here = np.array([0.75, 0.0, 0.0])
    dt = 0.05
    start = feet_of_clock(_clock(), here, 0.0, dt, robot, 0.08, terrain)
    middle = feet_of_clock(_clock(), here, 0.25, dt, robot, 0.08, terrain)
    # Parity 1 stands on front-left and hind-right at p ± (L, W).
    for feet in (start, middle):
        np.testing.assert_allclose(feet[FRONT_LEFT], here + [L, W, 0.0], atol=1e-12)
        np.testing.assert_allclose(feet[HIND_RIGHT], here - [L, W, 0.0], atol=1e-12)
    # The other pair lifts off where it stood on the previous foothold ...
    np.testing.assert_allclose(start[FRONT_RIGHT], [0.5 + L, -W, 0.0], atol=1e-12)
    np.testing.assert_allclose(start[HIND_LEFT], [0.5 - L, W, 0.0], atol=1e-12)
    # ... and is half-way and lifted by the swing height at mid-step.
    np.testing.assert_allclose(middle[FRONT_RIGHT], [0.75 + L, -W, 0.08], atol=1e-12)
    end = feet_of_clock(_clock(), here, 0.5, dt, robot, 0.08, terrain)
    np.testing.assert_allclose(end[HIND_LEFT], [1.0 - L, W, 0.0], atol=1e-12)


def test_the_reactive_recording_animates_the_quadruped(meshcat):
    scenario = load_scenario(WALK_FLAT, scenario_text="{simulation: {time_limit: 0.5}}")
    plan = plan_long_term(scenario).plan
    built = build_point_mass_diagram(scenario, plan, TerrainModel(scenario.terrain), meshcat)
    assert built.recorder is not None
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.2)
    assert meshcat.HasPath("/drake/robot_model/quadruped/torso")
    assert meshcat.HasPath("/drake/mpc_horizon/com_path")
