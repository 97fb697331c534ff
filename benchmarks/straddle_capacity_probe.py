"""Whether a take-off stance can give the push the plan (and the MPC) ask of it, under
full physics (issue 12): a capacity check of the stance before flight N (`--flight`,
default 1: step_transition's second take-off, from the pair straddling the step's
edge). Runs the scenario as benchmarks/jump_diagnosis.py does, keeps every tick's
stance-QP inputs (the feet's contact points, terrain normals, the contact points'
Jacobians on their legs' joints at the measured posture, the legs' gravity
compensation b, the effort limits) and, per 50 ms window back from the run's take-off
(the plan's windows back from its own take-off knot), solves linear programs over the
stance feet's forces f_i:

    max a_z  s.t.  Σ f_i = m (c̈_x, c̈_y, a_z + g)                (c̈_xy asked)
                   e_k · Σ (p_i - c) × f_i = 0, e_k ⊥ the feet's line (two feet)
                   |f_i,t| <= μ f_i·n_i  (the cone, a 16-sided inscribed polygon)
                   -u_max <= b_i - J_iᵀ f_i <= u_max              (torque limits)

The two moment rows are the moment two point feet can control (about the line through
them every force has the same moment): without them the torso pitches/rolls about the
cross axis. Printed per window: the plan's and the MPC's c̈ (x, z), the QP's asked and
given Σf_z and the plant's, the capacity a_z,max with both rows ("split"), with the
moment free ("free"), and with the split rows but only friction or only the torque
limits, the front/hind f_z at the split optimum and the stance joints within 1 % of
their limit there, the stance legs' reach (|hip - foot| / L) and knee angles, the roll
and the torso's pitch (nose-up < 0; `straddle_pitch_time`'s target -9.7°). "needs"
marks a window whose plan c̈_z is beyond the split capacity.

  PYTHONPATH=$PWD python benchmarks/straddle_capacity_probe.py --scenario \
      step_transition --duration 3.2 --scenario_text \
      "{simulation: {landing_gap_pair_only: true, landing_gap_timed: true}}"
"""

from __future__ import annotations

import jump_diagnosis
import numpy as np
from jump_diagnosis import (
    GAP,
    diagnosis_case,
    diagnosis_parser,
    flown_flights,
    planned_flights,
)
from scipy.optimize import linprog

from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.reactive import mpc as mpc_module
from drake_locomotion.systems.quadruped_controller import QuadrupedController

WINDOW = 0.05  # [s], one MPC sample
JOINTS = ("hip_aa", "hip_fe", "knee")
LEGS = ("FL", "FR", "HL", "HR")
SIDES = 16  # the friction cone's inscribed polygon


