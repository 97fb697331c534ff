"""Per-solve diagnosis of the MPC in a jump under full physics: runs the scenario as
benchmarks/jump_diagnosis.py does and prints, at every MPC period, the MPC's clock
(step/sample), the vector field's reference time τ and its lag t - τ, the measured CoM
x and velocity against the long-term plan's at t, the first reference velocity ṽ_0
against the plan's at τ, the applied c̈ against the plan's at τ, the stance foothold
relative to the CoM, and the horizon's planned take-off speed (the x velocity at the
first aerial knot of the horizon).

With `--windows W` (s), also per window of W seconds where the walk's lag comes from, in
x: the CoM's lag behind the plan at the same clock at the window's end, and over the
window the mean of v - v_plan(t) (what the lag grows by per second), split into
ṽ_0 - v_plan(t) (the vector field's reference, the plan's velocity at τ, against the
plan's at the clock) and v - ṽ_0 (the robot against its reference: the MPC's plan, which
the stance QP tracks); and the mean of the applied c̈ against the plan's at t.

With `--probe T`, the solve at time T is repeated to convergence (SQP, not real-time,
`--probe_iterations`) from the same MPC state, and again with the measured CoM
velocity replaced by `--probe_velocity vx,vy,vz`: what the program itself asks for
from that state, free of the real-time iteration.

Examples:
  python benchmarks/jump_mpc_diagnosis.py --scenario jump_slope --duration 3.2
  python benchmarks/jump_mpc_diagnosis.py --scenario step_transition --duration 2.5 \
      --windows 0.25
  python benchmarks/jump_mpc_diagnosis.py --duration 2.92 --probe 2.9 \
      --probe_velocity 0.278,0.0,-0.372
"""

from __future__ import annotations

import dataclasses

import numpy as np
from jump_diagnosis import diagnosis_case, diagnosis_parser, record_with_mpc_solve

from drake_locomotion.reactive import mpc as mpc_module


def _takeoff_speed(solution) -> float | None:
    """x velocity at the first aerial knot of a solution's horizon, None without one."""
    if not solution.success:
        return None
    aerial = np.flatnonzero(solution.horizon.step_of_sample < 0)
    if aerial.size == 0:
        return None
    return float(solution.horizon.com_velocity[aerial[0], 0])


def run(scenario, plan, duration, probe=None, probe_velocity=None, probe_iterations=100):
    """Runs the loop with `Mpc.solve` wrapped; returns (rows, probes, log)."""
    rows, probes = [], []
    original = mpc_module.Mpc.solve

    def wrapped(self, state, c0, v0, dv, tau, t=0.0, halt=False, solver=None):
        new_state, sol = original(self, state, c0, v0, dv, tau, t=t, halt=halt, solver=solver)
        p = self.plan
        plan_c, plan_v = p.sample(min(t, p.duration))[:2]
        tau_v, tau_a = p.sample(min(tau, p.duration))[1:3]
        foothold = state.foothold if sol.current_foothold is None else sol.current_foothold
        rows.append(
            dict(
                t=t,
                step=state.step,
                sample=state.sample_in_step,
                ok=sol.success,
                tau=float(tau),
                c=np.array(c0, dtype=float),
                v=np.array(v0, dtype=float),
                plan_c=plan_c,
                plan_v=plan_v,
                plan_a=p.sample(min(t, p.duration))[2],
                ref0=np.atleast_2d(dv)[0].copy(),
                tau_v=tau_v,
                acc=sol.acceleration.copy(),
                tau_a=tau_a,
                foothold=None if foothold is None else np.array(foothold, dtype=float),
                takeoff=_takeoff_speed(sol),
            )
        )
        if probe is not None and abs(t - probe) < 0.5 * self.dt:
            sqp = dataclasses.replace(
                self.solver.sqp, real_time=False, max_iterations=probe_iterations
            )
            converged = dataclasses.replace(
                self.solver, sqp=dataclasses.replace(sqp, hessian="augmented")
            )
            for label, v in (("measured", v0), ("replaced", probe_velocity)):
                if v is None:
                    continue
                _s, s2 = original(self, state, c0, np.asarray(v), dv, tau, t=t, solver=converged)
                probes.append((label, np.asarray(v), s2))
        return new_state, sol

    log = record_with_mpc_solve(scenario, plan, duration, wrapped)
    return rows, probes, log


