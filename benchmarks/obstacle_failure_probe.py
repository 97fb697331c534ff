"""Why an obstacle run's MPC periods fail: runs one scenario closed-loop (under full
physics with `--multibody`) and, for every MPC solve that is not applied, prints the time,
the constraint families its last iterate violates (planning/check.py), the body
envelope's rows per knot (the smallest sampled row's margin ||c_k - (P - d_i)|| - R' [m],
negative: short), the measured CoM's envelope clearance from each cylinder
(torso.box_clearance) and how far the measured CoM is from the long-term plan at the
vector field's reference time. A diagnosis tool: nothing is asserted.

Examples:
  python benchmarks/obstacle_failure_probe.py --scenario_file scenarios/obstacle_target.yaml \\
      --multibody
  python benchmarks/obstacle_failure_probe.py --scenario_file scenarios/obstacle_dead_ahead.yaml \\
      --multibody --summary_json outputs/dead_ahead_failures.json
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from mpc_failure_families import (  # noqa: E402
    failed_iterate,
    failure_parser,
    report_failures,
)

import drake_locomotion.reactive.mpc as mpc_module  # noqa: E402
from drake_locomotion.planning.long_term import plan_long_term  # noqa: E402
from drake_locomotion.planning.obstacle_rows import knot_headings  # noqa: E402
from drake_locomotion.scenario import load_scenario  # noqa: E402
from drake_locomotion.simulation import run  # noqa: E402
from drake_locomotion.torso import box_clearance, sample_offsets  # noqa: E402


def envelope_row_margins(plan, spec) -> np.ndarray:
    """Per knot k = 1..N, the smallest margin of the envelope's sampled rows over every
    cylinder: min_i ||c_k,plane - (P - d_i)|| - R' [m] (inf without an envelope)."""
    N = len(plan.com_position) - 1
    out = np.full(N, np.inf)
    if spec.torso is None:
        return out
    headings = knot_headings(spec)
    for ob in spec.obstacles:
        P = np.asarray(ob.center, dtype=float)
        axes = [0, 1] if ob.kind == "vertical" else [0, 2]
        for k in range(1, N + 1):
            offsets, R = sample_offsets(spec.torso, ob, float(headings[k - 1]))
            z = plan.com_position[k, axes]
            gaps = np.linalg.norm(z[None, :] - (P[None, :] - offsets), axis=1) - R
            out[k - 1] = min(out[k - 1], float(gaps.min()))
    return out


def main() -> None:
    parser = failure_parser(__doc__)
    parser.add_argument("--multibody", action="store_true", help="simulation.plant multibody")
    args = parser.parse_args()
    scenario = load_scenario(args.scenario_file, args.scenario_name, args.scenario_text)
    if args.multibody:
        sim = dataclasses.replace(scenario.simulation, plant="multibody")
        scenario = dataclasses.replace(scenario, simulation=sim)
    plan = plan_long_term(scenario).plan
    tol = scenario.mpc.accept_violation
    failures = []
    call = {}
    real_solve = mpc_module.solve
    real_mpc_solve = mpc_module.Mpc.solve

    def mpc_solve(self, state, com_position, com_velocity, desired_velocity, reference_time,
                  t=0.0, **kwargs):  # fmt: skip
        call.update(t=t, tau=reference_time, c0=np.asarray(com_position, dtype=float),
                    v0=np.asarray(com_velocity, dtype=float), mpc=self)  # fmt: skip
        return real_mpc_solve(
            self, state, com_position, com_velocity, desired_velocity, reference_time, t,
            **kwargs,
        )  # fmt: skip

    def logged(form, config, **kwargs):
        result = real_solve(form, config, **kwargs)
        failed = failed_iterate(form, result, tol)
        if failed is not None:
            spec = form.spec
            it, worst = failed
            c0, tau = call["c0"], call["tau"]
            ref_c = call["mpc"].plan.sample(tau)[0]
            measured = {}
            if spec.torso is not None:
                psi = float(knot_headings(spec)[0])
                for i, ob in enumerate(spec.obstacles):
                    measured[i] = float(box_clearance(spec.torso, ob, c0, psi)[0])
            failures.append(
                {
                    "time": round(float(call["t"]), 3),
                    "status": result.status,
                    "com_position": c0.round(3).tolist(),
                    "com_velocity": call["v0"].round(3).tolist(),
                    "plan_position": np.asarray(ref_c).round(3).tolist(),
                    "off_plan_xy": float(np.linalg.norm(c0[:2] - ref_c[:2])),
                    "measured_envelope_clearance": measured,
                    "envelope_row_margins": envelope_row_margins(it, spec).round(4).tolist(),
                    "foothold_fixed": spec.fixed_first_foothold is not None,
                    "families": {k: float(v) for v, k in worst},
                }
            )
        return result

    mpc_module.solve = logged
    mpc_module.Mpc.solve = mpc_solve
    try:
        result = run(scenario, plan, progress=False)
    finally:
        mpc_module.solve = real_solve
        mpc_module.Mpc.solve = real_mpc_solve

    def describe(f):
        families = ", ".join(f"{k} {v:.3g}" for k, v in f["families"].items())
        rows = np.asarray(f["envelope_row_margins"])
        short = [(k + 1, round(float(m), 4)) for k, m in enumerate(rows) if m < -1e-3]
        return (
            f"t {f['time']:.2f} c {f['com_position']} v {f['com_velocity']}"
            f" off plan {f['off_plan_xy']:.3f} m, measured envelope clearance"
            f" {f['measured_envelope_clearance']}\n    families: {families or 'none'}"
            f"\n    short envelope knots (knot, margin m): {short}"
        )

    report_failures(result, failures, describe, args.summary_json)


if __name__ == "__main__":
    main()
