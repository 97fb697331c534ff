"""The elastic QP with slacks on the rows the last one relaxed, certified against the
elastic QP with slacks on every inequality row (`SqpOptions.elastic_known_rows`).

The elastic QP (`qp_solvers._elastic`, slacks s⁺, s⁻ >= 0 on every inequality row,
ℓ1-priced at w = elastic_weight) is 2.3 times the hard QP's variables. In the periods
after a push where Eq. (10)'s step-length rows cannot hold (point-mass
push_recovery_3x), its slacks relax one or two rows, the same from one SQP iteration
to the next. The QP with slacks on only a set R of rows is the elastic QP with
s⁺ = s⁻ = 0 forced off R; its solution (d, s_R) with multipliers z of the inequality
rows is the elastic QP's own solution when every row off R has |z_i| <= w: then the
absent slacks' reduced costs w ± z_i are >= 0 and (d, s_R, 0) satisfies the elastic
QP's KKT conditions, which, the QP being convex, make it its minimizer (unique in d:
the Hessian has the regularization δ > 0 on d). So this QP replaces the elastic one
when it solves and the certificate holds (within `_CERTIFICATE_MARGIN` of w); else the
elastic QP is solved as before, and its relaxed rows become R for the next one. The
step is the elastic QP's to the QP tolerance, not to the bit (another interior-point
path): a closed loop may differ.
"""

from __future__ import annotations

import numpy as np

from drake_locomotion.planning.qp_solvers import BACKENDS, slack_columns

# The certificate holds when every row without a slack has |z_i| <= this times w [-].
_CERTIFICATE_MARGIN = 0.99
# A slack above this relaxed its row (as sqp._SLACK_TOLERANCE) [-].
_RELAXED = 1e-6
# Slack layouts kept per structure (their PIQP objects: about 1 ms to set up) [-].
_MAX_LAYOUTS = 4


def remember_relaxed(solver, backend) -> None:
    """Records, on `solver` (an SqpSolver), the inequality rows (positions in J_I) that
    the slacks of `backend`'s last solution relaxed, for this structure."""
    if backend.slacks is None or backend.slack.size == 0:
        return
    positions = np.unique(backend.slacks.indices[backend.slack > _RELAXED])
    solver._known_rows = (solver.structure, positions)


def known_rows_qp(solver, name: str, tol: float, qp: tuple, weight: float):
    """The elastic QP solved with slacks on the rows the last elastic QP of this
    structure relaxed, when it solves and its certificate holds: (d, y, z, zb, status,
    backend); else None (the caller solves the elastic QP). `qp`: (P, c, J_E, b_E, J_I,
    h_l, h_u, x_l, x_u) as `SqpSolver._qp` hands them to a backend."""
    known = getattr(solver, "_known_rows", None)
    S = solver.structure
    if known is None or known[0] is not S or known[1].size == 0:
        return None
    rows = known[1]
    key = (name, tol, "known", rows.tobytes())
    backend = solver._backends.get(key)
    if backend is None:
        stale = [k for k in solver._backends if k[2] == "known"]
        for k in stale[: max(0, len(stale) - _MAX_LAYOUTS + 1)]:
            del solver._backends[k]
        both = np.ones(len(rows), dtype=bool)
        E = slack_columns(len(S.ineq_rows), rows, both, both)
        backend = BACKENDS[name](S, tol, E, solver.delta_init, False)
        backend.known_rows = True  # for benchmarks/mpc_tail_bench.py's labels
        solver._backends[key] = backend
    try:
        d, y, z, zb, status = backend.solve(*qp, weight)
    except (ValueError, RuntimeError):
        return None
    if d is None or not np.all(np.isfinite(d)):
        return None
    off = np.ones(len(S.ineq_rows), dtype=bool)
    off[rows] = False
    if np.any(np.abs(z[off]) > _CERTIFICATE_MARGIN * weight):
        return None
    return d, y, z, zb, status, backend