def _cone_rows(normal: np.ndarray, mu: float) -> np.ndarray:
    """(SIDES, 3) rows a with a·f <= 0 inside the cone's inscribed polygon."""
    n = normal / np.linalg.norm(normal)
    t1 = np.cross(n, [0.0, 1.0, 0.0])
    if np.linalg.norm(t1) < 1e-6:
        t1 = np.cross(n, [1.0, 0.0, 0.0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    th = 2 * np.pi * np.arange(SIDES) / SIDES
    d = np.cos(th)[:, None] * t1 + np.sin(th)[:, None] * t2
    return d - mu * np.cos(np.pi / SIDES) * n


def max_vertical_acceleration(
    tick: dict, a_xy, *, split=True, friction=True, torque=True, mu=None
) -> dict:
    """The LP of the module docstring on one tick's stance (`tick`: points, normals, c,
    jac (n, 3, 3), bias (n, 3), effort (n, 3), mu, mass); `a_xy` the asked horizontal
    c̈ [m/s²]. Returns a_z (nan when infeasible), the forces and the joints' |u|/u_max."""
    p, normals, c = tick["points"], tick["normals"], tick["c"]
    n = len(p)
    m, g = tick["mass"], -GRAVITY[2]
    mu = tick["mu"] if mu is None else mu
    nv = 3 * n + 1
    A_eq, b_eq = [], []
    for k in range(3):
        row = np.zeros(nv)
        row[k : 3 * n : 3] = 1.0
        if k == 2:
            row[-1] = -m
        A_eq.append(row)
        b_eq.append(m * a_xy[k] if k < 2 else m * g)
    if split and n == 2:
        u = p[1] - p[0]
        u /= np.linalg.norm(u)
        e1 = np.cross(u, [0.0, 0.0, 1.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(u, e1)
        for e in (e1, e2):
            row = np.zeros(nv)
            for i in range(n):
                row[3 * i : 3 * i + 3] = np.cross(e, p[i] - c)
            A_eq.append(row)
            b_eq.append(0.0)
    A_ub, b_ub = [], []
    for i in range(n):
        rows = _cone_rows(normals[i], mu) if friction else np.empty((0, 3))
        rows = np.vstack([rows, -normals[i]])  # f·n >= 0
        for r in rows:
            row = np.zeros(nv)
            row[3 * i : 3 * i + 3] = r
            A_ub.append(row)
            b_ub.append(0.0)
        if torque:
            J, b, lim = tick["jac"][i], tick["bias"][i], tick["effort"][i]
            for j in range(J.shape[1]):
                row = np.zeros(nv)
                row[3 * i : 3 * i + 3] = J[:, j]
                A_ub.append(row.copy())
                b_ub.append(lim[j] + b[j])  # b - Jᵀf >= -u_max
                A_ub.append(-row)
                b_ub.append(lim[j] - b[j])  # b - Jᵀf <= u_max
    cost = np.zeros(nv)
    cost[-1] = -1.0
    res = linprog(
        cost,
        A_ub=np.array(A_ub),
        b_ub=np.array(b_ub),
        A_eq=np.array(A_eq),
        b_eq=np.array(b_eq),
        bounds=[(None, None)] * 3 * n + [(-50.0, 200.0)],
        method="highs",
    )
    if res.status != 0:
        return {"a_z": np.nan, "forces": None, "u": None}
    f = res.x[: 3 * n].reshape(n, 3)
    u = np.array(
        [np.abs(tick["bias"][i] - tick["jac"][i].T @ f[i]) / tick["effort"][i] for i in range(n)]
    )
    return {"a_z": float(res.x[-1]), "forces": f, "u": u}


def _record(scenario, plan, duration):
    """jump_diagnosis.record with each tick's stance-QP inputs and the MPC's applied c̈
    kept: (log, ticks aligned with log["t"] (None in a flight), applied [(t, c̈)])."""
    state = {"last": None}
    ticks, applied = [], []
    original_qp = QuadrupedController._solve_stance_qp
    original_forces = jump_diagnosis._contact_forces
    original_solve = mpc_module.Mpc.solve

    def qp(self, f, M, legs, p_contact, normals, c, tau, split):
        out = original_qp(self, f, M, legs, p_contact, normals, c, tau, split)
        cols = self._leg_v[legs]
        rows = self._leg_rows[legs][:, :, None]
        J_F, J_w = self._J[rows, cols[:, None, :]], self._J_w[rows, cols[:, None, :]]
        n_x = np.array([jump_diagnosis_skew(n) for n in normals])
        state["last"] = {
            "legs": list(legs),
            "f": np.array(f, dtype=float),
            "M": np.array(M, dtype=float),
            "points": np.array(p_contact, dtype=float),
            "normals": np.array(normals, dtype=float),
            "c": np.array(c, dtype=float),
            "jac": J_F + self._foot_radius * (n_x @ J_w),
            "bias": np.array(tau[cols], dtype=float),
            "effort": np.array(self._effort_v[cols], dtype=float),
            "mu": self._mu,
            "mass": self._mass,
            "out": np.array(out, dtype=float),
            # The legs' knee angles (a revolute joint's q index is its v index + 1
            # behind the floating base's quaternion).
            "knee": {
                leg: float(self._plant.GetPositions(self._context)[self._leg_v[leg][2] + 1])
                for leg in legs
            },
        }
        return out

    def forces(plant, pc, feet):
        ticks.append(state["last"])
        state["last"] = None
        return original_forces(plant, pc, feet)

    def solve(self, mpc_state, c0, v0, dv, tau, t=0.0, halt=False, solver=None):
        new_state, sol = original_solve(
            self, mpc_state, c0, v0, dv, tau, t=t, halt=halt, solver=solver
        )
        applied.append((t, np.asarray(sol.acceleration, dtype=float).copy()))
        return new_state, sol

    QuadrupedController._solve_stance_qp = qp
    jump_diagnosis._contact_forces = forces
    mpc_module.Mpc.solve = solve
    try:
        log = jump_diagnosis.record(scenario, plan, duration, playback=False)
    finally:
        QuadrupedController._solve_stance_qp = original_qp
        jump_diagnosis._contact_forces = original_forces
        mpc_module.Mpc.solve = original_solve
    # A controller tick longer than the plant's step: carry the last inputs.
    for i in range(1, len(ticks)):
        if ticks[i] is None and ticks[i - 1] is not None and (log["gap"][i] < GAP).any():
            ticks[i] = ticks[i - 1]
    return log, ticks, applied


def jump_diagnosis_skew(r):
    """[r]×, the matrix of r × (.)."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _applied_at(applied, t: float) -> np.ndarray:
    times = [a[0] for a in applied]
    i = int(np.searchsorted(times, t + 1e-9)) - 1
    return applied[i][1] if i >= 0 else np.full(3, np.nan)


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 3.2, gains=False)
    parser.add_argument("--flight", type=int, default=1, help="the take-off to check")
    parser.add_argument("--windows", type=int, default=7)
    parser.add_argument("--every", type=int, default=5, help="plant steps between checks")
    parser.add_argument(
        "--ticks", type=float, default=0.0, help="also print every 5 ms of the last S s"
    )
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    log, ticks, applied = _record(scenario, plan, args.duration)
    print(log["fell"] or f"no fall in {args.duration} s")
    planned, run = planned_flights(plan), flown_flights(log)
    if len(run) <= args.flight or len(planned) <= args.flight:
        print(f"flight {args.flight} not flown in {args.duration} s")
        return 1
    k0 = planned[args.flight][0]
    i0 = run[args.flight][0]
    t = log["t"]
    g = -GRAVITY[2]
    print(
        f"take-off {args.flight}: run {t[i0]:.3f} s v_z {log['v'][i0, 2]:.2f} m/s, plan"
        f" {plan.times[k0]:.3f} s v_z {plan.com_velocity[k0][2]:.2f} m/s;"
        f" roll/pitch at take-off {np.degrees(log['rpy'][i0][0]):+.1f} /"
        f" {np.degrees(log['rpy'][i0][1]):+.1f} deg"
    )
    print(
        "window [s] | legs | plan c̈ x,z | MPC c̈ x,z | QP asked / gave / plant Σf_z [N] |"
        " a_z,max split / free / friction only / torque only (plan c̈_xy) | split, MPC c̈_xy |"
        " f_z legs at split | joints at limit | reach | knee [rad] | roll, ω_x | pitch [deg]"
    )
    previous_run = run[args.flight - 1][1] if args.flight > 0 else 0
    for w in range(args.windows, 0, -1):
        lo, hi = t[i0] - w * WINDOW, t[i0] - (w - 1) * WINDOW
        sel = np.flatnonzero((t > lo) & (t <= hi) & (np.arange(len(t)) >= previous_run))
        sel = [i for i in sel[:: args.every] if ticks[i] is not None]
        if not sel:
            continue
        kp = k0 - w
        a_plan = np.asarray(plan.com_acceleration[kp]) if kp >= 0 else np.full(3, np.nan)
        rows = []
        for i in sel:
            tick = ticks[i]
            a_mpc = _applied_at(applied, t[i])
            res = {
                "split": max_vertical_acceleration(tick, a_plan),
                "free": max_vertical_acceleration(tick, a_plan, split=False),
                "fric": max_vertical_acceleration(tick, a_plan, torque=False),
                "torq": max_vertical_acceleration(tick, a_plan, friction=False),
                "mpc": max_vertical_acceleration(tick, a_mpc),
            }
            rows.append((i, tick, a_mpc, res))
        a_mpc = np.mean([r[2] for r in rows], axis=0)
        asked = np.mean([r[1]["f"][2] for r in rows])
        gave = np.mean([r[1]["out"][:, 2].sum() for r in rows])
        plant = np.mean([log["real"][r[0]][:, 2].sum() for r in rows])
        cap = {k: np.nanmin([r[3][k]["a_z"] for r in rows]) for k in rows[0][3]}
        worst = min(rows, key=lambda r: np.nan_to_num(r[3]["split"]["a_z"], nan=-1e9))
        i, tick, _, res = worst
        legs = tick["legs"]
        split = res["split"]
        if split["forces"] is not None:
            fz = " ".join(f"{LEGS[leg]} {split['forces'][j, 2]:.0f}" for j, leg in enumerate(legs))
            limited = [
                f"{LEGS[leg]} {JOINTS[jj]}"
                for j, leg in enumerate(legs)
                for jj in range(3)
                if split["u"][j, jj] > 0.99
            ]
        else:
            fz, limited = "infeasible", []
        knees = [tick["knee"][leg] for leg in legs]
        reach = log["reach"][i][legs]
        flag = " needs" if np.isfinite(a_plan[2]) and a_plan[2] > cap["split"] else ""
        print(
            f"[{lo - t[i0]:+.2f}, {hi - t[i0]:+.2f}] | {'+'.join(LEGS[leg] for leg in legs)} |"
            f" {a_plan[0]:+.1f}, {a_plan[2]:+.1f} | {a_mpc[0]:+.1f}, {a_mpc[2]:+.1f} |"
            f" {asked:.0f} / {gave:.0f} / {plant:.0f} |"
            f" {cap['split']:.1f} / {cap['free']:.1f} / {cap['fric']:.1f} / {cap['torq']:.1f} |"
            f" {cap['mpc']:.1f} | {fz} | {', '.join(limited) or '-'} |"
            f" {' '.join(f'{r:.2f}' for r in reach)} | {' '.join(f'{k:.2f}' for k in knees)} |"
            f" {np.degrees(log['rpy'][i][0]):+.1f}, {np.degrees(log['w'][i][0]):+.0f} |"
            f" {np.degrees(log['rpy'][i][1]):+.1f}{flag}"
        )
    if args.ticks > 0.0:
        _print_ticks(log, ticks, t, i0, args.ticks)
    print(f"(m = {ticks[i]['mass']:.1f} kg, g = {g:.2f}; plan c̈_z needs Σf_z = m (c̈_z + g))")
    return 0


def _print_ticks(log, ticks, t, i0, span: float) -> None:
    """Every 5 ms of the last `span` s before the take-off at index i0: the CoM's
    height and v_z, roll, and per foot on the ground the plant's and the QP's f_z, the
    gap, the reach |hip - foot| / L, the foot's speed along the ground and its leg's
    largest |u| / u_max (after the controller's clip)."""
    v_feet = np.gradient(log["p"], t, axis=0)
    print(
        "t [s] | c_z, v_z | roll | per foot: plant f_z / QP f_z [N], gap [mm], reach,"
        " slide [m/s], |u|/u_max"
    )
    step = max(1, int(round(0.005 / (t[1] - t[0]))))
    for i in range(max(0, i0 - int(span / (t[1] - t[0]))), i0 + 1, step):
        tick = ticks[i]
        qp = {} if tick is None else {leg: tick["out"][j, 2] for j, leg in enumerate(tick["legs"])}
        feet = []
        for leg in range(4):
            if log["gap"][i, leg] > 0.03 and leg not in qp:
                continue
            slide = float(np.hypot(*v_feet[i, leg, :2]))
            feet.append(
                f"{LEGS[leg]} {log['real'][i, leg, 2]:.0f}/{qp.get(leg, 0.0):.0f},"
                f" {1e3 * log['gap'][i, leg]:.0f}, {log['reach'][i, leg]:.2f}, {slide:.2f},"
                f" {log['sat'][i, leg]:.2f}"
            )
        print(
            f"{t[i]:.3f} | {log['c'][i, 2]:.3f}, {log['v'][i, 2]:+.2f} |"
            f" {np.degrees(log['rpy'][i][0]):+.1f} | " + "; ".join(feet)
        )


if __name__ == "__main__":
    raise SystemExit(main())
