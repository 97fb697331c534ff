"""PIQP's condensed KKT solver on the horizons with a flight (`mpc.flight_condensed_kkt`,
opt-in): the programs with a flight ask for it and the walking ones do not, and on a
flight program's hard QP it gives the plain LDLᵀ's step and multipliers, a step that
meets the QP's rows."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import piqp
import pytest

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(scope="module")
def jump_mpc():
    scenario = load_scenario(
        SCENARIOS / "jump_slope.yaml", scenario_text="{mpc: {flight_condensed_kkt: true}}"
    )
    return Mpc(scenario, plan_long_term(scenario).plan)


def test_only_the_flight_programs_take_the_condensed_kkt_solver(jump_mpc):
    flights = walks = 0
    for form in jump_mpc._cache.values():
        flight = not form.spec.schedule.stance.all()
        assert form.sqp_solver().condensed_kkt == flight
        flights += flight
        walks += not flight
    assert flights >= 1 and walks >= 1  # jump_slope starts and ends walking


def test_a_flight_programs_hard_qp_has_the_plain_ldlt_solution(jump_mpc):
    """At each flight program's build-time guess: the option's hard QP is factored with
    the inequality rows condensed, its step meets J_E d = b_E and h_l <= J_I d <= h_u to
    PIQP's tolerance, and step and multipliers are the plain LDLᵀ's within 1e-6."""
    opts = jump_mpc.solver.sqp
    compared = 0
    for form in jump_mpc._cache.values():
        if form.spec.schedule.stance.all() or compared >= 3:
            continue
        solver = form.sqp_solver()
        qp = solver._first_qp(form.prog.GetInitialGuess(form.decision_variables), opts)
        d, y, *_ = solver._qp(opts, *qp, "hard")
        key = ("piqp", float(opts.qp_tolerance), "hard", True)
        assert solver._backends[key].solver.settings.kkt_solver == piqp.KKTSolver.sparse_ldlt_cond
        plain = SqpSolver(form.prog)
        d0, y0, *_ = plain._qp(replace(opts, condensed_kkt=False), *qp, "hard")
        assert d is not None and d0 is not None
        _data, _c, JE, bE, JI, hl, hu, _xl, _xu = qp
        scale = 1.0 + np.abs(bE).max()
        assert np.abs(JE @ d - bE).max() <= 1e-6 * scale
        assert np.all(JI @ d >= hl - 1e-6 * scale) and np.all(JI @ d <= hu + 1e-6 * scale)
        np.testing.assert_allclose(d, d0, atol=1e-6 * (1.0 + np.abs(d0).max()))
        np.testing.assert_allclose(y, y0, atol=1e-6 * (1.0 + np.abs(y0).max()))
        compared += 1
    assert compared >= 1
