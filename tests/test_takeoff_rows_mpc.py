"""The take-off rows in the MPC's horizon (`planner.takeoff_rows.in_mpc`,
`takeoff_rows.measured_takeoff_rows`): a take-off stance in progress whose legs will be
past the reach ρ at the take-off gets ρ relaxed to where they will be, so its take-off
knot has a point within the row; one within reach keeps ρ. The legs are measured here
from the robot's geometry (hips on the torso pitched as the rows assume, the feet on
their levels), not with the module's offsets."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from helpers import STEP_TOP, StepTerrainStub, takeoff_then_top_steps

from drake_locomotion.planning import takeoff_rows
from drake_locomotion.scenario import Robot, TakeoffRows

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
L = Robot().hip_half_length
# A pair straddling an edge at x 1.2 m: front foot on the 0.23 m top at x 1.2 + L, hind
# foot on the ground at 1.2 - L (their half support line (L, 0.1, 0): feet under hips).
HALF = np.array([L, 0.1, 0.0])
TOP = STEP_TOP


def _horizon(c0, v0, rows=None):
    """A stub of an MPC horizon whose first step is a straddling take-off stance in
    progress (samples 0-2, then 2 aerial), then a stance on the top."""

    steps = takeoff_then_top_steps()
    return SimpleNamespace(
        takeoff_rows=None,
        terrain=StepTerrainStub(),
        schedule=SimpleNamespace(steps=steps),
        guess_footholds=np.array([[1.2, 0.0, 0.5 * TOP], [1.55, 0.0, TOP]]),
        support_lines=np.array([2 * HALF, 2 * HALF]),
        headings=np.zeros(2),
        robot=Robot(),
        initial_position=np.asarray(c0, dtype=float),
        initial_velocity=np.asarray(v0, dtype=float),
    )


def _hind_leg(c, rows: TakeoffRows) -> float:
    """Hind hip to hind foot at CoM c with the torso pitched nose-up by the rows' θ."""
    theta = np.radians(rows.torso_pitch_deg)
    hip = np.asarray(c) - (L * np.cos(theta), HALF[1], L * np.sin(theta))
    foot = np.array([1.2, 0.0, 0.0]) - HALF
    return float(np.linalg.norm(hip - foot))


def test_a_take_off_past_the_reach_gets_the_reach_it_will_have():
    rows = TakeoffRows()
    c0, v0, left, vz = (1.25, 0.0, 0.58), (0.6, 0.0, 0.4), 0.1, 1.5
    spec = _horizon(c0, v0)
    out = takeoff_rows.measured_takeoff_rows(spec, rows, left, vz)
    # Where the CoM will be at the take-off when it reaches the plan's v_z in time.
    c_to = np.array(c0) + (v0[0] * left, 0.0, 0.5 * (v0[2] + vz) * left)
    assert _hind_leg(c_to, rows) > rows.reach  # the case: past ρ at the take-off
    assert out.reach >= _hind_leg(c_to, rows)
    assert out.reach <= _hind_leg(c_to, rows) + 0.02
    assert spec.takeoff_rows is rows  # the stub spec carries the rows it was given


def test_a_take_off_within_the_reach_keeps_it():
    rows = TakeoffRows()
    spec = _horizon((1.2, 0.0, 0.47), (0.0, 0.0, 0.0))
    c_to = np.array([1.2, 0.0, 0.47])
    assert _hind_leg(c_to, rows) < rows.reach - 0.01
    assert takeoff_rows.measured_takeoff_rows(spec, rows, 0.1, 0.0).reach == rows.reach


def test_a_horizon_that_starts_in_flight_keeps_the_reach():
    rows = TakeoffRows()
    spec = _horizon((1.25, 0.0, 0.70), (0.6, 0.0, 1.0))
    spec.schedule.steps[0] = SimpleNamespace(index=0, stance_begin=0, stance_end=0, aerial_end=2)
    assert takeoff_rows.measured_takeoff_rows(spec, rows, 0.0, 1.5).reach == rows.reach


@pytest.mark.slow
def test_the_relaxed_reach_is_written_into_the_built_program():
    """step_transition with the rows in the MPC: a horizon's relaxed ρ is a number the
    QP writer scatters into the program built with the plan's ρ (no structure per ρ),
    and the rows' bounds are then those of the program built with the relaxed ρ."""
    from dataclasses import replace

    from drake_locomotion.planning.formulation import build_program
    from drake_locomotion.planning.long_term import plan_long_term
    from drake_locomotion.reactive.mpc import Mpc
    from drake_locomotion.scenario import load_scenario

    scenario = load_scenario(
        SCENARIOS / "step_transition.yaml",
        scenario_text="{planner: {takeoff_rows: {in_mpc: true}}}",
    )
    mpc = Mpc(scenario, plan_long_term(scenario).plan)
    forms = [f for f in mpc._cache.values() if f.bindings.get("takeoff_reach_eq9")]
    assert forms
    form = forms[0]
    writer, S = form._qp_writer, form.sqp_solver().structure
    relaxed = replace(
        form.spec,
        takeoff_rows=replace(form.spec.takeoff_rows, reach=form.spec.takeoff_rows.reach + 0.05),
    )
    assert writer.write(form, relaxed)
    fresh = build_program(relaxed).bindings["takeoff_reach_eq9"]
    expected = [float(r.evaluator().upper_bound()[0]) for r in fresh]
    np.testing.assert_allclose(S.quad.ub[writer.takeoff_rows], expected, rtol=0, atol=1e-12)
    assert not np.allclose(
        expected,
        [float(r.evaluator().upper_bound()[0]) for r in form.bindings["takeoff_reach_eq9"]],
    )
