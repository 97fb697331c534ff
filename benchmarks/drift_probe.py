"""Where a lateral drift under full physics comes from and whether the MPC plans it
on: runs a case of benchmarks/multibody_scenarios.py as benchmarks/jump_diagnosis.py
does and prints, for every MPC period from `--from` on, the clock, whether it was
applied and halted, the measured CoM's lateral offset from the long-term plan and its
velocity (both in the plan's heading frame, lateral = left of the heading), the vector
field's desired lateral velocity at the first and last horizon sample, the applied
lateral c̈, the horizon's end lateral velocity, its lateral divergent component of
motion ξ = c + ċ/ω (ω = sqrt(g / h), h the nominal CoM height) less the last
foothold's, the lateral steps between the horizon's footholds, and the torso's roll.
A diagnosis tool: nothing is asserted.

Example:
  python benchmarks/drift_probe.py --scenario duck_under --duration 8 --from 4.5
  python benchmarks/drift_probe.py --scenario duck_under --duration 8 --from 4.5 \
      --scenario_text "{mpc: {capture_weight: 50}}"
"""

from __future__ import annotations

import numpy as np
from jump_diagnosis import diagnosis_case, diagnosis_parser, record_with_mpc_solve

from drake_locomotion.planning.costs import capture_offset_eq4
from drake_locomotion.point_mass import heading_frame
from drake_locomotion.reactive import mpc as mpc_module


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 8.0, gains=False)
    parser.add_argument("--from", dest="start", type=float, default=0.0)
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    com_height = scenario.robot.nominal_com_height
    rows = []
    original = mpc_module.Mpc.solve

    def wrapped(self, state, c0, v0, dv, tau, t=0.0, halt=False, solver=None):
        new_state, sol = original(self, state, c0, v0, dv, tau, t=t, halt=halt, solver=solver)
        heading = float(self.plan.headings[min(state.plan_step, len(self.plan.headings) - 1)])
        _e_f, e_l = heading_frame(heading)
        plan_c = self.plan.sample(min(float(tau), self.plan.duration))[0]
        dv = np.atleast_2d(np.asarray(dv, dtype=float))
        row = dict(
            t=t,
            clock=f"{state.step}/{state.sample_in_step}",
            ok=sol.success,
            halt=halt,
            dy=float(e_l @ (np.asarray(c0)[:2] - plan_c[:2])),
            vy=float(e_l @ np.asarray(v0)[:2]),
            ref=(float(e_l @ dv[0, :2]), float(e_l @ dv[-1, :2])),
            ay=float(e_l @ np.asarray(sol.acceleration)[:2]),
            az=float(sol.acceleration[2]),
        )
        if sol.success and sol.horizon is not None:
            h = sol.horizon
            ve = float(e_l @ h.com_velocity[-1, :2])
            p = h.footholds
            row.update(
                vend=ve,
                xi=capture_offset_eq4(h, heading, com_height),
                steps=[float(e_l @ (p[i + 1, :2] - p[i, :2])) for i in range(len(p) - 1)],
            )
        rows.append(row)
        return new_state, sol

    log = record_with_mpc_solve(scenario, plan, args.duration, wrapped)
    print(log["fell"] or f"no fall in {args.duration} s")
    times, rpy = log["t"], np.degrees(log["rpy"])
    print("t | clock | ok | halt | dy | vy | ref0,refN | ay | az | vy_end | xi-p | steps | roll")
    for r in rows:
        if r["t"] < args.start:
            continue
        k = min(int(np.searchsorted(times, r["t"])), len(times) - 1)
        tail = (
            f"{r['vend']:+.2f} | {r['xi']:+.3f} | " + ",".join(f"{s:+.3f}" for s in r["steps"])
            if "vend" in r
            else "- | - | -"
        )
        print(
            f"{r['t']:.2f} | {r['clock']} | {int(r['ok'])} | {int(r['halt'])} |"
            f" {r['dy']:+.3f} | {r['vy']:+.2f} | {r['ref'][0]:+.2f},{r['ref'][1]:+.2f} |"
            f" {r['ay']:+.2f} | {r['az']:+.2f} | {tail} | {rpy[k, 0]:+.1f}"
        )
    failed = sum(not r["ok"] for r in rows)
    print(f"failed periods: {failed}")
    if len(log["c"]):
        error = np.hypot(*(np.asarray(log["c"][-1])[:2] - scenario.task.target[:2]))
        print(f"CoM to the target at the end: {error:.3f} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
