"""What happens from a shifted push to the fall: one multibody run of push_recovery at
`--scale` times the paper's pushes moved `--offset` [s] (benchmarks/push_shift_bench.py's
scenario), with every plant step logged as benchmarks/jump_diagnosis.py's `record` does
and every MPC period as benchmarks/drift_probe.py's wrapper does. From `--from` on it
prints, per bin of `--bin` seconds: the controller's stance feet (first and last tick of
the bin), which feet touch the ground in the plant, the CoM velocity, the torso's roll
and pitch [deg], the largest friction use |f_t| / (μ f_n) of the plant's contact forces
on a stance foot, the largest |u| / limit of a stance leg, the CoM acceleration asked
of the stance QP (its net force / m + g) against what the plant measured; then, per MPC
period in the window, the clock, success, halt, the applied c̈ and the horizon's next
footholds; and, per touchdown (a foot's plant contact starting), its time against the
schedule's and its landing point against the swing target's and the MPC foothold's.
A diagnosis tool: nothing is asserted.

Example:
  python benchmarks/push_phase_probe.py --scale 3 --offset -0.1 --duration 6.1 --from 4.3
"""

from __future__ import annotations

import argparse

import numpy as np
from jump_diagnosis import record
from push_shift_bench import shifted_scenario

from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.reactive import mpc as mpc_module
from drake_locomotion.systems import quadruped_controller as qc_module


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scale", type=float, default=3.0)
    parser.add_argument("--offset", type=float, default=-0.1)
    parser.add_argument("--duration", type=float, default=6.1)
    parser.add_argument("--from", dest="start", type=float, default=4.3)
    parser.add_argument("--bin", type=float, default=0.025)
    parser.add_argument("--scenario_text", default="{}")
    args = parser.parse_args(argv)
    scenario, plan = shifted_scenario(args.scale, args.offset, args.scenario_text)
    periods, targets = [], {}
    original_solve = mpc_module.Mpc.solve
    original_target = qc_module.QuadrupedController._swing_target

    def solve(self, state, c0, v0, dv, tau, t=0.0, halt=False, solver=None):
        new_state, sol = original_solve(self, state, c0, v0, dv, tau, t=t, halt=halt, solver=solver)
        row = dict(
            t=t,
            clock=f"{state.step}/{state.sample_in_step}",
            ok=bool(sol.success),
            halt=bool(halt),
            a=np.asarray(sol.acceleration, dtype=float).copy(),
            status=str(sol.status)[:60],
        )
        if sol.horizon is not None:
            row["p"] = np.asarray(sol.horizon.footholds, dtype=float)[:3, :2].copy()
        periods.append(row)
        return new_state, sol

    def swing_target(self, info, k, leg, t, t0, p0, shift):
        out = original_target(self, info, k, leg, t, t0, p0, shift)
        if info is not None:
            kn = int(self._swing_next[leg])
            end = info.foot[kn, leg] if kn >= 0 else info.final_foot[leg]
            t1 = info.t0 + kn * info.dt if kn >= 0 else info.t_end
            targets[leg] = (t, t1, end[:2] + shift[:2], np.array(shift[:2]))
            targets.setdefault("log", []).append((t, leg, t1, end[:2] + shift[:2], shift[:2]))
        return out

    mpc_module.Mpc.solve = solve
    qc_module.QuadrupedController._swing_target = swing_target
    try:
        log = record(scenario, plan, args.duration, playback=False)
    finally:
        mpc_module.Mpc.solve = original_solve
        qc_module.QuadrupedController._swing_target = original_target
    print(log["fell"] or f"no fall in {args.duration} s")
    t = log["t"]
    mu = float(scenario.robot.friction_coefficient)
    real, grf = log["real"], log["grf"]
    m = float(np.sum(grf[0][:, 2])) / 9.81 if np.sum(grf[0][:, 2]) > 0 else 1.0
    acc = np.gradient(log["v"], t, axis=0)
    print(f"pushes: {[(p.time_window, p.acceleration) for p in scenario.simulation.pushes]}")
    print(
        "t | stance(first,last) | contact | v | roll,pitch | cone | u_st | QP c̈ (x,y,z) |"
        " measured c̈ | ref err c (mm)"
    )
    for t0 in np.arange(args.start, t[-1] + 1e-9, args.bin):
        ix = np.nonzero((t >= t0) & (t < t0 + args.bin - 1e-9))[0]
        if not ix.size:
            continue
        st = log["stance"][ix].astype(bool)
        fn = real[ix, :, 2]
        ft = np.hypot(real[ix, :, 0], real[ix, :, 1])
        use = np.where(st & (fn > 1.0), ft / np.maximum(mu * fn, 1e-9), 0.0).max()
        sat = np.where(st, log["sat"][ix], 0.0).max()
        contact = (fn > 1.0).any(axis=0)
        a_qp = grf[ix].sum(axis=1).mean(axis=0) / m + np.asarray(GRAVITY)
        a_meas = acc[ix].mean(axis=0)
        rpy = np.degrees(log["rpy"][ix].mean(axis=0))
        err = 1e3 * (log["ref"][ix, :3] - log["c"][ix]).mean(axis=0)
        v = log["v"][ix[-1]]

        def feet(s):
            return "".join("1" if x else "0" for x in s)

        print(
            f"{t0:.3f} | {feet(st[0])},{feet(st[-1])} | {feet(contact)} |"
            f" {v[0]:+.2f},{v[1]:+.2f},{v[2]:+.2f} | {rpy[0]:+.1f},{rpy[1]:+.1f} | {use:.2f} |"
            f" {sat:.2f} | {a_qp[0]:+.2f},{a_qp[1]:+.2f},{a_qp[2]:+.2f} |"
            f" {a_meas[0]:+.2f},{a_meas[1]:+.2f},{a_meas[2]:+.2f} |"
            f" {err[0]:+.0f},{err[1]:+.0f},{err[2]:+.0f}"
        )
    print("MPC periods: t | clock | ok | halt | applied c̈ | footholds 0..2 (x,y) | status")
    for r in periods:
        if r["t"] < args.start - 1e-9:
            continue
        p = " ".join(f"({x:.3f},{y:+.3f})" for x, y in r.get("p", np.zeros((0, 2))))
        a = r["a"]
        print(
            f"{r['t']:.3f} | {r['clock']} | {int(r['ok'])} | {int(r['halt'])} |"
            f" {a[0]:+.2f},{a[1]:+.2f},{a[2]:+.2f} | {p} | {'' if r['ok'] else r['status']}"
        )
    print("touchdowns: t | leg | scheduled t1 | landed (x,y) | target (x,y) | shift (x,y)")
    fn = real[:, :, 2] > 1.0
    tlog = targets.get("log", [])
    for leg in range(4):
        starts = np.nonzero(fn[1:, leg] & ~fn[:-1, leg])[0] + 1
        for i in starts:
            if t[i] < args.start:
                continue
            last = [e for e in tlog if e[1] == leg and e[0] <= t[i] + 1e-9]
            if not last:
                continue
            _tt, _leg, t1, p1, sh = last[-1]
            p = log["p"][i][leg]
            print(
                f"{t[i]:.3f} | {leg} | {t1:.3f} | ({p[0]:.3f},{p[1]:+.3f}) |"
                f" ({p1[0]:.3f},{p1[1]:+.3f}) | ({sh[0]:+.3f},{sh[1]:+.3f})"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
