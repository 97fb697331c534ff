"""A jump's take-off push and flight against the long-term plan's, under full physics
(issue 12): runs the scenario as benchmarks/jump_diagnosis.py does and prints, per
flight (all four feet 4 mm off the ground):

- take-off: time, CoM height and velocity (x, z), run / plan;
- apex: the CoM's highest z and its time, run / plan (the plan's is its ballistic arc
  from its take-off knot);
- touchdown: time, CoM z, v_z and the CoM's height above the mean ground under the
  landing pair (plan: its next stance's foothold), run / plan;
- at the plan's touchdown time: the run's CoM z and v_z, and how far the feet the robot
  then lands on still are above the ground; roll and pitch at the touchdown;
- the take-off stance's push, per 50 ms window back from the take-off (the plan's
  from its take-off knot): the plan's c̈_z, the MPC's applied one (the horizon's first
  sample, `MpcSolution.acceleration`), the plant's (its Δv_z over the window) and the
  stance QP's commanded one (the plant's c̈_z - g scaled by the QP's Σf_z over the
  plant's contact Σf_z, plus g), the largest |u| / effort limit over the stance joints and the
  largest |f_t| / f_z of a foot in contact (the friction cone's μ is the scenario's).

It says whether a short take-off is the plan's, the MPC's (applied c̈ below the plan's),
the whole-body controller's (QP below the MPC: torque limits, friction) or the
contact's (plant below the QP).

  PYTHONPATH=$PWD python benchmarks/takeoff_push_probe.py --scenario step_transition \
      --duration 3.0
"""

from __future__ import annotations

import numpy as np
from jump_diagnosis import (
    GAP,
    diagnosis_case,
    diagnosis_parser,
    flown_flights,
    planned_flights,
    record_with_mpc_solve,
)

from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.reactive import mpc as mpc_module
from drake_locomotion.terrain import TerrainModel

WINDOW = 0.05  # [s], one MPC sample
WINDOWS = 3


