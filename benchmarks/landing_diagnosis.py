"""Per-landing diagnosis of a jump under full physics: runs the scenario's reactive loop
on the multibody robot (as benchmarks/jump_diagnosis.py does) and prints, per landing
(the first tick after a planned flight with a foot on the ground), over the first
`--window` seconds after touchdown:

- the CoM force the controller wanted, f_w = m (c̈_d - g + K_p e + K_d ė) (before the
  support-line projection), the force it asked the stance QP for (after Eq. 13's
  projection on two feet), the QP's resultant, and the force the robot got,
  m c̈ - m g with c̈ the measured CoM acceleration (finite differences of the plant's
  CoM velocity), each averaged over the window [N];
- the share of ticks with fewer than two stance feet, with a joint at its
  effort limit, and with a stance foot's force on its friction pyramid's edge;
- the same forces in the window before each take-off, and the lateral velocity there;
- the lateral velocity at touchdown and at the window's end against the plan's at
  the same times, and the MPC's failed periods.

Examples:
  python benchmarks/landing_diagnosis.py --scenario jump_slope --duration 3.9
"""

from __future__ import annotations

import numpy as np
from jump_diagnosis import diagnosis_case, diagnosis_parser, gains_from_text, simulator

from drake_locomotion.gait import aerial_spans
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.systems import quadruped_controller as qc_module

GAP = 0.004


def record(scenario, plan, duration, gains=None) -> dict:
    """Per plant step: t, CoM velocity, feet gaps, the controller's stance, the wanted
    force (pre-projection), the QP's asked and returned resultants, saturation, and
    whether any stance force sits on its friction pyramid's edge."""
    terrain, loop, sim, pc, cc, parts = simulator(scenario, plan, False, gains)
    context = sim.get_mutable_context()
    plant, ctrl = loop.plant, loop.controller
    r = parts.description.foot_radius
    limits = ctrl.effort_limits
    mu = float(scenario.robot.friction_coefficient) * ctrl._gains.friction_margin
    tick = {"wanted": np.zeros(3), "asked": np.zeros(3), "got": np.zeros(3), "edge": False}
    original_projection = qc_module.onto_support_line_plane_eq13

    def projection(f, p, c):
        tick["wanted"] = np.array(f, dtype=float)
        return original_projection(f, p, c)

    original_qp = ctrl._solve_stance_qp

    def solve_qp(f, M, legs, p_contact, normals, c, tau, split):
        if len(legs) != 2:
            tick["wanted"] = np.array(f, dtype=float)
        tick["asked"] = np.array(f, dtype=float)
        forces = original_qp(f, M, legs, p_contact, normals, c, tau, split)
        tick["got"] = forces.sum(axis=0)
        edge = False
        for fi, n in zip(forces, normals):
            fn = float(fi @ n)
            ft = fi - fn * n
            edge |= float(np.abs(ft).max()) > 0.98 * mu * fn
        tick["edge"] = edge
        return forces

    qc_module.onto_support_line_plane_eq13 = projection
    ctrl._solve_stance_qp = solve_qp
    dt = scenario.simulation.multibody_time_step
    keys = ("t", "v", "gap", "stance", "wanted", "asked", "qp", "sat", "edge")
    log = {k: [] for k in keys}
    sim.Initialize()
    t, fell = 0.0, ""
    try:
        while t < duration - 1e-9:
            for k in ("wanted", "asked", "got"):
                tick[k] = np.full(3, np.nan)
            tick["edge"] = False
            t += dt
            sim.AdvanceTo(t)
            v = plant.CalcCenterOfMassTranslationalVelocityInWorld(pc)
            gap = np.zeros(4)
            for i, foot in enumerate(parts.feet):
                p = plant.EvalBodyPoseInWorld(pc, foot).translation()
                gap[i] = p[2] - r - float(terrain.height(p[0], p[1]))
            log["t"].append(t)
            log["v"].append(v)
            log["gap"].append(gap)
            log["stance"].append(cc.get_discrete_state(1).value().copy())
            log["wanted"].append(tick["wanted"].copy())
            log["asked"].append(tick["asked"].copy())
            log["qp"].append(tick["got"].copy())
            log["edge"].append(tick["edge"])
            u = np.abs(ctrl.actuation_output.Eval(cc)) / limits
            log["sat"].append(float(u.max()))
            torso = plant.EvalBodyPoseInWorld(pc, parts.base).translation()
            if torso[2] - float(terrain.height(torso[0], torso[1])) < 0.3:
                fell = f"fell at {t:.3f}"
                break
    finally:
        qc_module.onto_support_line_plane_eq13 = original_projection
    out = {k: np.array(val) for k, val in log.items()}
    out["fell"] = fell
    out["mass"] = ctrl.mass
    mpc = loop.mpc
    out["mpc_failures"] = np.array(mpc.get_stats(mpc.GetMyContextFromRoot(context)).failure_times)
    return out


