"""Which knots of Eq. (8)'s CoM height band [h_min, h_max] an MPC period violates around
a short planned flight under full physics (issue 12, step_emergent's emergent hops):
runs the scenario as benchmarks/jump_diagnosis.py does (the closed loop's plan,
`simulation.closed_loop_timing`) and prints, for every MPC period from `--from` to
`--to` (s): its clock, status, the measured CoM height and v_z, the horizon's Eq. (8)
h_min on its first stance (`ProblemSpec.first_step_height_min`, None: the robot's), and
per stance knot of the period's last iterate whose c_z - p_z is outside [h_min - 1 mm,
h_max + 1 mm] (or, with `--all`, every stance knot of the first two stances): knot,
step, c_z - p_z, the bounds; then the footholds' (x, z).

  PYTHONPATH=$PWD python benchmarks/hop_rows_probe.py --scenario step_emergent \
      --duration 2.72 --from 2.45 --to 2.70 [--scenario_text "{mpc: {...}}"] [--all]
"""

from __future__ import annotations

import numpy as np
from jump_diagnosis import diagnosis_case, diagnosis_parser, record_with_mpc_solve

from drake_locomotion.planning.height_rows import height_mins_eq8
from drake_locomotion.reactive import mpc as mpc_module


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 2.72, gains=False)
    parser.add_argument("--from", dest="start", type=float, default=2.45)
    parser.add_argument("--to", dest="end", type=float, default=2.70)
    parser.add_argument("--all", action="store_true")
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    original, inner = mpc_module.Mpc.solve, mpc_module.solve
    captured = {}

    def capturing(form, *a, **k):
        out = inner(form, *a, **k)
        captured["form"], captured["result"] = form, out
        return out

    def wrapped(self, state, c0, v0, dv, tau, t=0.0, halt=False, solver=None):
        captured.clear()
        mpc_module.solve = capturing
        try:
            new_state, sol = original(self, state, c0, v0, dv, tau, t=t, halt=halt, solver=solver)
        finally:
            mpc_module.solve = inner
        if not (args.start - 1e-6 <= t <= args.end + 1e-6) or "form" not in captured:
            return new_state, sol
        form, res = captured["form"], captured["result"]
        x, spec = form.x, form.spec
        z = np.asarray(res.z, dtype=float)
        c = z[: x.c.size].reshape(-1, 3)
        p = z[x.ip(0, 0) : x.ip(0, 0) + 3 * x.num_steps].reshape(-1, 3)
        knots = x.stance_knots()
        lows = height_mins_eq8(spec, [j for _k, j in knots])
        high = spec.robot.com_height_max
        print(
            f"{t:.2f} step {state.step}/{state.sample_in_step} ok {int(sol.success)}"
            f" {sol.status[:60]} | c_z {c0[2]:.3f} v_z {v0[2]:+.2f}"
            f" | first h_min {spec.first_step_height_min}"
            f" | sos {np.asarray(spec.schedule.step_of_sample).tolist()}"
        )
        first_two = {j for _k, j in knots[:1]} | {j for _k, j in knots if j <= knots[0][1] + 1}
        for (k, j), low in zip(knots, lows):
            h = c[k, 2] - p[j, 2]
            out = h < low - 1e-3 or h > high + 1e-3
            if out or (args.all and j in first_two):
                print(
                    f"   knot {k:2d} step {j} c_z - p_z {h:.4f} in [{low:.3f}, {high:.3f}]"
                    + (" VIOLATED" if out else "")
                )
        print("   footholds (x, z) " + " ".join(f"({q[0]:.3f},{q[2]:.3f})" for q in p))
        return new_state, sol

    log = record_with_mpc_solve(scenario, plan, args.duration, wrapped)
    print(log["fell"] or f"no fall in {args.duration} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
