"""The MPC's tube round a post (obstacle_avoidance.torso_tube_rate, torso_tube_max;
torso.tube_margins): the body envelope's rows of a later knot keep the box farther from
a vertical cylinder, from nothing at the horizon's first knot up to the cap, and
planning/check.py measures the same rows."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import SCENARIOS, copy_plan

from drake_locomotion.planning.check import torso_clearances
from drake_locomotion.planning.formulation import build_program
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.obstacle_rows import knot_headings
from drake_locomotion.planning.problem import mpc_torso, scenario_torso
from drake_locomotion.scenario import Obstacle, ScenarioError, load_scenario
from drake_locomotion.torso import (
    box_clearance,
    sample_offsets,
    torso_radius,
    tube_margins,
)

POST = SCENARIOS / "obstacle_target.yaml"
TUBE = (
    "{simulation: {plant: multibody},"
    " obstacle_avoidance: {torso_tube_rate: 0.1, torso_tube_max: 0.03}}"
)


def test_the_tube_grows_from_the_first_knot_to_its_cap_round_a_post_only():
    box = dataclasses.replace(scenario_torso(load_scenario(POST, scenario_text=TUBE)))
    box = dataclasses.replace(box, tube_rate=0.1, tube_max=0.03)
    post = Obstacle(kind="vertical", center=[0.0, 0.0], radius=0.1, security_radius=0.05)
    bar = Obstacle(kind="horizontal", center=[0.0, 0.7], radius=0.1, security_radius=0.05)
    t = 0.05 * np.arange(1, 12)
    e = tube_margins(box, post, t)
    assert e[0] == 0.0
    # At most the rate per period (what a drift below it keeps feasible), never over the cap.
    assert np.all(np.diff(e) <= 0.1 * 0.05 + 1e-12) and np.all(np.diff(e) >= 0.0)
    assert e.max() == pytest.approx(0.03) and e[1] == pytest.approx(0.005)
    assert not np.any(tube_margins(box, bar, t))
    assert not np.any(tube_margins(dataclasses.replace(box, tube_max=0.0), post, t))


def test_the_mpc_envelope_rows_hold_the_tube_and_the_plan_does_not():
    """Only the MPC's box has the tube; its rows at a knot hold exactly the points that
    are R' of the grown radius from the axis; check_plan reports the same knots short."""
    scenario = load_scenario(POST, scenario_text=TUBE)
    assert scenario_torso(scenario).tube_max == 0.0
    box = mpc_torso(scenario)
    assert (box.tube_rate, box.tube_max) == (0.1, 0.03)
    result = plan_long_term(scenario)
    spec = dataclasses.replace(result.spec, torso=box)
    form = build_program(spec)
    ob = spec.obstacles[0]
    rows = form.bindings["torso_obstacles_eq16"]
    N = form.x.num_samples
    offsets, R_rows = sample_offsets(box, ob, float(knot_headings(spec)[0]))
    assert len(rows) == N * len(offsets)
    e = tube_margins(box, ob, spec.schedule.times[1 : N + 1])
    R0 = torso_radius(box, ob)
    P = np.asarray(ob.center, dtype=float)
    for k in (1, N // 2, N):
        binding = rows[(k - 1) * len(offsets)]
        d = sample_offsets(box, ob, float(knot_headings(spec)[k - 1]))[0][0]
        R_k = np.sqrt(R_rows**2 + (R0 + e[k - 1]) ** 2 - R0**2)
        direction = np.array([np.cos(0.3), np.sin(0.3)])
        for scale, holds in ((1.0 + 1e-6, True), (1.0 - 1e-3, False)):
            z = P - d + scale * R_k * direction
            value = binding.evaluator().Eval(z)[0]
            assert (value >= binding.evaluator().lower_bound()[0]) == holds
    # A plan whose box is clear of R0 by half the cap at every knot: short only where
    # the tube is wider than that.
    plan = copy_plan(result.plan)
    headings = knot_headings(spec)
    clear = box_clearance(box, ob, plan.com_position[1:], headings)
    near = int(np.argmin(clear))
    short = torso_clearances(plan, spec)[0]
    plain = torso_clearances(plan, dataclasses.replace(spec, torso=scenario_torso(scenario)))[0]
    assert np.allclose(plain - short, e)
    assert short[near] == pytest.approx(clear[near] - e[near])


def test_a_negative_tube_is_refused():
    for field in ("torso_tube_rate", "torso_tube_max"):
        with pytest.raises(ScenarioError, match=f"obstacle_avoidance.{field}"):
            load_scenario(POST, scenario_text=f"{{obstacle_avoidance: {{{field}: -0.1}}}}")
