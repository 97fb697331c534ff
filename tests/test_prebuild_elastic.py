"""`SqpOptions.prebuild_elastic`: `SqpSolver.prepare` (the MPC's prebuild) also sets up
the elastic QP's solver (slacks on every inequality row), so that the first elastic QP
of a structure pays no symbolic set-up; the solves that follow take the same steps."""

from dataclasses import replace

import numpy as np
import pytest
from pydrake.solvers import MathematicalProgram

from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.scenario import ScenarioError, SqpOptions, load_scenario

OPTIONS = SqpOptions(max_iterations=4, hessian="projected", real_time=True, elastic_weight=100.0)


def _row_out_of_reach():
    """min ||x - (2, 2)||² with x ∈ [-1, 1]² and x0 + x1 >= 3: no point of the box holds
    the row, so every QP from the box is infeasible and the elastic QP relaxes it."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(2, "x")
    prog.AddQuadraticErrorCost(np.eye(2), np.array([2.0, 2.0]), x)
    prog.AddBoundingBoxConstraint(-1.0, 1.0, x)
    prog.AddLinearConstraint(np.array([[1.0, 1.0]]), [3.0], [np.inf], x)
    return prog


def _elastic_backends(solver):
    return [b for k, b in solver._backends.items() if k[2] == "elastic"]


def test_the_prebuilt_elastic_solver_takes_the_same_steps():
    """With the option the elastic QP's solver exists and is set up after `prepare`
    (without it, only once an elastic QP is solved); the solve then takes the same
    elastic steps to the same iterate, the box held and x at the corner (1, 1), the
    least violation of the row (by 1)."""
    z0 = np.array([0.2, -0.3])
    plain = SqpSolver(_row_out_of_reach())
    plain.prepare(z0, OPTIONS)
    assert not _elastic_backends(plain)
    prebuilt = SqpSolver(_row_out_of_reach())
    prebuilt.prepare(z0, replace(OPTIONS, prebuild_elastic=True))
    (backend,) = _elastic_backends(prebuilt)
    assert backend.ready
    a, b = plain.solve(z0, OPTIONS), prebuilt.solve(z0, OPTIONS)
    assert a.info["elastic_steps"] == b.info["elastic_steps"] >= 1
    np.testing.assert_array_equal(a.z, b.z)
    np.testing.assert_allclose(b.z, [1.0, 1.0], atol=1e-6)
    assert _elastic_backends(prebuilt) == [backend]  # the prebuilt one answered


@pytest.mark.parametrize("value", ["yes please", 3, "[true]"])
def test_a_bad_prebuild_elastic_is_one_error_naming_the_field(value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{mpc: {{solver: {{sqp: {{prebuild_elastic: {value}}}}}}}}}")
    assert "prebuild_elastic" in str(err.value)
    assert "\n" not in str(err.value)
