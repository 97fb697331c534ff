"""Where a jump's take-offs and landings are against the long-term plan's, under full
physics: runs the scenario as benchmarks/jump_diagnosis.py does and prints

- every 0.25 s: the CoM's x against the plan's at the same clock, and its lag along the
  path in time (t minus the plan time whose x the CoM has reached);
- per flight: take-off time, CoM x and velocity (x, z) against the plan's; the foothold
  the robot took off from (the midpoint of the feet on the ground 50 ms before the
  take-off) and the one it landed on (the feet on the ground 30 ms after touchdown)
  against the plan's footholds of those steps;
- the fall, and the largest roll/pitch.

Example (the option of scenario.MpcTakeoffPhase):
  python benchmarks/takeoff_phase_probe.py --scenario step_transition --duration 6.5 \
      --scenario_text "{mpc: {takeoff_phase: {lead_stances: 1}}}"
"""

from __future__ import annotations

import numpy as np
from jump_diagnosis import GAP, diagnosis_case, diagnosis_parser, gains_from_text, record, report

from drake_locomotion.terrain import TerrainModel


def _feet_midpoint(log, i: int, radius: float) -> np.ndarray | None:
    """Midpoint of the feet on the ground at log index i (contact point heights), or
    None when fewer than two are."""
    on = log["gap"][i] < GAP
    if on.sum() < 2:
        return None
    p = log["p"][i][on].mean(axis=0)
    return np.array([p[0], p[1], p[2] - radius])


def _plan_step_at(plan, t: float) -> int:
    """The long-term step in stance at time t (the last one before, in a flight)."""
    k = int(np.clip(np.floor((t - plan.times[0]) / plan.dt), 0, plan.num_samples - 1))
    sos = plan.step_of_sample
    while k > 0 and sos[k] < 0:
        k -= 1
    return int(max(sos[k], 0))


def lag_rows(plan, log, every: float = 0.25) -> list[tuple]:
    """(t, c_x, plan c_x at t, lag along the path in time [s]) every `every` s."""
    t = log["t"]
    times = np.asarray(plan.times[:-1])
    px = np.asarray(plan.com_position[:-1, 0])
    out = []
    for tq in np.arange(every, t[-1] + 1e-9, every):
        i = int(np.searchsorted(t, tq - 1e-9))
        if i >= len(t):
            break
        cx = float(log["c"][i, 0])
        plan_cx = float(plan.sample(min(tq, plan.duration))[0][0])
        # The plan time at which the plan's x reaches the CoM's (x grows along the path).
        reached = float(np.interp(cx, np.maximum.accumulate(px), times))
        out.append((float(t[i]), cx, plan_cx, float(t[i]) - reached))
    return out


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 6.5)
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    terrain = TerrainModel(scenario.terrain)
    log = record(scenario, plan, args.duration, False, gains_from_text(args.gains))
    print(log["fell"] or f"no fall in {args.duration} s")
    rpy = np.degrees(np.abs(log["rpy"][:, :2]))
    print(f"largest roll {rpy[:, 0].max():.1f} deg, pitch {rpy[:, 1].max():.1f} deg")
    print(f"MPC failures: {len(log['mpc_failures'])}")
    print("t | c_x (plan at t) | lag along the path [s]")
    for t, cx, pcx, lag in lag_rows(plan, log):
        print(f"{t:.2f} | {cx:.3f} ({pcx:.3f}) | {lag:+.3f}")
    radius = 0.025
    t = log["t"]
    print(
        "flight | take-off t plan/run | c_x plan/run | v_x plan/run | v_z plan/run |"
        " take-off foothold x plan/run | touchdown t plan/run | landing foothold x,y plan/run"
    )
    for n, row in enumerate(report(plan, log, terrain)):
        if "takeoff_t" not in row:
            print(f"{n} | {row['plan_takeoff_t']:.3f} / - (not flown)")
            continue
        step_to = _plan_step_at(plan, row["plan_takeoff_t"] - 1e-6)
        step_td = min(step_to + 1, len(plan.footholds) - 1)
        i_to = int(np.searchsorted(t, row["takeoff_t"] - 0.05))
        i_td = int(np.searchsorted(t, row["touchdown_t"] + 0.03))
        f_to = _feet_midpoint(log, min(i_to, len(t) - 1), radius)
        f_td = _feet_midpoint(log, i_td, radius) if i_td < len(t) else None
        to_x = "-" if f_to is None else f"{f_to[0]:.3f}"
        td_xy = "-" if f_td is None else f"{f_td[0]:.3f},{f_td[1]:+.3f}"
        pf_to, pf_td = plan.footholds[step_to], plan.footholds[step_td]
        print(
            f"{n} | {row['plan_takeoff_t']:.3f} / {row['takeoff_t']:.3f} |"
            f" {row['plan_c'][0]:.3f} / {row['c'][0]:.3f} |"
            f" {row['plan_v'][0]:.2f} / {row['v'][0]:.2f} |"
            f" {row['plan_v'][2]:.2f} / {row['v'][2]:.2f} |"
            f" {pf_to[0]:.3f} / {to_x} |"
            f" {row['plan_touchdown_t']:.3f} / {row['touchdown_t']:.3f} |"
            f" {pf_td[0]:.3f},{pf_td[1]:+.3f} / {td_xy}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