def _applied_at(applied, t: float) -> float:
    """The MPC's applied c̈_z at time t (the last solve at or before t)."""
    times = [a[0] for a in applied]
    i = int(np.searchsorted(times, t + 1e-9)) - 1
    return float(applied[i][1][2]) if i >= 0 else np.nan


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 3.0, gains=False)
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    terrain = TerrainModel(scenario.terrain)
    original, applied = mpc_module.Mpc.solve, []

    def solve(self, state, c0, v0, dv, tau, t=0.0, halt=False, solver=None):
        new_state, sol = original(self, state, c0, v0, dv, tau, t=t, halt=halt, solver=solver)
        applied.append((t, np.asarray(sol.acceleration, dtype=float).copy()))
        return new_state, sol

    log = record_with_mpc_solve(scenario, plan, args.duration, solve)
    print(log["fell"] or f"no fall in {args.duration} s")
    g, mu = GRAVITY[2], scenario.robot.friction_coefficient
    t, c, v = log["t"], log["c"], log["v"]
    on = log["gap"] < GAP
    for n, ((k0, k1), (i0, i1)) in enumerate(zip(planned_flights(plan), flown_flights(log))):
        tp0, tp1 = float(plan.times[k0]), float(plan.times[min(k1, len(plan.times) - 1)])
        pc0, pv0 = np.asarray(plan.com_position[k0]), np.asarray(plan.com_velocity[k0])
        t_apex_p = pv0[2] / -g
        z_apex_p = pc0[2] + pv0[2] ** 2 / (2 * -g)
        i1 = min(i1, len(t) - 1)
        j = i0 + int(np.argmax(c[i0:i1, 2]))
        print(f"flight {n}:")
        print(
            f"  take-off t {t[i0]:.3f} / {tp0:.3f}; c_x {c[i0, 0]:.3f} / {pc0[0]:.3f}; c_z"
            f" {c[i0, 2]:.3f} / {pc0[2]:.3f}; v_x {v[i0, 0]:.2f} / {pv0[0]:.2f};"
            f" v_z {v[i0, 2]:.2f} / {pv0[2]:.2f}"
        )
        print(
            f"  apex z {c[j, 2]:.3f} / {z_apex_p:.3f} at {t[j] - t[i0]:.3f} / {t_apex_p:.3f} s"
            " after take-off"
        )
        pc1, pv1 = np.asarray(plan.com_position[k1]), np.asarray(plan.com_velocity[k1])
        feet = log["p"][i1][on[i1]]
        ground = np.mean([terrain.height(p[0], p[1]) for p in feet]) if len(feet) else np.nan
        p_next = plan.footholds[min(int(plan.step_of_sample[k1]), len(plan.footholds) - 1)]
        print(
            f"  touchdown t {t[i1]:.3f} / {tp1:.3f} ({t[i1] - t[i0]:.3f} / {tp1 - tp0:.3f} s"
            f" aloft); c_z {c[i1, 2]:.3f} / {pc1[2]:.3f}; v_z {v[i1, 2]:.2f} / {pv1[2]:.2f};"
            f" above the landing ground {c[i1, 2] - ground:.3f} / {pc1[2] - p_next[2]:.3f}"
        )
        # At the plan's touchdown time: how far the feet the robot lands on still are
        # above the ground, and the CoM's height then (the plan's touchdown height).
        ip = min(int(np.searchsorted(t, tp1 - 1e-9)), len(t) - 1)
        landing_feet = on[i1]
        gaps = log["gap"][ip][landing_feet]
        rpy = np.degrees(log["rpy"][i1][:2])
        print(
            f"  at the plan's touchdown {t[ip]:.3f}: c_z {c[ip, 2]:.3f} / {pc1[2]:.3f}, v_z"
            f" {v[ip, 2]:.2f}; landing feet {np.flatnonzero(landing_feet).tolist()} still"
            f" {np.round(1000 * gaps).astype(int).tolist()} mm above the ground; roll, pitch"
            f" at touchdown {rpy[0]:+.1f}, {rpy[1]:+.1f} deg"
        )
        print(
            "  push window before take-off [s] | plan c̈_z | MPC applied c̈_z | QP c̈_z |"
            " plant c̈_z | largest |u|/limit | largest |f_t|/f_z (μ " + f"{mu:.2f})"
        )
        for w in range(WINDOWS, 0, -1):
            lo, hi = t[i0] - w * WINDOW, t[i0] - (w - 1) * WINDOW
            sel = (t > lo) & (t <= hi)
            kp = k0 - w
            a_plan = float(plan.com_acceleration[kp][2]) if kp >= 0 else np.nan
            # The plant's c̈_z over the window (its Δv_z), and the QP's at the same mass:
            # (its Σf_z over the plant's) times the plant's c̈_z - g, plus g.
            ii = np.flatnonzero(sel)
            real = (v[ii[-1], 2] - v[ii[0] - 1, 2]) / (t[ii[-1]] - t[ii[0] - 1])
            share = log["grf"][sel][:, :, 2].sum() / max(log["real"][sel][:, :, 2].sum(), 1e-9)
            qp = share * (real - g) + g
            sat = float(log["u"][sel].max()) if sel.any() else np.nan
            f = log["real"][sel]
            fz = f[:, :, 2]
            ratio = np.where(fz > 1.0, np.hypot(f[:, :, 0], f[:, :, 1]) / np.maximum(fz, 1.0), 0)
            a_mpc = np.mean([_applied_at(applied, tt) for tt in t[sel]])
            print(
                f"  [{lo - t[i0]:+.2f}, {hi - t[i0]:+.2f}] | {a_plan:.1f} | {a_mpc:.1f} |"
                f" {qp:.1f} | {real:.1f} | {sat:.2f} | {float(ratio.max()):.2f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
