"""Where a lateral CoM acceleration nobody commanded comes from under full physics:
one multibody run of a case of benchmarks/multibody_scenarios.py (the reactive loop,
as benchmarks/jump_diagnosis.py builds it), with every control tick of the whole-body
controller recorded in a window [--from, --to] and the lateral force (the plan's
heading is +x here, so lateral = world y) traced through the controller's stages:

  m c̈_d   the MPC horizon's feed-forward (m times the sampled c̈_d, minus gravity),
  PD      the CoM feedback m (K_p (c_d - c) + K_d (ċ_d - ċ)),
  proj    what Eq. (13)'s projection onto the plane through the two stance feet and the
          true CoM changed (asked - wanted),
  qp      what the stance QP's resultant missed of what it was asked,
  plant   the contact forces the plant applied less the QP's resultant (a leg that
          does not deliver its Jᵀ force: slip, dynamics, torque clip),
  m c̈     the measured lateral force, m times the finite-difference CoM acceleration.

Per bin of --bin seconds it prints those means [N], the stance feet, the stance feet's
largest slip speed [mm/s], the largest friction use |f_t| / (μ f_n) of the plant's
contact forces, the largest |u| / limit of a stance and of a swing joint, the torso
roll [deg], the true CoM's lateral offset from the support line and the CoP's (where
the wanted and the asked force's line through the CoM meets the ground) [mm], the
smallest knee angle (its limit -2.6 rad) and the hip-foot distance of the stance legs
as a fraction of the straight leg, and the swing feet's lowest gap to the ground [mm].
A diagnosis tool: nothing is asserted.

Example:
  python benchmarks/slide_probe.py --scenario duck_under --duration 4.2 --from 3.3
  python benchmarks/slide_probe.py --scenario duck_under --duration 4.2 --from 3.3 \
      --gains stance_slip_kd=0
"""

from __future__ import annotations

import numpy as np
from jump_diagnosis import (
    _contact_forces,
    diagnosis_case,
    diagnosis_parser,
    gains_from_text,
    simulator,
)

from drake_locomotion.control import horizon as horizon_module
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.systems import quadruped_controller as qc_module

GAP = 0.004


def _line_offset(p: np.ndarray, point: np.ndarray) -> float:
    """Signed horizontal distance of `point` from the line through the two points `p`
    (2, 3), left of the direction p_1 -> p_0 positive [m]."""
    d = p[0, :2] - p[1, :2]
    d = d / max(np.linalg.norm(d), 1e-9)
    r = point[:2] - p[1, :2]
    return float(d[0] * r[1] - d[1] * r[0])


