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
# The MPC's `solver` entry of round 19 (before the elastic carry became its default), for
# the tests of options measured on the elastic SQP without it: merge into `mpc: {...}`.
MPC_SOLVER_WITHOUT_CARRY = (
    "solver: {sqp: {real_time_elastic_carry: 0, real_time_elastic_proximal: 0,"
    " real_time_elastic_predict: 0, real_time_elastic_exit_step: false,"
    " prebuild_elastic: false}}"
)
# step_transition.yaml's round-21 options, off (the file as the tests of the default
# code path measured it before round 21): merge into `mpc: {...}` and `simulation: {...}`.
STEP_TRANSITION_MPC_OFF = "guess_foothold_of_step: false, step_pieces_from_plan: false"
STEP_TRANSITION_SIMULATION_OFF = "landing_low_flight_margin: 0.0, straddle_pitch_time: 0.0"
STEP_TRANSITION_OPTIONS_OFF = (
    f"{{mpc: {{{STEP_TRANSITION_MPC_OFF}}}, simulation: {{{STEP_TRANSITION_SIMULATION_OFF}}}}}"
)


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


STEP_TOP = 0.23  # Fig. 9's step height [m]


class StepTerrainStub:
    """A step terrain stub: the top (STEP_TOP) from x = 1.2 m on, the ground before."""

    kind = "step"

    @staticmethod
    def height(x, y):
        return np.where(np.asarray(x) >= 1.2, STEP_TOP, 0.0)


def takeoff_then_top_steps() -> list:
    """The steps of a stub horizon: a take-off stance at samples 0-2, 2 aerial samples,
    then a stance on the top at samples 4-8 with no flight after."""
    from types import SimpleNamespace

    return [
        SimpleNamespace(index=0, stance_begin=0, stance_end=2, aerial_end=4),
        SimpleNamespace(index=1, stance_begin=4, stance_end=8, aerial_end=8),
    ]


def two_squares():
    """x0² = 1 and x1² = 4 (feasible), a unit quadratic cost: the program and the second
    row's binding (from (1, 1.7) the linearized rows fix Newton's step)."""
    from pydrake.solvers import MathematicalProgram

    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticCost(np.eye(2), np.zeros(2), x, is_convex=True)
    prog.AddQuadraticConstraint(2 * np.eye(1), np.zeros(1), 1.0, 1.0, x[:1])
    second = prog.AddQuadraticConstraint(2 * np.eye(1), np.zeros(1), 4.0, 4.0, x[1:])
    return prog, second


def spy_mpc_sqp_options(monkeypatch) -> list:
    """The list each MPC solve appends its solver's `sqp` options to (a spy on
    `reactive.mpc.solve`, which it still calls)."""
    import drake_locomotion.reactive.mpc as mpc_module  # noqa: PLC0415

    used = []
    original = mpc_module.solve

    def spy(form, solver, **kwargs):
        used.append(solver.sqp)
        return original(form, solver, **kwargs)

    monkeypatch.setattr(mpc_module, "solve", spy)
    return used
