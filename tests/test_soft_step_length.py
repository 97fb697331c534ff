"""Eq. 10's rows elastic in the MPC (`mpc.soft_step_length`): priced rows of the SQP
(`SqpSolver.set_priced_rows`), whose relaxation by the soft QP is applied, and an MPC
period whose measured lateral speed the lateral step box cannot follow."""

from pathlib import Path

import numpy as np
import pytest
from helpers import MPC_SOLVER_WITHOUT_CARRY, walk_flat_lateral_drift_period
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.scenario import ScenarioError, SqpOptions, load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _row_half_a_metre_out():
    """min ||x||² s.t. x0 = 1 (hard) and the row x0 <= 0.5 (0.5 out of reach)."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticCost(np.eye(2), np.zeros(2), x, is_convex=True)
    prog.AddLinearEqualityConstraint(np.array([[1.0, 0.0]]), [1.0], x)
    row = prog.AddLinearConstraint(np.array([[1.0, 0.0]]), [-np.inf], [0.5], x)
    return prog, row


@pytest.mark.parametrize("priced", [True, False])
def test_a_priced_row_relaxed_by_the_soft_qp_is_applied(priced):
    """The row in the first stage, 0.5 out of reach: priced, the soft QP's iterate is
    the real-time iterate at once (x0 = 1, the row's violation the slack it paid);
    soft but not priced, the iterate is not accepted (real-time test: 0.5 > 1e-3)."""
    prog, row = _row_half_a_metre_out()
    options = SqpOptions(max_iterations=4, real_time=True, hessian="projected")
    solver = SqpSolver(prog)
    solver.set_soft_rows([row])
    if priced:
        solver.set_priced_rows([row])
    out = solver.solve(np.zeros(2), options, first_stage=np.array([0]))
    if priced:
        assert out.success and out.status == "real-time iterate", out.status
        assert out.info["iterations"] == 1
        assert out.info["relaxed_rows"] == solver.structure.rows_of(row).tolist()
        np.testing.assert_allclose(out.z, [1.0, 0.0], atol=1e-6)
    else:
        assert not out.success
        assert out.info["max_violation"] > 0.4


def _lateral_drift_solve(soft: bool, lateral_speed: float):
    """walk_flat's MPC in step 3, sample 2, on the plan but with `lateral_speed` [m/s]
    added to the measured CoM velocity."""
    text = f"{{mpc: {{soft_step_length: {str(soft).lower()}, {MPC_SOLVER_WITHOUT_CARRY}}}}}"
    scenario, _, solution = walk_flat_lateral_drift_period(text, lateral_speed)
    return scenario, solution


def test_a_lateral_drift_past_the_step_box_is_caught_by_a_priced_wider_step():
    """0.4 m/s sideways: Eq. 10's lateral box (0.1 m per step) cannot let the footholds
    follow, and the period fails; with soft_step_length it is applied, with a step
    wider than the box toward the drift, Eq. 9 (leg length) and the CoP rows held."""
    scenario, hard = _lateral_drift_solve(False, -0.4)
    assert not hard.success
    _, soft = _lateral_drift_solve(True, -0.4)
    assert soft.success, soft.status
    robot = scenario.robot
    lateral = np.diff(soft.horizon.footholds[:, 1])
    assert lateral.min() < robot.step_lateral_min - 0.05  # wider than the box, toward -y
    # Eq. 9 at every stance knot of the steps after the first (the first may have its
    # own bounds), within accept_violation of the squared bounds.
    h = soft.horizon
    tol = scenario.mpc.accept_violation
    first = h.step_of_sample[0]
    for k in np.flatnonzero(h.step_of_sample > first):
        r2 = float(np.sum((h.com_position[k] - h.footholds[h.step_of_sample[k]]) ** 2))
        assert robot.leg_length_min**2 - tol <= r2 <= robot.leg_length_max**2 + tol, k


def test_within_the_box_the_priced_rows_change_nothing():
    """0.2 m/s sideways, within what the box can follow: the same applied control."""
    _, hard = _lateral_drift_solve(False, -0.2)
    _, soft = _lateral_drift_solve(True, -0.2)
    assert hard.success and soft.success
    np.testing.assert_array_equal(hard.acceleration, soft.acceleration)


@pytest.mark.parametrize("value", ["yes please", 3, "[true]"])
def test_a_bad_soft_step_length_is_one_error_naming_the_field(value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{mpc: {{soft_step_length: {value}}}}}")
    assert "soft_step_length" in str(err.value)