def landings(plan, log, window: float) -> list[dict]:
    """Per planned flight whose touchdown the run reached: the window's figures."""
    t = log["t"]
    on = log["gap"] < GAP
    m = float(log["mass"])
    # The force the robot got: m (c̈ - g), c̈ by central differences of v.
    acc = np.gradient(log["v"], t, axis=0)
    got = m * (acc - GRAVITY)
    rows = []
    for k0, k1 in aerial_spans(plan.step_of_sample):
        tp0, tp1 = float(plan.times[k0]), float(plan.times[min(k1, len(plan.times) - 1)])
        air = np.where((t > tp0) & ~on.any(axis=1))[0]
        if not air.size:
            break
        after = np.where((t > t[air[0]]) & on.any(axis=1))[0]
        if not after.size:
            break
        i0 = after[0]
        pre = (t > t[air[0]] - window) & (t < t[air[0]])
        w = (t >= t[i0]) & (t < t[i0] + window)
        i1 = int(np.where(w)[0][-1])
        n_st = log["stance"][w].sum(axis=1)
        planned_v0 = plan.sample(min(t[i0], plan.duration))[1]
        planned_v1 = plan.sample(min(t[i1], plan.duration))[1]
        rows.append(
            dict(
                plan_td=tp1,
                td=float(t[i0]),
                feet=[int(j) for j in np.where(on[i0])[0]],
                wanted=np.nanmean(log["wanted"][w], axis=0),
                asked=np.nanmean(log["asked"][w], axis=0),
                qp=np.nanmean(log["qp"][w], axis=0),
                got=got[w].mean(axis=0),
                short=float((n_st < 2).mean()),
                sat=float((log["sat"][w] > 0.999).mean()),
                edge=float(log["edge"][w].mean()),
                vy0=float(log["v"][i0, 1]),
                vy1=float(log["v"][i1, 1]),
                plan_vy0=float(planned_v0[1]),
                plan_vy1=float(planned_v1[1]),
                to=float(t[air[0]]),
                to_wanted=np.nanmean(log["wanted"][pre], axis=0),
                to_asked=np.nanmean(log["asked"][pre], axis=0),
                to_got=got[pre].mean(axis=0),
                to_vy=float(log["v"][air[0], 1]),
            )
        )
    return rows


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 3.9)
    parser.add_argument("--window", type=float, default=0.1, help="after touchdown [s]")
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    gains = gains_from_text(args.gains)
    log = record(scenario, plan, args.duration, gains)
    print(log["fell"] or f"no fall in {args.duration} s")
    print("MPC failures at", np.round(log["mpc_failures"], 2).tolist())
    print(
        "landing | td (plan) | feet | y-force [N]: wanted / asked QP / QP out / got"
        " | x-force got-wanted | z-force got-wanted | <2 feet | sat | cone edge"
        " | v_y td (plan) -> end (plan)"
    )
    rows = landings(plan, log, args.window)
    print(
        "take-off | t | y-force [N] in the window before it: wanted / asked QP / got"
        " | x-force got-wanted | z-force got-wanted | v_y at take-off"
    )
    for i, r in enumerate(rows):
        print(
            f"{i} | {r['to']:.3f} | {r['to_wanted'][1]:+.1f} / {r['to_asked'][1]:+.1f} /"
            f" {r['to_got'][1]:+.1f} | {r['to_got'][0] - r['to_wanted'][0]:+.1f} |"
            f" {r['to_got'][2] - r['to_wanted'][2]:+.1f} | {r['to_vy']:+.3f}"
        )
    for i, r in enumerate(rows):
        print(
            f"{i} | {r['td']:.3f} ({r['plan_td']:.3f}) | {r['feet']} |"
            f" {r['wanted'][1]:+.1f} / {r['asked'][1]:+.1f} / {r['qp'][1]:+.1f} /"
            f" {r['got'][1]:+.1f} | {r['got'][0] - r['wanted'][0]:+.1f} |"
            f" {r['got'][2] - r['wanted'][2]:+.1f} | {r['short']:.2f} | {r['sat']:.2f} |"
            f" {r['edge']:.2f} | {r['vy0']:+.3f} ({r['plan_vy0']:+.3f}) ->"
            f" {r['vy1']:+.3f} ({r['plan_vy1']:+.3f})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