def lag_windows(rows, width: float) -> list[tuple]:
    """Per window of `width` [s]: (end time, plan x - c_x at the last period, and the
    means over its periods of v - v_plan(t), ṽ_0 - v_plan(t), v - ṽ_0 and c̈ - c̈_plan(t),
    all in x)."""
    out = []
    t = np.array([r["t"] for r in rows])
    for end in np.arange(width, t[-1] + 1e-9, width):
        sel = [r for r, ti in zip(rows, t) if end - width - 1e-9 < ti <= end - 1e-9]
        if not sel:
            continue
        last = sel[-1]

        def mean(f, sel=sel):
            return float(np.mean([f(r) for r in sel]))

        out.append(
            (
                float(end),
                float(last["plan_c"][0] - last["c"][0]),
                mean(lambda r: r["v"][0] - r["plan_v"][0]),
                mean(lambda r: r["ref0"][0] - r["plan_v"][0]),
                mean(lambda r: r["v"][0] - r["ref0"][0]),
                mean(lambda r: r["acc"][0] - r["plan_a"][0]),
            )
        )
    return out


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 3.2, gains=False)
    parser.add_argument("--probe", type=float, default=None, help="re-solve at this time [s]")
    parser.add_argument("--probe_velocity", default=None, help="vx,vy,vz for the probe")
    parser.add_argument("--probe_iterations", type=int, default=100)
    parser.add_argument("--windows", type=float, default=0.0, help="lag summary per W s")
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    velocity = (
        None if args.probe_velocity is None else [float(v) for v in args.probe_velocity.split(",")]
    )
    rows, probes, log = run(
        scenario, plan, args.duration, args.probe, velocity, args.probe_iterations
    )
    print(log["fell"] or f"no fall in {args.duration} s")
    print(
        "t | clock | ok | tau (lag) | c_x (plan) | v_x, v_y (plan v_x) | ref_x (plan v_x at tau)"
        " | a_x, a_z (plan at tau) | foothold - c (x, y) | horizon take-off v_x"
    )
    for r in rows:
        f = r["foothold"]
        rel = "-" if f is None else f"{f[0] - r['c'][0]:+.3f},{f[1] - r['c'][1]:+.3f}"
        to = "-" if r["takeoff"] is None else f"{r['takeoff']:.2f}"
        print(
            f"{r['t']:.2f} | {r['step']}/{r['sample']} | {int(r['ok'])} |"
            f" {r['tau']:.2f} ({r['t'] - r['tau']:+.2f}) | {r['c'][0]:.3f} ({r['plan_c'][0]:.3f}) |"
            f" {r['v'][0]:.2f}, {r['v'][1]:+.2f} ({r['plan_v'][0]:.2f}) |"
            f" {r['ref0'][0]:.2f} ({r['tau_v'][0]:.2f}) |"
            f" {r['acc'][0]:+.2f}, {r['acc'][2]:+.2f}"
            f" ({r['tau_a'][0]:+.2f}, {r['tau_a'][2]:+.2f}) |"
            f" {rel} | {to}"
        )
    if args.windows > 0:
        print(
            "window end | plan x - c_x [m] | mean v - v_plan(t) | ref_0 - v_plan(t)"
            " | v - ref_0 | a - a_plan(t) (x, m/s and m/s²)"
        )
        for end, lag, dv, dref, dtrack, da in lag_windows(rows, args.windows):
            print(f"{end:.2f} | {lag:+.3f} | {dv:+.3f} | {dref:+.3f} | {dtrack:+.3f} | {da:+.2f}")
    for label, v, sol in probes:
        print(
            f"probe at {args.probe} ({label} velocity {np.round(v, 3).tolist()}): {sol.status};"
            f" horizon take-off v_x {_takeoff_speed(sol)}"
        )
        if sol.success:
            print("  horizon v_x", np.round(sol.horizon.com_velocity[:, 0], 2).tolist())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
