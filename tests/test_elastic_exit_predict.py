"""The real-time elastic exit step (`real_time_elastic_exit_step`: a QP started at its
slacks that relaxed nothing is the regular SQP step) and the predicted elastic start
(`real_time_elastic_predict`: a QP that prices a row near the ℓ1 price starts the next
QP at the slacks), on programs whose steps and multipliers have closed forms."""

from dataclasses import replace

import numpy as np
from helpers import two_squares
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.scenario import SqpOptions


def _two_squares():
    """x0² = 1 and x1² = 4 (`helpers.two_squares`)."""
    return two_squares()


def _counted(monkeypatch):
    """The modes of every QP `SqpSolver._qp` solves, in order."""
    modes = []
    original = SqpSolver._qp

    def counted(self, opts, *args):
        modes.append(args[-1])
        return original(self, opts, *args)

    monkeypatch.setattr(SqpSolver, "_qp", counted)
    return modes


def test_an_elastic_start_that_relaxes_nothing_is_the_regular_step(monkeypatch):
    """Started at the elastic QP (qp_mode after a period whose elastic QP relaxed rows)
    on feasible rows, the elastic QP relaxes nothing: its step is Newton's, the regular
    QP's, to the QP tolerance. With the exit step it is taken and judged at once (one
    QP); without it the regular QP is solved again for the same step (two QPs)."""
    prog, second = _two_squares()
    options = SqpOptions(
        max_iterations=1,
        real_time=True,
        hessian="projected",
        real_time_lifted_tolerance=0.3,
        real_time_elastic_exit_step=True,
    )
    solver = SqpSolver(prog)
    solver.set_lifted_rows([second])  # x1² = 4 is left 0.1066 off: a lifted row's error
    z0, stage = np.array([1.0, 1.7]), np.array([0])
    newton = np.array([1.0, 1.7 + (4.0 - 1.7**2) / (2 * 1.7)])
    modes = _counted(monkeypatch)
    out = solver.solve(z0, options, first_stage=stage, qp_mode="elastic")
    assert out.success and out.status == "real-time iterate", out.status
    assert modes == ["elastic"]
    assert out.info["elastic_steps"] == 0 and out.info["qp_mode"] == "hard"
    np.testing.assert_allclose(out.z, newton, atol=1e-6)
    modes.clear()
    off = solver.solve(
        z0,
        replace(options, real_time_elastic_exit_step=False),
        first_stage=stage,
        qp_mode="elastic",
    )
    assert off.success and modes == ["elastic", "hard"]
    np.testing.assert_allclose(off.z, newton, atol=1e-6)
    np.testing.assert_allclose(out.z, off.z, atol=1e-6)


def _priced_row():
    """min ½ ||x - (10, 10)||² s.t. x0 + x1 <= 0: the solution (0, 0) with the row's
    multiplier 10 (stationarity: x - 10 + z (1, 1) = 0)."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticCost(np.eye(2), -10.0 * np.ones(2), x, is_convex=True)
    prog.AddLinearConstraint(np.ones((1, 2)), [-np.inf], [0.0], x)
    return prog


def test_a_row_priced_near_the_l1_price_starts_the_next_qp_at_the_slacks(monkeypatch):
    """With elastic_weight w = 100 the row's multiplier 10 is 0.1 w: a predicted start
    at f = 0.05 hands the next solve the elastic QP (qp_mode), at f = 0.2 and off the
    regular one. Started there, the elastic QP holds the row (10 < w: an exact penalty)
    and gives the regular QP's solution."""
    prog = _priced_row()
    options = SqpOptions(
        max_iterations=3, real_time=True, hessian="projected", elastic_weight=100.0
    )
    solver = SqpSolver(prog)
    z0 = np.zeros(2)
    for f, expected in ((0.05, "elastic"), (0.2, "hard"), (0.0, "hard")):
        out = solver.solve(z0, replace(options, real_time_elastic_predict=f))
        assert out.success, out.status
        assert out.info["qp_mode"] == expected, (f, out.info)
        np.testing.assert_allclose(out.z, z0, atol=1e-6)
    nu, _ = solver.last_multipliers
    np.testing.assert_allclose(np.abs(nu).max(), 10.0, rtol=1e-4)
    modes = _counted(monkeypatch)
    predicted = replace(options, real_time_elastic_predict=0.05, real_time_elastic_exit_step=True)
    again = solver.solve(z0, predicted, qp_mode="elastic")
    assert again.success and modes == ["elastic"]
    assert again.info["elastic_steps"] == 0
    np.testing.assert_allclose(again.z, z0, atol=1e-6)
