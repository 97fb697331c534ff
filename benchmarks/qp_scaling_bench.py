"""The regular MPC QPs of point-mass runs re-solved unscaled and scaled (issue 9,
`SqpOptions.qp_scaling`, `planning/qp_scaling.py`), each by a fresh PIQP solver with
the run's settings: per variant the PIQP iterations (median, mean, max), CPU per QP
(`time.process_time`, the solve alone), the largest and median step difference from the
recorded step, the largest primal violation in the unscaled units, and the objective's
difference from the unscaled solve's (largest over the QPs, signed).

Variants: `plain` (the run's QP as recorded), `ruiz` (PIQP's own Ruiz equilibration,
10 passes with the cost, `preconditioner_iter`), `jacobi` (the variables alone by the
Hessian's diagonal), `rows` (the rows alone to a largest entry of one), `scaled`
(qp_scaling: both and the cost by COST_SCALE), `scaled_cost1` (both, the cost unscaled).

  PYTHONPATH=$PWD python benchmarks/qp_scaling_bench.py --scenarios jump_slope,online_duck_torso
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from mpc_levers_bench import recorded_qps, recorded_run_solver  # noqa: E402

from drake_locomotion.planning import qp_scaling  # noqa: E402


def _scaling(qp, variables: bool, rows: bool, cost: float):
    """(D, E, F, σ) of qp_scaling's kind, with parts switched off."""
    P, c, JE, bE, JI, hl, hu, xl, xu = qp
    s = qp_scaling.DiagonalScaling()
    s.scale(*qp)
    n = P.shape[0]
    D = s.D if variables else np.ones(n)
    if rows:
        E = 1.0 / s._JE.row_max(JE, D)
        F = 1.0 / s._JI.row_max(JI, D)
    else:
        E, F = np.ones(JE.shape[0]), np.ones(JI.shape[0])
    return D, E, F, cost


def solve(record: dict, scaling=None, settings=None):
    """A fresh PIQP on the recorded QP, scaled by (D, E, F, σ) when given: (iterations,
    CPU [s], step, primal violation, objective), all in the unscaled units."""

    qp = record["qp"]
    P, c, JE, bE, JI, hl, hu, xl, xu = qp
    if scaling is not None:
        D, E, F, sigma = scaling
        Dm = sp.diags(D)
        P = (sigma * (Dm @ P @ Dm)).tocsc()
        c, bE = sigma * D * c, E * bE
        JE, JI = (sp.diags(E) @ JE @ Dm).tocsc(), (sp.diags(F) @ JI @ Dm).tocsc()
        hl, hu, xl, xu = F * hl, F * hu, xl / D, xu / D
    solver = recorded_run_solver(record, record["kkt"])
    st = solver.settings
    for name, value in (settings or {}).items():
        setattr(st, name, value)
    solver.setup(P, c, JE, bE, JI, hl, hu, xl, xu)
    t0 = time.process_time()
    solver.solve()
    cpu = time.process_time() - t0
    d = solver.result.x[: record["n"]].copy()
    if scaling is not None:
        d = scaling[0] * d
    P0, c0, JE0, bE0, JI0, hl0, hu0, xl0, xu0 = qp
    g = JI0 @ d
    violation = max(
        np.max(np.abs(JE0 @ d - bE0), initial=0.0),
        np.max(np.maximum(g - hu0, hl0 - g), initial=0.0),
        np.max(np.maximum(d - xu0, xl0 - d), initial=0.0),
    )
    full = sp.triu(P0) + sp.triu(P0, 1).T  # PIQP reads P's upper triangle
    objective = 0.5 * d @ (full @ d) + c0 @ d
    return int(solver.result.info.iter), cpu, d, violation, objective


VARIANTS = {
    "plain": lambda r: solve(r),
    "ruiz": lambda r: solve(
        r, settings={"preconditioner_iter": 10, "preconditioner_scale_cost": True}
    ),
    "jacobi": lambda r: solve(r, _scaling(r["qp"], True, False, 1.0)),
    "rows": lambda r: solve(r, _scaling(r["qp"], False, True, 1.0)),
    "scaled_cost1": lambda r: solve(r, _scaling(r["qp"], True, True, 1.0)),
    "scaled": lambda r: solve(r, _scaling(r["qp"], True, True, qp_scaling.COST_SCALE)),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenarios", default="jump_slope,online_duck_torso")
    parser.add_argument("--variants", default=",".join(VARIANTS))
    args = parser.parse_args(argv)
    for name in args.scenarios.split(","):
        records = recorded_qps(name, True, None)
        r0 = records[0]["qp"]
        print(
            f"{name}: {len(records)} regular QPs, n = {r0[0].shape[0]},"
            f" {r0[2].shape[0]} equality and {r0[4].shape[0]} inequality rows"
        )
        reference = None
        for label in args.variants.split(","):
            out = [VARIANTS[label](r) for r in records]
            its = np.array([o[0] for o in out])
            gaps = [float(np.max(np.abs(o[2] - r["step"]))) for o, r in zip(out, records)]
            objective = np.array([o[4] for o in out])
            if reference is None:
                reference = objective
            delta = objective - reference
            print(
                f"  {label:13s} PIQP iterations median {np.median(its):.0f} mean"
                f" {its.mean():.2f} max {its.max()}; CPU per QP median"
                f" {1e3 * np.median([o[1] for o in out]):.2f} ms; step difference max"
                f" {max(gaps):.1e} median {np.median(gaps):.1e}; violation max"
                f" {max(o[3] for o in out):.1e}; objective - plain's in"
                f" [{delta.min():.1e}, {delta.max():.1e}]"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
