"""The regular QPs of one point-mass run solved again on the QP path's own backends:
PIQP's plain LDLᵀ (the default), its condensed KKT solver (`mpc.flight_condensed_kkt`'s
choice on horizons with a flight) and the QP without the variables single-entry equality
rows fix on the condensed solver (`fixed_columns_variants.FixedEliminated`: the aerial
samples' c̈ = g, the initial state, a fixed foothold substituted out, the rows'
multipliers recovered); with `--variants` also that elimination on the plain solver and
those rows turned into bounds lb = ub (`FixedAsBounds`) on either solver (issue 9,
round 17). Per recorded QP each backend is set up on it (PIQP's symbolic work, not
timed) and then timed in the loop's path (`solve`: the reduction, PIQP's `update` and
`solve`, the answer read back); the variants of one QP interleaved, best of `--repeat`,
so the machine's load moves them alike.

  PYTHONPATH=$PWD python benchmarks/flight_reduced_qp_bench.py --scenario jump_slope
  PYTHONPATH=$PWD python benchmarks/flight_reduced_qp_bench.py --scenario jump_after_push \\
      --variants --repeat 5

prints per group (QPs of a horizon with a flight, the others) and variant: QPs, the
columns fixed, PIQP iterations (mean), CPU per QP (median) and the median of its ratio
to the default's, the largest step difference from the run's step, and the largest
stationarity residual of the full QP at the answer (H d + c + J_Eᵀ y + J_Iᵀ z + z_b,
the eliminated rows' multipliers included, over 1 + |c|_∞).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from drake_locomotion.planning import qp_solvers
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fixed_columns_variants import FixedAsBounds, FixedEliminated  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TOL = 1e-8


def recorded(scenario_file: str, text: str | None) -> list[dict]:
    """The regular (hard) QPs of one point-mass run as the backend received them, each
    with the run's step, PIQP's delta_init and KKT solver, and whether its program has
    a flight."""
    records = []
    original = qp_solvers._PiqpBackend.solve

    def solve(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight):
        out = original(self, P, c, JE, bE, JI, hl, hu, xl, xu, weight)
        if out[0] is not None and not self.elastic and self.s is not None:
            st = self.solver.settings
            records.append(
                {
                    "qp": [a.copy() for a in (P, c, JE, bE, JI, hl, hu, xl, xu)],
                    "step": out[0].copy(),
                    "delta_init": st.delta_init,
                    "condensed": "cond" in str(st.kkt_solver),
                    "flight": bool(getattr(self.s, "_flight", False)),
                }
            )
        return out

    scenario = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml", scenario_text=text)
    plan = plan_long_term(scenario).plan
    qp_solvers._PiqpBackend.solve = solve
    original_init = qp_solvers._PiqpBackend.__init__

    def init(self, structure, *args, **kwargs):
        original_init(self, structure, *args, **kwargs)
        if structure is not None and not hasattr(structure, "_flight"):
            structure._flight = _has_flight(structure, structure.prog)

    qp_solvers._PiqpBackend.__init__ = init
    try:
        mpc = Mpc(scenario, plan)  # its prebuild sets backends up
        run(scenario, plan, mpc=mpc, progress=False)
    finally:
        qp_solvers._PiqpBackend.solve = original
        qp_solvers._PiqpBackend.__init__ = original_init
    return records


def _has_flight(structure, prog) -> bool:
    """Whether a program fixes a variable named a(...) (c̈) by a box equality: the
    aerial samples' c̈ = g (`constraints.add_acceleration_bounds_eq8`)."""
    names = [prog.decision_variables()[i].get_name() for i in structure.box_eq_ids]
    return any(name.startswith("a(") for name in names)


def _backend(record: dict, condensed: bool):
    return qp_solvers._PiqpBackend(None, TOL, None, record["delta_init"], condensed)


def variants(record: dict, extra: bool) -> dict:
    """The backends to time on one QP, by label."""
    cond = record["condensed"]
    out = {
        "default": _backend(record, cond),
        "cond": _backend(record, True),
        "reduced+cond": FixedEliminated(_backend(record, True), _backend(record, True)),
    }
    if extra:
        out["reduced"] = FixedEliminated(_backend(record, cond), _backend(record, cond))
        out["bounds+cond"] = FixedAsBounds(_backend(record, True), _backend(record, True))
        out["bounds"] = FixedAsBounds(_backend(record, cond), _backend(record, cond))
    return out


def _stationarity(qp, d, y, z, zb) -> float:
    P, c, JE, _bE, JI, *_ = qp
    H = P + P.T - sp.diags(P.diagonal())
    r = H @ d + c + JE.T @ y + JI.T @ z + zb
    return float(np.max(np.abs(r)) / (1.0 + np.max(np.abs(c))))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="jump_slope")
    ap.add_argument("--scenario_text", default=None)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--variants", action="store_true", help="also cond alone, reduced alone")
    args = ap.parse_args(argv)
    records = recorded(args.scenario, args.scenario_text)
    for group in (True, False):
        R = [r for r in records if r["flight"] == group]
        if not R:
            continue
        stats: dict = {}
        for r in R:
            qp = r["qp"]
            backends = variants(r, args.variants)
            for b in backends.values():
                b.setup(*qp, 1.0)
            best = dict.fromkeys(backends, np.inf)
            for _ in range(args.repeat):
                for label, b in backends.items():
                    t0 = time.process_time()
                    out = b.solve(*qp, 1.0)
                    best[label] = min(best[label], time.process_time() - t0)
                    s = stats.setdefault(label, {"t": [], "it": [], "d": [], "kkt": [], "f": []})
                    if _ == 0:
                        inner = getattr(b, "inner", b)
                        s["it"].append(int(inner.solver.result.info.iter))
                        s["d"].append(float(np.max(np.abs(out[0] - r["step"]))))
                        s["kkt"].append(_stationarity(qp, *out[:4]))
                        s["f"].append(getattr(b, "_pattern", None) and b._pattern.f.size or 0)
            for label in backends:
                stats[label]["t"].append(best[label] * 1e3)
        base = np.array(stats["default"]["t"])
        name = "flight horizons" if group else "other horizons"
        for label, s in stats.items():
            t = np.array(s["t"])
            print(
                f"{args.scenario} {name} {label:13s} QPs {len(R)}, fixed columns "
                f"{int(np.median(s['f']))}, PIQP iterations {np.mean(s['it']):.2f}, CPU "
                f"{np.median(t):.3f} ms per QP (ratio {np.median(t / base):.3f}), step "
                f"difference <= {max(s['d']):.1e}, stationarity <= {max(s['kkt']):.1e}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
