"""The regular QP handed to PIQP in scaled units (`SqpOptions.qp_scaling`,
`planning/qp_scaling.py`) is the same QP: mapped back, its step is the unscaled QP's
and its multipliers satisfy the unscaled QP's optimality conditions."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(scope="module", params=["walk_flat", "obstacle_dead_ahead"])
def mpc(request):
    scenario = load_scenario(SCENARIOS / f"{request.param}.yaml")
    return Mpc(scenario, plan_long_term(scenario).plan)


def _kkt(qp, d, y, z, zb):
    """Stationarity, primal violation and complementarity of (d, y, z, z_b) on the
    unscaled QP (P, c, J_E, b_E, J_I, h_l, h_u, x_l, x_u), in the QP convention
    P d + c + J_Eᵀ y + J_Iᵀ z + z_b = 0 (z, z_b: upper side positive; P as PIQP reads
    it, its upper triangle)."""
    P, c, JE, bE, JI, hl, hu, xl, xu = qp
    P = sp.triu(P) + sp.triu(P, 1).T
    stationarity = np.max(np.abs(P @ d + c + JE.T @ y + JI.T @ z + zb))
    g = JI @ d
    violation = max(
        np.max(np.abs(JE @ d - bE), initial=0.0),
        np.max(np.maximum(g - hu, hl - g), initial=0.0),
        np.max(np.maximum(d - xu, xl - d), initial=0.0),
    )
    gap_u = np.where(np.isfinite(hu), hu - g, 0.0)
    gap_l = np.where(np.isfinite(hl), g - hl, 0.0)
    complementarity = np.max(np.maximum(z, 0) * gap_u + np.maximum(-z, 0) * gap_l, initial=0.0)
    return stationarity, violation, complementarity


def test_the_scaled_qp_gives_the_unscaled_qps_step_and_multipliers(mpc):
    """On every prebuilt structure, at its build-time guess: the hard QP solved in the
    scaled units, mapped back, meets the unscaled QP's optimality conditions within
    1e-6 (relative to the cost's gradient; the QP tolerance is 1e-8 in the scaled
    units) and its step is the unscaled solve's within 1e-5; the scaling is not the
    identity (the variables' factors span more than a decade)."""
    opts = replace(mpc.solver.sqp, qp_scaling=True)
    compared = 0
    for form in mpc._cache.values():
        solver = form.sqp_solver()
        data, *rest = solver._first_qp(form.prog.GetInitialGuess(form.decision_variables), opts)
        qp = (solver.structure.H.matrix(data).copy(), *rest)
        d, y, z, zb, status, _ = solver._qp(opts, data, *rest, "hard")
        key = ("piqp", 1e-8, "hard", solver.condensed_kkt, "scaled")
        scaling = solver._backends[key]._scaling
        assert scaling is not None
        assert np.max(scaling.D) / np.min(scaling.D) > 10.0
        plain = SqpSolver(form.prog)
        plain.condensed_kkt = solver.condensed_kkt
        d0, *_ = plain._qp(replace(opts, qp_scaling=False), data, *rest, "hard")
        assert (d is None) == (d0 is None)
        if d is None:
            continue
        scale = 1.0 + np.max(np.abs(qp[1]))
        stationarity, violation, complementarity = _kkt(qp, d, y, z, zb)
        assert stationarity < 1e-6 * scale
        assert violation < 1e-6
        assert complementarity < 1e-6 * scale
        np.testing.assert_allclose(d, d0, atol=1e-5 * (1.0 + np.abs(d0).max()))
        compared += 1
    assert compared >= 1
