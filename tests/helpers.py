"""Paths and small helpers the tests share (imported as `helpers`; fixtures live in
conftest.py)."""

from __future__ import annotations

import copy
import functools
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
WALK_FLAT = SCENARIOS / "walk_flat.yaml"
WALK_LONG = SCENARIOS / "walk_long.yaml"


@functools.cache
def jump_slope_first_flight(**gains) -> dict:
    """jump_slope's first flight under full physics (the run's first 0.8 s) with
    `ControllerGains(**gains)`: its row of `landing_pitch_probe.flight_rows` (take-off
    and touchdown attitude and angular momentum). Cached, so the tests that compare
    gains run the settings they share once."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from jump_diagnosis import diagnosis_case, diagnosis_parser, record
    from landing_pitch_probe import flight_rows

    from drake_locomotion.systems.controller_gains import ControllerGains
    from drake_locomotion.terrain import TerrainModel

    args = diagnosis_parser("", 0.8).parse_args(["--scenario", "jump_slope"])
    scenario, plan = diagnosis_case(args)
    log = record(scenario, plan, 0.8, False, ControllerGains(**gains))
    return flight_rows(plan, log, TerrainModel(scenario.terrain))[0]


def copy_plan(plan):
    """A deep copy of a Plan (arrays included), safe to perturb."""
    return copy.deepcopy(plan)


def _contact_forces(plant, context, bodies: dict) -> np.ndarray:
    """Sum of the point contact forces the plant applies on each group of bodies,
    {body index: row}, world frame [N]."""
    results = plant.get_contact_results_output_port().Eval(context)
    out = np.zeros((max(bodies.values(), default=0) + 1, 3))
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        f = info.contact_force()  # on body B, in W
        if info.bodyB_index() in bodies:
            out[bodies[info.bodyB_index()]] += f
        if info.bodyA_index() in bodies:
            out[bodies[info.bodyA_index()]] -= f
    return out


def foot_contact_forces(plant, context, model) -> np.ndarray:
    """Contact force the plant applies on each foot, (4, 3) in LEG_NAMES order, world
    frame [N]."""
    from drake_locomotion.quadruped import LEG_NAMES

    feet = {plant.GetBodyByName(f"{leg}_foot", model).index(): i for i, leg in enumerate(LEG_NAMES)}
    return _contact_forces(plant, context, feet)


def contact_force_on_robot(plant, context, model) -> np.ndarray:
    """Sum of the contact forces the plant applies on the robot's bodies, world frame
    [N]."""
    return _contact_forces(plant, context, dict.fromkeys(plant.GetBodyIndices(model), 0))[0]


def walk_flat_lateral_drift_period(scenario_text: str, lateral_speed: float):
    """walk_flat's MPC (the scenario with `scenario_text` merged) in step 3, sample 2,
    on the plan but with `lateral_speed` [m/s] added to the measured CoM velocity:
    (scenario, mpc, solution) of that one period."""
    from dataclasses import replace

    from drake_locomotion.planning.long_term import plan_long_term
    from drake_locomotion.reactive.mpc import Mpc
    from drake_locomotion.scenario import load_scenario

    scenario = load_scenario(WALK_FLAT, scenario_text=scenario_text)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    step, sample = 3, 2
    tau = float(plan.times[np.flatnonzero(plan.step_of_sample == step)[0]]) + sample * mpc.dt
    state = replace(
        mpc.initial_state(),
        step=step,
        plan_step=step,
        sample_in_step=sample,
        foothold=plan.footholds[step].copy(),
        previous_foothold=plan.footholds[step - 1].copy(),
    )
    c0, v0, _ = plan.sample(tau)
    desired = np.tile(v0, (mpc.horizon_samples, 1))
    _, solution = mpc.solve(state, c0, v0 + [0.0, lateral_speed, 0.0], desired, tau, t=tau)
    return scenario, mpc, solution
