"""Eq. (8)'s CoM height bound on a landing (scenario.Mpc.landing_height_min,
step_guess.first_stance_height_min): a CoM falling onto its foothold sinks at least
v_z² / (2 a_max) before Eq. (8)'s largest upward acceleration stops it, so in the stance
after a flight h_min is relaxed to what the measured state can keep, as Eq. (9)'s r_low
is. Under full physics in step_transition the first landing, on the pair straddling the
edge, came 0.444 m above its foothold falling at 1.33 m/s: with h_min = 0.40 m no
program from that state exists, and every MPC period failed from that touchdown on."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp
from helpers import SCENARIOS
from scipy.optimize import linprog

from drake_locomotion.planning.formulation import build_program
from drake_locomotion.planning.height_rows import first_step_height_min
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.reactive.mpc_structures import _QpWriter
from drake_locomotion.reactive.step_guess import LANDING_LEG_MARGIN, first_stance_height_min
from drake_locomotion.scenario import Robot, Terrain, load_scenario
from drake_locomotion.terrain import TerrainModel

STEP = TerrainModel(Terrain(kind="step", step_height=0.23, step_x=1.2, step_edge_margin=0.05))
# step_transition under full physics (main dd22c2d), the first MPC period after the first
# touchdown (t = 2.75 s, step 5, sample 1): the CoM and the measured straddling foothold.
C0 = np.array([1.0946, 0.0187, 0.5594])
V0 = np.array([0.4512, 0.0214, -1.3327])
FIXED = np.array([1.1461, 0.0222, 0.115])
PREVIOUS = np.array([0.8084, -0.0061, 0.0])
TAU = 2.6501


def _bound(c0, v0, fixed, robot, after_flight=True, steps=((7, 6),)):
    return first_stance_height_min(
        c0, v0, fixed, None, robot, list(steps), 0.05, after_flight, STEP, 0.0
    )


def test_the_landing_height_bound_is_what_a_falling_com_can_keep():
    robot = Robot()
    low = _bound(C0, V0, FIXED, robot)
    sink = V0[2] ** 2 / (2.0 * robot.com_acceleration_max)
    np.testing.assert_allclose(low, C0[2] - FIXED[2] - sink - LANDING_LEG_MARGIN)
    assert low < robot.com_height_min
    # Stopped from v_z at a_max, the CoM's least height keeps the bound.
    assert C0[2] - FIXED[2] - sink >= low
    # High and slow: the robot's own h_min; a faster fall sinks lower.
    high = _bound(FIXED + (0.0, 0.0, 0.5), [0.3, 0.0, -0.2], FIXED, robot)
    assert high == robot.com_height_min
    assert _bound(C0, 1.2 * V0, FIXED, robot) < low
    # A stronger robot stops the same fall higher.
    strong = replace(robot, com_acceleration_max=2 * robot.com_acceleration_max)
    assert low < _bound(C0, V0, FIXED, strong) <= robot.com_height_min
    # Not a stance after a flight: no bound of its own.
    assert _bound(C0, V0, FIXED, robot, after_flight=False) is None


@pytest.fixture(scope="module")
def mpcs():
    out = {}
    for on in (False, True):
        flag = "true" if on else "false"
        text = f"{{simulation: {{plant: multibody}}, mpc: {{landing_height_min: {flag}}}}}"
        scenario = load_scenario(SCENARIOS / "step_transition.yaml", scenario_text=text)
        out[on] = Mpc(scenario, plan_long_term(scenario).plan)
    return out


def _landing_spec(mpc):
    state = replace(
        mpc.initial_state(),
        step=5,
        plan_step=5,
        sample_in_step=1,
        foothold=FIXED.copy(),
        foothold_measured=True,
        previous_foothold=PREVIOUS.copy(),
    )
    steps = mpc._horizon_steps(state)
    n = sum(a + b for a, b, *_ in steps)
    dv = np.array([mpc.plan.sample(TAU + (i + 1) * mpc.dt)[1] for i in range(n)])
    return mpc._spec(state, steps, C0, V0, dv, TAU, FIXED)


def test_the_landing_program_exists_only_with_the_relaxed_height(mpcs):
    mpc = mpcs[True]
    robot = mpc.scenario.robot
    spec = _landing_spec(mpc)
    h = spec.first_step_height_min
    assert h is not None and h < robot.com_height_min
    # Off, the program is the paper's: h_min on every stance knot.
    assert _landing_spec(mpcs[False]).first_step_height_min is None
    form = build_program(spec)
    knots = form.x.stance_knots()
    lows = form.bindings["com_bounds_eq8"][1].evaluator().lower_bound()
    landing = np.array([j == knots[0][1] for _k, j in knots])
    np.testing.assert_allclose(lows[landing], h)
    np.testing.assert_allclose(lows[~landing], robot.com_height_min)
    # The program's linear rows (the dynamics, Eq. 8's c̈ box and height rows, the
    # initial state, the fixed foothold, Eq. 10, the friction pyramid) have a solution
    # with the relaxed bound, whose landing sinks below robot.com_height_min no deeper
    # than the bound at c̈_z <= a_max; at the robot's h_min they have none.
    z = _linear_rows_solution(form)
    assert z is not None
    x = form.x
    c = z[: x.c.size].reshape(-1, 3)
    a = z[x.ia(0, 0) : x.ia(0, 0) + x.a.size].reshape(-1, 3)
    heights = np.array([c[k, 2] - FIXED[2] for k, j in knots if j == knots[0][1]])
    assert h - 1e-6 <= heights.min() < robot.com_height_min
    assert a[:, 2].max() <= robot.com_acceleration_max + 1e-6
    assert _linear_rows_solution(build_program(replace(spec, first_step_height_min=None))) is None


def _linear_rows_solution(form):
    """A point that satisfies every linear row, bound and box equality of `form`'s SQP
    structure (an LP), or None when none does."""
    S = form.sqp_solver().structure
    A, lo, hi = S.A_lin, S.lin_lb, S.lin_ub
    xl, xu = S.xl.copy(), S.xu.copy()
    xl[S.box_eq_ids] = xu[S.box_eq_ids] = S.box_eq_vals
    finite_hi, finite_lo = np.isfinite(hi), np.isfinite(lo)
    A_ub = sp.vstack([A[finite_hi], -A[finite_lo]])
    b_ub = np.concatenate([hi[finite_hi], -lo[finite_lo]])
    bounds = list(zip(np.where(np.isfinite(xl), xl, None), np.where(np.isfinite(xu), xu, None)))
    out = linprog(np.zeros(S.n), A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
    return out.x if out.status == 0 else None


def test_the_period_writer_writes_the_landing_height(mpcs):
    mpc = mpcs[True]
    spec = _landing_spec(mpc)
    h = spec.first_step_height_min
    strict = replace(spec, first_step_height_min=None)
    form = build_program(strict)  # the structure built at the robot's h_min
    writer = _QpWriter(form)
    assert writer.write(form, spec)
    S = form.sqp_solver().structure
    np.testing.assert_allclose(S.lin_lb[writer.first_height_rows], h)
    rows = S.linear_rows(form.bindings["com_bounds_eq8"][1])
    others = np.setdiff1d(np.arange(rows.start, rows.stop), writer.first_height_rows)
    np.testing.assert_allclose(S.lin_lb[others], mpc.scenario.robot.com_height_min)
    assert writer.write(form, strict)
    np.testing.assert_allclose(S.lin_lb[writer.first_height_rows], first_step_height_min(strict))
