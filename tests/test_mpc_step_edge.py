"""The MPC on a step terrain from where the robot measurably stands (reactive/step_guess.py,
constraints.add_terrain_eq15 and add_leg_length_eq9): the foothold the feet stand on is
not held to the pieces and margin of a guess, the guessed footholds are moved so that the
pieces they assign can be reached within Eq. (10)'s step box, and a landing lower than
the plan's relaxes Eq. (9)'s r_low on the step it lands on to what its state can keep
(from the flight's samples on), and a take-off stance's last samples relax r_upp to
what the measured push-off reaches. Under full physics each of these made every MPC
solve of step_transition fail."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import SCENARIOS

from drake_locomotion.planning.formulation import build_program
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.solve import solve
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.reactive.step_guess import (
    LANDING_LEG_MARGIN,
    TAKEOFF_LEG_EXTRA,
    landing_leg_length_min,
    plan_pieces_guess,
    plan_takeoff_vz,
    reachable_step_guess,
    takeoff_leg_length_max,
)
from drake_locomotion.scenario import Robot, Terrain, load_scenario

STEP = Terrain(kind="step", step_height=0.23, step_x=1.2, step_edge_margin=0.05)


def _feet_x(footholds, halves):
    return np.concatenate([footholds[:, 0] + halves[:, 0], footholds[:, 0] - halves[:, 0]])


def _in_box(robot, footholds, first):
    d = np.diff(np.vstack([first[None, :2], footholds[:, :2]]), axis=0)
    return np.all(
        (d[:, 0] >= robot.step_forward_min - 1e-9)
        & (d[:, 0] <= robot.step_forward_max + 1e-9)
        & (d[:, 1] >= robot.step_lateral_min - 1e-9)
        & (d[:, 1] <= robot.step_lateral_max + 1e-9)
    )


def test_a_foot_inside_the_edge_band_moves_to_the_side_the_step_box_reaches():
    robot = Robot()
    # step_transition under full physics at t = 2.25 s: the take-off stance's foothold
    # stands 4.3 cm short of the plan's; the plan's next two footholds, 0.35 m apart,
    # put the third pair's hind foot 6 mm onto the step's top.
    fixed = np.array([0.807, 0.001, 0.0])
    guess = np.array([fixed, [1.156, -0.099, 0.0], [1.506, 0.001, 0.23]])
    halves = np.array([[0.3, -0.15, 0.0], [0.3, 0.15, 0.0], [0.3, -0.15, 0.0]])
    out = reachable_step_guess(guess, halves, None, np.zeros(3), robot, STEP, True)
    np.testing.assert_array_equal(out[0], fixed)
    feet = _feet_x(out, halves)
    assert np.all(np.abs(feet - STEP.step_x) >= STEP.step_edge_margin)
    assert _in_box(robot, out[1:], out[0])
    # On the top the hind foot would need the foothold at 1.55 m, 0.39 m ahead: it
    # stays on the low side, and the pair straddles the edge once more.
    assert out[2, 0] - halves[2, 0] < STEP.step_x
    # A guess already reachable, with no foot in the band, is left where it is.
    np.testing.assert_array_equal(out[1], guess[1])


def test_a_guess_beyond_the_step_box_is_moved_into_it():
    robot = Robot()
    guess = np.array([[0.0, 0.0, 0.0], [0.45, 0.2, 0.0]])
    halves = np.array([[0.3, 0.15, 0.0], [0.3, -0.15, 0.0]])
    out = reachable_step_guess(guess, halves, None, np.zeros(2), robot, STEP, True)
    np.testing.assert_allclose(out[1, :2], [robot.step_forward_max, robot.step_lateral_max])


def test_a_guess_takes_the_plans_terrain_pieces_where_the_step_box_reaches_them():
    robot = Robot()
    # step_transition under full physics, the stance after the second landing: the pair
    # stands straddling the edge at 1.334 m, the warm start guesses the next landing
    # straddling at 1.45 m (hind foot below the edge) where the plan's pair stands on the
    # top (1.782 m); and one more step the plan puts on the top out of the box's reach.
    fixed = np.array([1.334, 0.0, 0.115])
    guess = np.array([fixed, [1.45, 0.0, 0.115], [1.60, 0.0, 0.23], [1.2, 0.0, 0.115]])
    planned = np.array([[1.2, 0.0, 0.115], [1.782, 0.0, 0.23], [1.6, 0.0, 0.23], [1.99, 0, 0.23]])
    halves = np.tile([0.3, 0.0, 0.0], (4, 1))
    out = plan_pieces_guess(guess, planned, halves, None, np.zeros(4), robot, STEP, True)
    np.testing.assert_array_equal(out[0], fixed)  # the feet stand there
    # Both feet of the landing on the top, margin off the edge: the least move of x.
    feet = _feet_x(out[1:2], halves[1:2])
    assert np.all(feet >= STEP.step_x + STEP.step_edge_margin)
    assert out[1, 0] - guess[1, 0] < 0.12
    assert _in_box(robot, out[1:2], out[0])
    # A guess already on the plan's pieces is left where it is.
    np.testing.assert_array_equal(out[2], guess[2])
    # A straddling guess behind the one before it, the plan's on the top: moved onto
    # the top, in the box of the step before (0.049 m back from 1.60 m).
    assert out[3, 0] - halves[3, 0] >= STEP.step_x + STEP.step_edge_margin
    assert _in_box(robot, out[3:], out[2])
    # Where the top is beyond the step box (0.15 m here: 1.484 m from 1.334), the
    # guess keeps its own pieces.
    far = np.array([fixed, [1.45, 0.0, 0.115]])
    far_plan = np.array([[1.2, 0.0, 0.115], [1.782, 0.0, 0.23]])
    short = replace(robot, step_forward_max=0.15)
    kept = plan_pieces_guess(far, far_plan, halves[:2], None, np.zeros(2), short, STEP, True)
    np.testing.assert_array_equal(kept, far)


def test_the_landing_leg_bound_is_what_a_falling_com_can_keep():
    robot = Robot()
    p = np.array([1.038, 0.076, 0.115])
    assert landing_leg_length_min([1.0, 0.0, 0.6], [0.0, 0.0, -1.0], None, robot) is None
    # High and slow: the robot's own r_low.
    high = landing_leg_length_min(p + (0.0, 0.0, 0.52), [0.3, 0.0, -0.2], p, robot)
    assert high == robot.leg_length_min
    # step_transition's straddling landing: 0.44 m above the foothold, falling 1.09 m/s.
    c0, v0 = np.array([1.012, 0.053, 0.554]), np.array([0.286, 0.056, -1.089])
    low = landing_leg_length_min(c0, v0, p, robot)
    sink = v0[2] ** 2 / (2.0 * robot.com_acceleration_max)
    expected = np.linalg.norm(c0 - p) - sink - LANDING_LEG_MARGIN
    np.testing.assert_allclose(low, expected)
    assert low < robot.leg_length_min


@pytest.fixture(scope="module")
def step_mpc():
    scenario = load_scenario(
        SCENARIOS / "step_transition.yaml", scenario_text="{simulation: {plant: multibody}}"
    )
    return Mpc(scenario, plan_long_term(scenario).plan)


def _standing(mpc, step: int, sample: int, foothold, previous=None):
    """The MPC's state in `sample` of `step` (plan and run alike), standing on the
    measured `foothold` (the step before on `previous`, if given)."""
    extra = {} if previous is None else {"previous_foothold": np.array(previous, dtype=float)}
    return replace(
        mpc.initial_state(),
        step=step,
        plan_step=step,
        sample_in_step=sample,
        foothold=np.array(foothold, dtype=float),
        foothold_measured=True,
        **extra,
    )


def test_a_measured_straddling_landing_gets_no_piece_and_a_lower_leg_bound(step_mpc):
    mpc = step_mpc
    # The landing on the pair straddling the edge (step 5), 11 cm short of the plan's
    # foothold and 4 cm low: the feet's midpoint at half the step's height.
    fixed = np.array([1.038, 0.076, 0.115])
    state = _standing(mpc, 5, 1, fixed)
    c0, v0 = np.array([1.012, 0.053, 0.554]), np.array([0.286, 0.056, -1.089])
    steps = mpc._horizon_steps(state)
    n = sum(a + b for a, b, *_ in steps)
    tau = 2.72
    dv = np.array([mpc.plan.sample(tau + (i + 1) * mpc.dt)[1] for i in range(n)])
    spec = mpc._spec(state, steps, c0, v0, dv, tau, fixed)
    form = build_program(spec)
    # Eq. (15) has a row per later step only (the first is fixed where the feet stand).
    assert len(form.bindings["terrain_eq15"]) == 2 * (len(steps) - 1)
    r_first = spec.first_step_leg_length_min
    assert r_first < mpc.scenario.robot.leg_length_min
    knots = form.x.stance_knots()
    lows = np.array([b.evaluator().lower_bound()[0] for b in form.bindings["leg_length_eq9"]])
    first = np.array([j == 0 for _k, j in knots])
    np.testing.assert_allclose(lows[first], r_first**2)
    np.testing.assert_allclose(lows[~first], mpc.scenario.robot.leg_length_min**2)
    # The measured state keeps the relaxed bound at the first knot.
    assert np.linalg.norm(c0 - fixed) >= r_first
    # Every guessed foothold reachable from the one before, no foot in the edge band.
    guess = np.asarray(spec.guess_footholds)
    halves = 0.5 * spec.support_lines
    assert _in_box(mpc.scenario.robot, guess[1:], guess[0])
    assert np.all(np.abs(_feet_x(guess, halves) - 1.2) >= 0.05 - 1e-9)


def _converged(mpc):
    sqp = replace(mpc.solver.sqp, real_time=False, hessian="augmented", max_iterations=60)
    return replace(mpc.solver, sqp=sqp)


def test_the_takeoff_leg_bound_is_what_the_measured_push_off_reaches(step_mpc):
    mpc = step_mpc
    robot = mpc.scenario.robot
    # step_transition under full physics at t = 2.35 s: the take-off stance's last
    # sample, rising at 1.23 m/s against the plan's 1.62 at take-off.
    fixed = np.array([0.812, -0.003, 0.0])
    state = _standing(mpc, 4, 7, fixed, previous=[0.603, -0.001, 0.0])
    c0, v0 = np.array([0.855, 0.0, 0.529]), np.array([0.39, 0.076, 1.233])
    steps = mpc._horizon_steps(state)
    assert steps[0][:2] == (1, 6)
    vz = plan_takeoff_vz(mpc.plan, 4)
    np.testing.assert_allclose(vz, 1.62, atol=0.01)
    r = takeoff_leg_length_max(c0, v0, fixed, robot, steps, mpc.dt, vz)
    tau = mpc.dt
    reach = np.linalg.norm(c0 + (v0[0] * tau, v0[1] * tau, 0.5 * (v0[2] + vz) * tau) - fixed)
    assert robot.leg_length_max < reach < r <= robot.leg_length_max + TAKEOFF_LEG_EXTRA
    # Early in the stance, in a walking step, or not standing: the robot's own bound.
    assert takeoff_leg_length_max(c0, v0, fixed, robot, [(5, 6)], mpc.dt, vz) is None
    assert takeoff_leg_length_max(c0, v0, fixed, robot, [(1, 0)], mpc.dt, vz) is None
    assert takeoff_leg_length_max(c0, v0, None, robot, steps, mpc.dt, vz) is None
    # The program from that state, solved to 60 SQP iterations from the plan's guess:
    # within the MPC's accept_violation with the relaxed bound (an applied solve), not
    # without it.
    tau_ref = 2.21
    n = sum(a + b for a, b, *_ in steps)
    dv = np.array([mpc.plan.sample(tau_ref + (i + 1) * mpc.dt)[1] for i in range(n)])
    spec = mpc._spec(state, steps, c0, v0, dv, tau_ref, fixed)
    np.testing.assert_allclose(spec.first_step_leg_length_max, r)
    solver = _converged(mpc)
    relaxed = solve(build_program(spec), solver)
    spec.first_step_leg_length_max = None
    strict = solve(build_program(spec), solver)
    tol = mpc.scenario.mpc.accept_violation
    assert relaxed.info["max_violation"] <= tol < strict.info["max_violation"]


def test_in_a_flight_the_landing_gets_the_relaxed_leg_bound(step_mpc):
    mpc = step_mpc
    robot = mpc.scenario.robot
    # step_transition under full physics at t = 2.65 s, the flight's last sample:
    # 0.66 m up, falling at 0.98 m/s, toward the pair straddling the edge.
    state = _standing(mpc, 4, 13, [0.812, -0.003, 0.0], previous=[0.603, -0.001, 0.0])
    c0, v0 = np.array([0.994, 0.022, 0.665]), np.array([0.467, 0.074, -0.975])
    steps = mpc._horizon_steps(state)
    assert steps[0][:2] == (0, 1)
    tau = 2.48
    n = sum(a + b for a, b, *_ in steps)
    dv = np.array([mpc.plan.sample(tau + (i + 1) * mpc.dt)[1] for i in range(n)])
    spec = mpc._spec(state, steps, c0, v0, dv, tau, state.foothold)
    r_first = spec.first_step_leg_length_min
    assert r_first is not None and r_first < robot.leg_length_min
    # On the landing's knots (step 1, the first in stance), the others keep r_low.
    form = build_program(spec)
    knots = form.x.stance_knots()
    assert knots[0][1] == 1
    lows = np.array([b.evaluator().lower_bound()[0] for b in form.bindings["leg_length_eq9"]])
    landing = np.array([j == 1 for _k, j in knots])
    np.testing.assert_allclose(lows[landing], r_first**2)
    np.testing.assert_allclose(lows[~landing], robot.leg_length_min**2)
    # A walking horizon gets neither bound.
    walk = replace(mpc.initial_state(), step=1, plan_step=1, sample_in_step=3)
    walk_steps = mpc._horizon_steps(walk)
    spec = mpc._spec(walk, walk_steps, c0, v0, dv, tau, np.array([0.2, 0.0, 0.0]))
    assert spec.first_step_leg_length_min is None and spec.first_step_leg_length_max is None