def record(scenario, plan, duration: float, start: float, gains=None) -> dict:
    """Per control tick from `start`: the stages of the lateral force and the
    kinematics of the module docstring."""
    terrain, loop, sim, pc, cc, parts = simulator(scenario, plan, False, gains)
    plant, ctrl = loop.plant, loop.controller
    r = parts.description.foot_radius
    limits = ctrl.effort_limits
    mu = float(scenario.robot.friction_coefficient)
    m = ctrl.mass
    tick: dict = {}
    original_projection = qc_module.onto_support_line_plane_eq13
    original_qp = ctrl._solve_stance_qp
    original_sample = horizon_module.HorizonSchedule.sample

    def projection(f, p, c):
        out = original_projection(f, p, c)
        tick["wanted"], tick["asked_proj"] = np.array(f, dtype=float), out.copy()
        tick["line"] = (np.array(p, dtype=float), np.array(c, dtype=float))
        return out

    def solve_qp(f, M, legs, p_contact, normals, c, tau, split):
        tick["asked"] = np.array(f, dtype=float)
        tick.setdefault("wanted", np.array(f, dtype=float))
        tick["M"] = np.array(M, dtype=float)
        forces = original_qp(f, M, legs, p_contact, normals, c, tau, split)
        tick["qp"] = forces.sum(axis=0)
        tick["c"] = np.array(c, dtype=float)
        tick["p"] = np.array(p_contact, dtype=float)
        return forces

    def sample(self, k, t):
        out = original_sample(self, k, t)
        tick["a_d"] = np.array(out[2], dtype=float)
        return out

    qc_module.onto_support_line_plane_eq13 = projection
    ctrl._solve_stance_qp = solve_qp
    horizon_module.HorizonSchedule.sample = sample
    dt = scenario.simulation.multibody_time_step
    hips = [
        plant.GetJointByName(names[0], parts.model).child_body()
        for names in parts.description.leg_joints
    ]
    knees = [plant.GetJointByName(names[2], parts.model) for names in parts.description.leg_joints]
    rows = []
    sim.Initialize()
    t = 0.0
    try:
        while t < duration - 1e-9:
            tick.clear()
            t += dt
            sim.AdvanceTo(t)
            if t < start - 0.02:
                continue
            v = plant.CalcCenterOfMassTranslationalVelocityInWorld(pc)
            stance = cc.get_discrete_state(1).value().astype(bool).copy()
            real = _contact_forces(plant, pc, parts.feet)
            p_feet = np.array([plant.EvalBodyPoseInWorld(pc, f).translation() for f in parts.feet])
            v_feet = np.array(
                [plant.EvalBodySpatialVelocityInWorld(pc, f).translational() for f in parts.feet]
            )
            w_feet = np.array(
                [plant.EvalBodySpatialVelocityInWorld(pc, f).rotational() for f in parts.feet]
            )
            # The contact point's velocity: v_F + ω × (-r ẑ).
            slip = v_feet + np.cross(w_feet, np.array([0.0, 0.0, -r]))
            h_xyz = np.array([plant.EvalBodyPoseInWorld(pc, h).translation() for h in hips])
            gap = np.array([p[2] - r - float(terrain.height(p[0], p[1])) for p in p_feet.tolist()])
            knee = np.array([j.get_angle(pc) for j in knees])
            u = np.abs(ctrl.actuation_output.Eval(cc)) / limits
            X = plant.EvalBodyPoseInWorld(pc, parts.base)
            roll = float(np.arctan2(X.rotation().matrix()[2, 1], X.rotation().matrix()[2, 2]))
            fn = real[:, 2]
            ft = np.hypot(real[:, 0], real[:, 1])
            use = np.where(fn > 1.0, ft / np.maximum(mu * fn, 1e-9), 0.0)
            c_d, v_d = ctrl._last_reference
            c_true = plant.CalcCenterOfMassPositionInWorld(pc)
            c_pm = c_true + (0.0, 0.0, ctrl.com_height_offset)
            a_d = tick.get("a_d", np.zeros(3))
            kp, kd = ctrl._com_kp, ctrl._com_kd
            row = dict(
                t=t,
                v=v,
                stance=stance,
                real=real.sum(axis=0),
                ff=m * (a_d - np.asarray(GRAVITY)),
                pd=m * (kp * (c_d - c_pm) + kd * (v_d - v)),
                wanted=tick.get("wanted", np.full(3, np.nan)),
                asked=tick.get("asked", np.full(3, np.nan)),
                qp=tick.get("qp", np.full(3, np.nan)),
                M=tick.get("M", np.full(3, np.nan)),
                slip=float(np.max(np.hypot(slip[stance, 0], slip[stance, 1]), initial=0.0)),
                use=float(use[stance].max(initial=0.0)),
                u_st=float(u.reshape(4, 3)[stance].max(initial=0.0)),
                u_sw=float(u.reshape(4, 3)[~stance].max(initial=0.0)),
                roll=roll,
                knee=float(knee.min()),
                reach=float(
                    np.max(
                        np.linalg.norm(p_feet[stance] - h_xyz[stance], axis=1) / ctrl._leg_length,
                        initial=0.0,
                    )
                ),
                swing_gap=float(gap[~stance].min(initial=np.inf)),
                contact=(fn > 1.0),
                dy=float(c_pm[1] - c_d[1]),
                vy=float(v[1] - v_d[1]),
            )
            if "line" in tick and "p" in tick:
                p, c = tick["line"]
                row["com_off"] = _line_offset(p, c)
                z = float(p[:, 2].mean())
                for key, f, at in (
                    ("wanted", tick["wanted"], c),
                    ("asked", tick["asked"], c),
                    ("ff_pm", row["ff"], c + (0.0, 0.0, ctrl.com_height_offset)),
                ):
                    cop = at - f * ((at[2] - z) / f[2]) if f[2] > 1e-6 else at
                    row[f"cop_{key}"] = _line_offset(p, cop)
                row["h"] = float(c[2] - z)
            rows.append(row)
    finally:
        qc_module.onto_support_line_plane_eq13 = original_projection
        horizon_module.HorizonSchedule.sample = original_sample
    ts = np.array([row["t"] for row in rows])
    vs = np.array([row["v"] for row in rows])
    acc = np.gradient(vs, ts, axis=0)
    for row, a in zip(rows, acc):
        row["got"] = m * (a - np.asarray(GRAVITY))
    return {"rows": rows, "mass": m}


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 4.2)
    parser.add_argument("--from", dest="start", type=float, default=3.3)
    parser.add_argument("--bin", type=float, default=0.025, help="bin width [s]")
    parser.add_argument("--axis", type=int, default=1, help="0 x, 1 y, 2 z")
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    log = record(scenario, plan, args.duration, args.start, gains_from_text(args.gains))
    rows = [row for row in log["rows"] if row["t"] >= args.start - 1e-9]
    ax = args.axis
    print(
        "t | feet | v(ax) | dy,dvy vs ref | m c̈_d | PD | proj | qp miss | plant-qp | m c̈ |"
        " slip | cone | u st,sw | roll | com_off cop_want cop_ask cop_mpc [mm] h [m] | knee"
        " | reach | sw gap"
    )
    edges = np.arange(args.start, args.duration + 1e-9, args.bin)
    for t0 in edges:
        b = [row for row in rows if t0 <= row["t"] < t0 + args.bin - 1e-9]
        if not b:
            continue

        def mean(key, b=b):
            vals = np.array([row[key][ax] for row in b], dtype=float)
            return float(np.nanmean(vals)) if np.isfinite(vals).any() else float("nan")

        def avg(key, b=b):
            vals = [row[key] for row in b if key in row]
            return float(np.nanmean(vals)) if vals else float("nan")

        def peak(key, b=b):
            vals = [row[key] for row in b if key in row]
            return float(np.nanmax(vals)) if vals else float("nan")

        def swing_gap(b=b):
            gaps = [row["swing_gap"] for row in b if np.isfinite(row["swing_gap"])]
            return 1e3 * min(gaps) if gaps else float("nan")

        feet = "".join(
            "".join("1" if s else "0" for s in row["stance"]) + " " for row in (b[0], b[-1])
        )
        ff, pd = mean("ff"), mean("pd")
        wanted, asked, qp = mean("wanted"), mean("asked"), mean("qp")
        real, got = mean("real"), mean("got")
        print(
            f"{t0:.3f} | {feet}| {float(b[-1]['v'][ax]):+.3f} | {1e3 * avg('dy'):+.0f},"
            f"{1e3 * avg('vy'):+.0f} | {ff:+.1f} | {pd:+.1f} | {asked - wanted:+.1f} |"
            f" {qp - asked:+.1f} | {real - qp:+.1f} | {got:+.1f} | {1e3 * peak('slip'):.0f} |"
            f" {peak('use'):.2f} | {peak('u_st'):.2f},{peak('u_sw'):.2f} |"
            f" {np.degrees(avg('roll')):+.1f} | {1e3 * avg('com_off'):+.0f}"
            f" {1e3 * avg('cop_wanted'):+.0f} {1e3 * avg('cop_asked'):+.0f}"
            f" {1e3 * avg('cop_ff_pm'):+.0f} {avg('h'):.3f} |"
            f" {min(row['knee'] for row in b):.2f} | {peak('reach'):.2f} |"
            f" {swing_gap(b):+.0f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
