"""How `sqp.SqpSolver` judges an iterate (a mixin of it): the real-time acceptance test
(the first stage's rows within real_time_tolerance, the rest within the horizon and
lifted tolerances), its per-structure arrays computed at the MPC's prebuild, and the
converged mode's backtracking line search on the ℓ1 merit with one second-order
correction. Moved out of `sqp.py` unchanged, to give that module room."""

from __future__ import annotations

import numpy as np

from drake_locomotion.scenario import SqpOptions

# Backtracking halvings before the line search is declared stalled [-].
_MAX_BACKTRACKS = 30
# Smallest accepted step length of the line search [-].
_MIN_STEP = 1e-8


def _options(options) -> SqpOptions:
    """SqpOptions from None (the defaults), SqpOptions or a dict of its fields."""
    if options is None:
        return SqpOptions()
    if isinstance(options, SqpOptions):
        return options
    defaults = SqpOptions()
    unknown = set(options) - set(defaults.__dict__)
    if unknown:
        raise ValueError(f"unknown sqp option(s): {', '.join(sorted(unknown))}")
    return SqpOptions(**{**defaults.__dict__, **options})


class SqpAcceptance:
    """Acceptance methods of `SqpSolver` (its structure, soft columns and `_qp`)."""

    def _horizon_tolerances(self, opts: SqpOptions) -> np.ndarray | float:
        """Per row, then bound (as `QpStructure.violation` orders them): the largest
        violation a real-time iterate may have past the first stage."""
        if not self._lifted_bindings:
            return float(opts.real_time_horizon_tolerance)
        S = self.structure
        key = (S, float(opts.real_time_horizon_tolerance), float(opts.real_time_lifted_tolerance))
        if self._lifted is None or self._lifted[0] != key:
            tol = np.full(S.m + S.n, key[1])
            tol[np.concatenate([S.rows_of(b) for b in self._lifted_bindings])] = key[2]
            self._lifted = (key, tol)
        return self._lifted[1]

    def prepare_acceptance(
        self, options: SqpOptions | dict | None, first_stage, like: SqpAcceptance | None = None
    ) -> None:
        """Computes the real-time acceptance's arrays of this structure (the horizon
        tolerances and the rows of the first stage `first_stage`) now, at the MPC's
        prebuild, instead of in the structure's first solve (5-9 ms there on jump_slope's
        programs, 77 of its 130 solves being first visits); taken from `like`, the
        solver whose structure this one's was cloned from (`QpStructure`'s `like`: the
        same rows), when its first stage is the same."""
        opts = _options(options)
        S = self.structure
        stage = None if first_stage is None else tuple(int(c) for c in first_stage)
        if like is not None and S.cloned and self._lifted_bindings:
            tol = like._horizon_tolerances(opts)
            key = (
                S,
                float(opts.real_time_horizon_tolerance),
                float(opts.real_time_lifted_tolerance),
            )
            self._lifted = (key, tol)
        if like is not None and S.cloned and stage is not None:
            cached = getattr(like, "_stage_cache", None)
            if cached is not None and cached[1] == stage:
                self._stage_cache = (S, stage, cached[2])
        self._horizon_tolerances(opts)
        self._stage_mask(first_stage)

    def _line_search(
        self, S, z, d, grad, viol0, rho, g, jac, lb, ub, opts, data, c, jE, bE, jI, xl, xu, elastic
    ):
        """Backtracking on the ℓ1 merit φ = f + ρ Σ viol, with one second-order
        correction when the full step is rejected (the Maratos effect of bilinear rows:
        the QP's step is right but its linearization error raises the violation). The
        correction solves the same QP with each row's right-hand side shifted by its
        linearization error e = g(z + d) - g(z) - J d. Returns (z_new, alpha, accepted,
        used_correction)."""
        phi0 = S.cost(z) + rho * viol0.sum()
        dderiv = grad @ d - rho * viol0.sum()

        def ok(zt, alpha):
            phit = S.cost(zt) + rho * S.violation(zt).sum()
            return phit <= phi0 + 1e-4 * alpha * min(dderiv, 0.0) + 1e-12 * (1 + abs(phi0))

        if ok(z + d, 1.0):
            return z + d, 1.0, True, False
        if not elastic:
            g1, *_ = S.evaluate(z + d)
            Jd = np.zeros(S.m)
            Jd[S.eq_rows] = jE @ d
            Jd[S.ineq_rows] = jI @ d
            e = g1 - g - Jd
            lo, hi = lb - g - e, ub - g - e
            d2, *_rest, used = self._qp(
                opts,
                data,
                c,
                jE,
                lo[S.eq_rows],
                jI,
                lo[S.ineq_rows],
                hi[S.ineq_rows],
                xl,
                xu,
                "hard",
            )
            if d2 is not None and ok(z + d2, 1.0):
                return z + d2, 1.0, True, True
        alpha = 0.5
        for _ in range(_MAX_BACKTRACKS):
            zt = z + alpha * d
            if ok(zt, alpha):
                return zt, alpha, True, False
            alpha *= 0.5
            if alpha < _MIN_STEP:
                break
        return z, 0.0, False, False

    def _relaxed_are_soft(self) -> bool:
        """Whether every row the last QP's slacks relaxed is a soft row."""
        E = self._soft_columns()
        if E is None:
            return False
        S = self.structure
        soft_rows = S.ineq_rows[E.indices]
        return bool(np.all(np.isin(self._last_relaxed, soft_rows)))

    def _priced_rows(self) -> np.ndarray:
        """The structure rows of the priced rows (`set_priced_rows`), cached per
        structure."""
        S = self.structure
        bindings = getattr(self, "_priced_bindings", [])
        if not bindings:
            return np.zeros(0, dtype=np.int64)
        if self._priced is None or self._priced[0] is not S:
            self._priced = (S, np.concatenate([S.rows_of(b) for b in bindings]))
        return self._priced[1]

    def _relaxed_are_priced(self) -> bool:
        """Whether every row the last QP's slacks relaxed is a priced row."""
        rows = self._priced_rows()
        return rows.size > 0 and bool(np.all(np.isin(self._last_relaxed, rows)))

    def _unpriced(self, viol: np.ndarray) -> np.ndarray:
        """`viol` with the priced rows' violation set to 0 (`viol` itself without
        priced rows)."""
        rows = self._priced_rows()
        if rows.size == 0:
            return viol
        out = viol.copy()
        out[rows] = 0.0
        return out

    def _stage_mask(self, columns) -> np.ndarray | None:
        """Rows (then bounds, as `QpStructure.violation` orders them) that involve any
        of the variables `columns`; None without them. Cached per set of columns."""
        if columns is None:
            return None
        S = self.structure
        cached = getattr(self, "_stage_cache", None)
        if cached is not None and cached[0] is S and cached[-1] is columns:
            return cached[2]  # the same array of columns as last time (the form's)
        key = tuple(int(c) for c in columns)
        if cached is None or cached[0] is not S or cached[1] != key:
            cols = np.asarray(columns, dtype=np.int64)
            mask = np.zeros(S.m + S.n, dtype=bool)
            mask[np.unique(S._jac_rows[np.isin(S._jac_cols, cols)])] = True
            mask[S.m + cols] = True
            self._stage_cache = (S, key, mask)
        self._stage_cache = (*self._stage_cache[:3], columns)
        return self._stage_cache[2]

    def _real_time_acceptable(self, viol: np.ndarray, stage, opts: SqpOptions) -> bool:
        """A real-time iterate is applied when every row (or, with a first stage, the
        stage's rows) holds within real_time_tolerance, and with a first stage every
        other row within real_time_horizon_tolerance (the lifted rows within
        real_time_lifted_tolerance)."""
        if stage is None:
            return float(viol.max(initial=0.0)) <= opts.real_time_tolerance
        rest, tol = self._past_stage(stage, self._horizon_tolerances(opts))
        return float(viol[stage].max(initial=0.0)) <= opts.real_time_tolerance and bool(
            np.all(viol[rest] <= tol)
        )

    def _first_stage_holds(self, viol: np.ndarray, stage, opts: SqpOptions) -> bool:
        """`real_time_elastic_carry`'s test: with a first stage, its rows and bounds hold
        within real_time_tolerance (the rows past it are not judged); never without one."""
        if stage is None:
            return False
        return float(viol[stage].max(initial=0.0)) <= opts.real_time_tolerance

    def _past_stage(self, stage: np.ndarray, tol) -> tuple:
        """(~stage, the tolerances `tol` there) for `_real_time_acceptable`, kept while
        the stage mask and the tolerance array are the same objects (both are kept per
        structure, `_stage_mask` and `_horizon_tolerances`; a float `tol` is compared by
        value)."""
        kept = self.__dict__.get("_past_stage_kept")
        if (
            kept is None
            or kept[0] is not stage
            or not (kept[1] is tol or isinstance(tol, float) and _same_float(kept[1], tol))
        ):
            rest = ~stage
            kept = self._past_stage_kept = (
                stage,
                tol,
                rest,
                tol if isinstance(tol, float) else tol[rest],
            )
        return kept[2], kept[3]


def _same_float(kept, tol: float) -> bool:
    """Whether a kept tolerance `kept` (an array or a float) is the float `tol`."""
    return isinstance(kept, float) and kept == tol
