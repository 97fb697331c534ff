"""Solves a built program with the solver the scenario names: `sqp` (this package's
SQP on Drake's QP solvers, see `sqp.py`), `snopt` or `ipopt` (Drake's).

The solver is data: its name and options come from the scenario's `Solver` section. The
options go to Drake as SolverOptions for snopt and ipopt (over a few defaults, below,
that the scenario may override), and to `SqpSolver` for sqp.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions

from drake_locomotion.planning.formulation import Formulation
from drake_locomotion.scenario import Solver

# Defaults that make Drake's solvers stop at the accuracy `check` asks (1e-6 on every
# constraint) instead of Drake's 1e-10, and quiet.
DEFAULT_OPTIONS = {
    "ipopt": {
        "tol": 1e-6,
        "constr_viol_tol": 1e-8,
        "acceptable_tol": 1e-5,
        "print_level": 0,
        "spral_scaling": "none",
        "mu_strategy": "adaptive",
        "max_iter": 3000,
    },
    "snopt": {
        "Major optimality tolerance": 1e-5,
        "Major feasibility tolerance": 1e-8,
        "Minor feasibility tolerance": 1e-8,
        "Major iterations limit": 3000,
        "Iterations limit": 200000,
    },
}


@dataclass
class SolveResult:
    """What a solve returned."""

    solver: str
    success: bool
    status: str
    # Wall time of the solver call alone [s].
    solve_time_s: float
    # Solution vector, ordered as the program's decision variables.
    z: np.ndarray
    cost: float
    # Solver-specific figures (e.g. SQP iterations).
    info: dict = field(default_factory=dict)
    # sqp: the final multipliers of the quadratic rows (for a dual warm start).
    quad_multipliers: np.ndarray | None = None


def _drake_options(config: Solver):
    solver_id = {"snopt": SnoptSolver.id(), "ipopt": IpoptSolver.id()}[config.name]
    options = SolverOptions()
    merged = dict(DEFAULT_OPTIONS[config.name])
    merged.update(config.options)
    for key, value in merged.items():
        if isinstance(value, bool):
            value = int(value)
        options.SetOption(solver_id, key, value)
    return options


def solve(
    form: Formulation,
    config: Solver,
    initial_guess: np.ndarray | None = None,
    quad_multipliers: np.ndarray | None = None,
    first_stage: np.ndarray | None = None,
    qp_mode: str = "hard",
) -> SolveResult:
    """Solves `form.prog` with the solver `config` names, from `initial_guess` (or the
    program's own initial guess); sqp also takes a warm start of its quadratic rows'
    multipliers and the variables of the first stage a real-time iterate is accepted
    on, and the QP its iterations start from (`qp_mode`, see `SqpSolver.solve`)."""
    prog = form.prog
    z0 = prog.GetInitialGuess(form.decision_variables) if initial_guess is None else initial_guess
    if config.name == "sqp":
        sqp = form.sqp_solver()
        t0 = time.perf_counter()
        out = sqp.solve(z0, config.sqp, quad_multipliers, first_stage, qp_mode)
        elapsed = time.perf_counter() - t0
        return SolveResult(
            solver="sqp",
            success=out.success,
            status=out.status,
            solve_time_s=elapsed,
            z=out.z,
            cost=out.cost,
            info=out.info,
            quad_multipliers=out.quad_multipliers,
        )
    solver = SnoptSolver() if config.name == "snopt" else IpoptSolver()
    options = _drake_options(config)
    t0 = time.perf_counter()
    result = solver.Solve(prog, z0, options)
    elapsed = time.perf_counter() - t0
    details = result.get_solver_details()
    if config.name == "snopt":
        status = f"snopt info {details.info}"
    else:
        status = f"ipopt status {details.status} ({details.ConvertStatusToString()})"
    return SolveResult(
        solver=config.name,
        success=bool(result.is_success()),
        status=status,
        solve_time_s=elapsed,
        z=np.asarray(result.GetSolution(prog.decision_variables())),
        cost=float(result.get_optimal_cost()),
    )
