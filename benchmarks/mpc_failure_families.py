"""Why an MPC period fails: runs one scenario's point-mass closed loop and, for every MPC
solve that is not applied (not converged, and some row beyond mpc.accept_violation),
re-reads its last iterate as a Plan and prints the constraint families it violates
(planning/check.py, largest first), with the time, the measured CoM state and whether
the step's foothold was already fixed. A diagnosis tool: nothing is asserted.

Examples (the push_levels sweep's worst cases print their own --scenario_text):
  python benchmarks/mpc_failure_families.py --scenario_file scenarios/big_push.yaml
  python benchmarks/mpc_failure_families.py --scenario_file scenarios/push_recovery.yaml \\
      --scenario_text '{gait: {segments: [{kind: walking_trot, steps: 10,
      stance_duration: 0.5}]}, task: {target: [2.5, 0.0]}, simulation: {time_limit: 10.0,
      pushes: [{time_window: [1.0, 2.0], acceleration: [0.0, 0.6, 0.0]}]}}'
"""

from __future__ import annotations

import argparse
import collections

import numpy as np

import drake_locomotion.reactive.mpc as mpc_module
from drake_locomotion.cli import write_json
from drake_locomotion.planning.check import check_plan
from drake_locomotion.planning.formulation import solution_vector_to_plan
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

# Families reported as violated beyond this [-] (each row's own units).
REPORT_ABOVE = 1e-4


def failed_iterate(form, result, tol: float):
    """For an MPC solve that is not applied (not converged, and not an iteration-limit
    iterate within `tol`): its last iterate as a Plan and the families it violates
    beyond REPORT_ABOVE, largest first, as [(violation, family)]; None otherwise."""
    within = result.status.startswith("iteration limit") and (
        result.info.get("max_violation", np.inf) <= tol
    )
    if result.success or within:
        return None
    iterate = solution_vector_to_plan(form, result.z)
    violations = check_plan(iterate, form.spec)
    worst = sorted(((v, k) for k, v in violations.items() if v > REPORT_ABOVE), reverse=True)
    return iterate, worst


def report_failures(result, failures: list[dict], describe, summary_json=None) -> None:
    """Prints the run's end and one `describe(failure)` line per failed solve, the count
    of each largest family, and writes them to `summary_json` when given."""
    first = collections.Counter(next(iter(f["families"]), "none") for f in failures)
    print(f"{result.termination}: {result.mpc_failures} MPC failures, {result.replans} re-plans")
    for f in failures:
        print(describe(f))
    print("largest family per failed period:", dict(first))
    if summary_json:
        write_json(
            summary_json,
            {"termination": result.termination, "failures": failures, "largest": dict(first)},
        )


def failure_parser(doc: str) -> argparse.ArgumentParser:
    """The arguments of a failure probe: the scenario and the JSON summary."""
    parser = argparse.ArgumentParser(
        description=doc, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario_file", required=True)
    parser.add_argument("--scenario_name", default=None)
    parser.add_argument("--scenario_text", default="{}")
    parser.add_argument("--summary_json", default=None, help="write the failures as JSON")
    return parser


def main() -> None:
    args = failure_parser(__doc__).parse_args()
    scenario = load_scenario(args.scenario_file, args.scenario_name, args.scenario_text)
    plan = plan_long_term(scenario).plan
    tol = scenario.mpc.accept_violation
    failures = []
    real_solve = mpc_module.solve

    def logged(form, config, **kwargs):
        result = real_solve(form, config, **kwargs)
        failed = failed_iterate(form, result, tol)
        if failed is not None:
            spec = form.spec
            worst = failed[1]
            failures.append(
                {
                    "status": result.status,
                    "com_position": spec.initial_position.round(3).tolist(),
                    "com_velocity": spec.initial_velocity.round(3).tolist(),
                    "foothold_fixed": spec.fixed_first_foothold is not None,
                    "families": {k: float(v) for v, k in worst},
                }
            )
        return result

    mpc_module.solve = logged
    try:
        result = run(scenario, plan, progress=False)
    finally:
        mpc_module.solve = real_solve

    def describe(f):
        families = ", ".join(f"{k} {v:.3g}" for k, v in f["families"].items())
        return (
            f"  c {f['com_position']} v {f['com_velocity']}"
            f" fixed={f['foothold_fixed']}: {families or 'none beyond ' + str(REPORT_ABOVE)}"
        )

    report_failures(result, failures, describe, args.summary_json)


if __name__ == "__main__":
    main()
