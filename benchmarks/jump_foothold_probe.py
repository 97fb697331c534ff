"""What the MPC plans at each touchdown of a jump under full physics, from the measured
state: runs the scenario as benchmarks/jump_diagnosis.py does and, at the first MPC
period of every stance after a flight whose foothold is fixed (the touchdown's, or the
one after it), re-solves that period to convergence (SQP, not real-time) and prints the
horizon's take-off velocity (x, y at its first aerial knot) and its foothold of the
stance, four ways:

- `fixed`: as the loop does, the foothold where the feet stand (Eq. 11);
- `free`: the foothold a decision again, as if the feet could still land anywhere (the
  landing foothold the MPC would pick from the measured touchdown state);
- `point feet`: fixed, with Eq. 13's mean row at w̄ = 0 in the horizon
  (`mpc.support_line.point_feet_in_flights`, the feet's true lever);
- `point feet, free`: both.

It answers whether a stance's lost forward speed is decided at touchdown (the fixed
foothold) or by the stance's own plan.

Example:
  python benchmarks/jump_foothold_probe.py --duration 2.9
"""

from __future__ import annotations

import dataclasses

import numpy as np
from jump_diagnosis import diagnosis_case, diagnosis_parser, record_with_mpc_solve

from drake_locomotion.reactive import mpc as mpc_module
from drake_locomotion.scenario.mpc_options import MpcSupportLine


def _takeoff(solution) -> np.ndarray | None:
    """(v_x, v_y) at the first aerial knot of a solved horizon, None without one."""
    if not solution.success:
        return None
    aerial = np.flatnonzero(solution.horizon.step_of_sample < 0)
    return None if aerial.size == 0 else solution.horizon.com_velocity[aerial[0], :2].copy()


def run(scenario, plan, duration, iterations=100):
    """Runs the loop with `Mpc.solve` wrapped; returns the probe rows."""
    rows = []
    original = mpc_module.Mpc.solve
    point = {}
    probed = set()

    def wrapped(self, state, c0, v0, dv, tau, t=0.0, halt=False, solver=None):
        new_state, sol = original(self, state, c0, v0, dv, tau, t=t, halt=halt, solver=solver)
        # The first period of a stance whose foothold is known (at a touchdown on the
        # clock the MPC still picks it, and the feet's is measured one period later).
        if state.sample_in_step > 1 or state.step in probed or state.foothold is None:
            return new_state, sol
        if state.step == 0:
            return new_state, sol
        probed.add(state.step)
        sqp = dataclasses.replace(
            self.solver.sqp, real_time=False, max_iterations=iterations, hessian="augmented"
        )
        converged = dataclasses.replace(self.solver, sqp=sqp)
        clean = dataclasses.replace(state, iterate=None, last_duals=None)
        free = dataclasses.replace(clean, foothold_measured=False, foothold=None)
        if "mpc" not in point:
            mpc = self.scenario.mpc
            line = dataclasses.replace(
                mpc.support_line, point_feet_in_flights=True, flight_mean_half_width=0.0
            )
            assert isinstance(line, MpcSupportLine)
            other = dataclasses.replace(
                self.scenario, mpc=dataclasses.replace(mpc, support_line=line)
            )
            point["mpc"] = mpc_module.Mpc(other, self.plan)
        row = dict(t=t, v=np.array(v0, dtype=float), foothold=np.array(state.foothold))
        for label, owner, s in (
            ("fixed", self, clean),
            ("free", self, free),
            ("point feet", point["mpc"], clean),
            ("point feet, free", point["mpc"], free),
        ):
            _s, probe = original(owner, s, c0, v0, dv, tau, t=t, solver=converged)
            row[label] = (
                probe.status,
                _takeoff(probe),
                None if probe.current_foothold is None else probe.current_foothold.copy(),
            )
        rows.append(row)
        return new_state, sol

    log = record_with_mpc_solve(scenario, plan, duration, wrapped)
    return rows, log


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 2.9, gains=False)
    parser.add_argument("--iterations", type=int, default=100)
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    rows, log = run(scenario, plan, args.duration, args.iterations)
    print(log["fell"] or f"no fall in {args.duration} s")
    print(
        "touchdown t | v_x, v_y at touchdown | foothold (measured) |"
        " per probe: take-off v_x, v_y; foothold - measured (x, y) [m]; status"
    )
    for r in rows:
        parts = []
        for label in ("fixed", "free", "point feet", "point feet, free"):
            status, to, p = r[label]
            tv = "-" if to is None else f"{to[0]:+.2f}, {to[1]:+.2f}"
            dp = (
                "-"
                if p is None
                else f"{p[0] - r['foothold'][0]:+.3f}, {p[1] - r['foothold'][1]:+.3f}"
            )
            parts.append(f"{label}: {tv}; {dp}; {status[:30]}")
        print(
            f"{r['t']:.2f} | {r['v'][0]:+.2f}, {r['v'][1]:+.2f} |"
            f" {np.round(r['foothold'][:2], 3).tolist()} | " + " | ".join(parts)
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
