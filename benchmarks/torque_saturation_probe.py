"""Why a joint reaches its effort limit under full physics: one multibody run of a case
(`multibody_scenarios.case_scenario`) with the whole-body controller's decision ticks
recorded. At every tick at which a joint's torque before the clip (step 7 of
`QuadrupedController`) reaches its effort limit, the probe says which joint, whether
its leg was in stance or swing, whether the stance QP solved (or its fallback split
gave the forces), the torque the stance QP's forces ask of that joint (b - J_Cᵀ f, the
QP's own torque row) and what was added after the QP (the slip damping). Prints one
line per run of consecutive saturated ticks and a summary per cause.

Examples:
  python benchmarks/torque_saturation_probe.py --case duck_under
  python benchmarks/torque_saturation_probe.py --case obstacle_target --json sat.json
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from multibody_scenarios import case_scenario  # noqa: E402

from drake_locomotion.cli import write_json  # noqa: E402
from drake_locomotion.control.whole_body_qp import StanceQp  # noqa: E402
from drake_locomotion.planning.long_term import plan_long_term  # noqa: E402
from drake_locomotion.simulation import run  # noqa: E402
from drake_locomotion.systems.quadruped_controller import QuadrupedController  # noqa: E402

LEGS = ("front_left", "front_right", "hind_left", "hind_right")


class _Probe:
    """Patches the controller's decision tick and the stance QP; records saturations."""

    def __init__(self, threshold: float):
        self.threshold = threshold
        self.events: list[dict] = []
        self.ticks = 0
        self.peak = 0.0
        self._qp: dict = {}
        self._saved: list = []

    def __enter__(self):
        probe = self
        update, solve = QuadrupedController._update, StanceQp.solve

        def solve_wrapped(qp, f_d, M_d, p, normals, c, mu, **kw):
            out = solve(qp, f_d, M_d, p, normals, c, mu, **kw)
            jac, bias = kw.get("jacobians"), kw.get("bias")
            if isinstance(jac, np.ndarray) and jac.ndim == 3:
                u = bias - np.einsum("ni,nij->nj", out.forces, jac)
                probe._qp = {"status": out.status, "u": u, "effort": kw["effort"]}
            return out

        def update_wrapped(ctrl, context, discrete_state):
            probe._qp = {}
            decisions = ctrl.decisions
            failures = ctrl.qp_failures
            update(ctrl, context, discrete_state)
            if ctrl.decisions == decisions:
                return  # a torque tick between decisions
            probe.ticks += 1
            u = discrete_state.get_value(ctrl._actuation_group)
            pre = ctrl._tau_clip  # max(τ, -limit): above the limit when clipped high
            effort = ctrl._effort
            ratio = np.maximum(np.abs(u), np.abs(pre)) / effort
            probe.peak = max(probe.peak, float(ratio.max()))
            hit = np.flatnonzero(ratio >= probe.threshold)
            if not hit.size:
                return
            stance = discrete_state.get_value(ctrl._stance_group)
            t = context.get_time()
            for a in hit:
                v_index = int(ctrl._u_v[a])
                leg = int(np.flatnonzero((ctrl._leg_v == v_index).any(axis=1))[0])
                joint = int(np.flatnonzero(ctrl._leg_v[leg] == v_index)[0])
                in_stance = bool(stance[leg])
                qp_u = None
                if in_stance and "u" in probe._qp:
                    legs = [i for i in range(4) if stance[i]]
                    if leg in legs:
                        qp_u = float(probe._qp["u"][legs.index(leg), joint])
                probe.events.append(
                    {
                        "t": t,
                        "actuator": int(a),
                        "leg": LEGS[leg],
                        "joint": joint,
                        "stance": in_stance,
                        "stance_feet": int(np.sum(stance)),
                        "qp_status": probe._qp.get("status"),
                        "qp_failed": ctrl.qp_failures > failures,
                        "ratio_before_clip": float(ratio[a]),
                        "qp_torque_ratio": None if qp_u is None else abs(qp_u) / effort[a],
                    }
                )

        QuadrupedController._update = update_wrapped
        StanceQp.solve = solve_wrapped
        self._saved = [(QuadrupedController, "_update", update), (StanceQp, "solve", solve)]
        return self

    def __exit__(self, *exc):
        for owner, name, original in self._saved:
            setattr(owner, name, original)


def cause(e: dict) -> str:
    """The event's cause in words."""
    if not e["stance"]:
        return "swing leg (task-space PD)"
    if e["qp_failed"]:
        return "stance, QP failed (fallback split, no torque rows)"
    if e["qp_torque_ratio"] is not None and e["qp_torque_ratio"] >= 0.999:
        return "stance, the QP's torque row at its limit"
    return "stance, added after the QP (slip damping)"


def probe_case(case: str, threshold: float, text: str = "{}") -> dict:
    scenario = case_scenario(case, text)
    long_term = plan_long_term(scenario, name=case)
    cpu = time.process_time()
    with _Probe(threshold) as probe:
        result = run(scenario, long_term.plan, progress=False)
    events = probe.events
    runs: list[list[dict]] = []
    for e in events:
        last = runs[-1][-1] if runs else None
        if last and e["actuator"] == last["actuator"] and e["t"] - last["t"] < 0.0051:
            runs[-1].append(e)
        else:
            runs.append([e])
    return {
        "case": case,
        "reached": bool(result.success),
        "max_torque_ratio": result.max_torque_ratio,
        "max_torque_joint": result.max_torque_joint,
        "decision_ticks": probe.ticks,
        "saturated_ticks": len(events),
        "causes": dict(Counter(cause(e) for e in events)),
        "runs": [
            {
                "t0": r[0]["t"],
                "t1": r[-1]["t"],
                "ticks": len(r),
                "leg": r[0]["leg"],
                "joint": r[0]["joint"],
                "causes": dict(Counter(cause(e) for e in r)),
                "peak_ratio_before_clip": max(e["ratio_before_clip"] for e in r),
                "stance_feet": sorted({e["stance_feet"] for e in r}),
            }
            for r in runs
        ],
        "cpu_s": time.process_time() - cpu,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--case", default="duck_under")
    parser.add_argument("--threshold", type=float, default=0.999, help="ratio counted [-]")
    parser.add_argument("--scenario_text", default="{}")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    row = probe_case(args.case, args.threshold, args.scenario_text)
    print(
        f"{row['case']}: reached {row['reached']}, torque ratio {row['max_torque_ratio']:.2f}"
        f" ({row['max_torque_joint']}); {row['saturated_ticks']} of {row['decision_ticks']}"
        f" decision ticks at >= {args.threshold} of a limit: {row['causes']}"
    )
    for r in row["runs"]:
        print(
            f"  t {r['t0']:.3f}-{r['t1']:.3f} s ({r['ticks']} ticks) {r['leg']} joint"
            f" {r['joint']}: {r['causes']}, peak {r['peak_ratio_before_clip']:.2f},"
            f" stance feet {r['stance_feet']}"
        )
    if args.json:
        write_json(args.json, row)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
