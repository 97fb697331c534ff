"""The horizontal impulse budget of each stance between a jump's flights under full
physics: runs the scenario as benchmarks/jump_diagnosis.py does and prints, per stance
(from the touchdown after a flight to the next take-off, all four feet 4 mm off the
ground in between), in x and in y:

- the CoM velocity at touchdown and at take-off, against the controller's reference
  (the MPC's prediction sampled at t) and the long-term plan's;
- Δv over the stance and its parts, each the impulse over m [m/s]: what the controller
  wanted (m (c̈_d - g + PD), with the push-off law's f_z), what it asked the stance QP
  for (after Eq. 13's projection on two feet), the QP's resultant, and the plant's
  contact forces (their sum over the stance equals the measured Δv);
- the plant's contact impulse split into the touchdown (first `--impact` s), the
  mid-stance and the push-off (last `--pushoff` s);
- the landing feet's horizontal world-frame velocity just before touchdown, the pitch
  rate at touchdown, and the CoM's lateral distance to the stance pair's line.

It answers where a stance loses forward speed: in the plan, in the controller's
projection (wanted - asked), in the QP (asked - QP), or at the feet (QP - contact).

Examples:
  python benchmarks/jump_stance_budget.py --duration 4.5
  python benchmarks/jump_stance_budget.py --duration 7 --scenario_text \
      '{task: {start: [0.0, 0.002]}}'
"""

from __future__ import annotations

import numpy as np
from jump_diagnosis import GAP, diagnosis_case, diagnosis_parser, gains_from_text, record

from drake_locomotion.systems import quadruped_controller as qc_module
from drake_locomotion.systems.controller_stance import StancePhases
from drake_locomotion.systems.quadruped_controller import QuadrupedController


def record_forces(scenario, plan, duration, gains=None) -> dict:
    """`jump_diagnosis.record`'s logs with, per controller tick, the wanted force and
    the force asked of the stance QP (NaN with no foot in stance) [N]."""
    ticks: list[tuple[float, np.ndarray, np.ndarray]] = []
    tick = {}
    projection = qc_module.onto_support_line_plane_eq13
    solve_qp = StancePhases._solve_stance_qp
    update = QuadrupedController._update

    def projected(f, p, c):
        tick["wanted"] = np.array(f, dtype=float)
        return projection(f, p, c)

    def solved(self, f, *args):
        tick["asked"] = np.array(f, dtype=float)
        tick.setdefault("wanted", tick["asked"])
        return solve_qp(self, f, *args)

    def updated(self, context, discrete_state):
        tick.clear()
        update(self, context, discrete_state)
        nan = np.full(3, np.nan)
        ticks.append((context.get_time(), tick.get("wanted", nan), tick.get("asked", nan)))

    qc_module.onto_support_line_plane_eq13 = projected
    StancePhases._solve_stance_qp = solved
    QuadrupedController._update = updated
    try:
        log = record(scenario, plan, duration, False, gains)
    finally:
        qc_module.onto_support_line_plane_eq13 = projection
        StancePhases._solve_stance_qp = solve_qp
        QuadrupedController._update = update
    # The tick at time t decides the torques the plant's step from t to t + dt uses;
    # the logs are taken at the step's end.
    times = np.array([t for t, _, _ in ticks])
    dt = scenario.simulation.multibody_time_step
    at = np.clip(np.searchsorted(times, log["t"] - dt - 1e-9), 0, len(times) - 1)
    log["wanted"] = np.array([ticks[i][1] for i in at])
    log["asked"] = np.array([ticks[i][2] for i in at])
    return log


def stances(log) -> list[tuple[int, int]]:
    """(touchdown index, take-off index) of each stance between two flights (a flight:
    more than 50 log steps with every foot GAP off the ground)."""
    air = ~(log["gap"] < GAP).any(axis=1)
    idx = np.flatnonzero(air)
    if idx.size == 0:
        return []
    runs = [r for r in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1) if len(r) > 50]
    return [(int(a[-1]) + 1, int(b[0])) for a, b in zip(runs, runs[1:])]


def budget(log, mass: float, impact: float, pushoff: float) -> list[dict]:
    """Per stance of `stances`: the figures the module docstring lists."""
    t = log["t"]
    dt = float(t[1] - t[0])
    on = log["gap"] < GAP
    v_feet = np.gradient(log["p"], t, axis=0)
    rows = []
    for a, b in stances(log):
        s = slice(a, b)
        since = t[s] - t[a]
        length = t[b] - t[a]
        phases = {
            "impact": since < impact,
            "mid": (since >= impact) & (since < length - pushoff),
            "push": since >= length - pushoff,
        }
        real = log["real"][s].sum(axis=1)
        sums = {
            "wanted": np.nansum(log["wanted"][s], axis=0),
            "asked": np.nansum(log["asked"][s], axis=0),
            "qp": log["grf"][s].sum(axis=1).sum(axis=0),
            "real": real.sum(axis=0),
        }
        feet = [leg for leg in range(4) if on[a : a + 30, leg].any()]
        p = log["p"][a, feet]
        c = log["c"][a]
        line = ""
        if len(feet) == 2:
            d = p[1, :2] - p[0, :2]
            n = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-9)
            line = f"{float((c[:2] - p[0, :2]) @ n):+.3f}"
        rows.append(
            dict(
                td=float(t[a]),
                to=float(t[b]),
                v=(log["v"][a], log["v"][b]),
                ref=(log["ref"][a, 3:], log["ref"][b - 1, 3:]),
                plan=(log["plan"][a, 3:6], log["plan"][b, 3:6]),
                dv={k: val * dt / mass for k, val in sums.items()},
                phase={k: real[m].sum(axis=0) * dt / mass for k, m in phases.items()},
                projected={
                    k: np.nansum(log["asked"][s][m] - log["wanted"][s][m], axis=0) * dt / mass
                    for k, m in phases.items()
                },
                feet=feet,
                v_feet=v_feet[max(a - 2, 0), feet, :2],
                pitch_rate=float(np.degrees(log["w"][a, 1])),
                line=line,
            )
        )
    return rows


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 4.5)
    parser.add_argument("--impact", type=float, default=0.04, help="touchdown part [s]")
    parser.add_argument("--pushoff", type=float, default=0.1, help="push-off part [s]")
    parser.add_argument("--npz", default=None, help="also save the logs here")
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    gains = gains_from_text(args.gains)
    log = record_forces(scenario, plan, args.duration, gains)
    ts = log["t"]
    log["plan"] = np.array([np.concatenate(plan.sample(min(t, plan.duration))) for t in ts])
    print(log["fell"] or f"no fall in {args.duration} s")
    print("MPC failures at", np.round(log["mpc_failures"], 2).tolist())
    if args.npz:
        np.savez(args.npz, **{k: v for k, v in log.items() if k not in ("fell", "statuses")})
    mass = float(scenario.robot.mass)
    rows = budget(log, mass, args.impact, args.pushoff)
    for axis, name in ((0, "x"), (1, "y")):
        print(
            f"{name}: stance | touchdown..take-off [s] | v td -> to (reference; plan) [m/s]"
            " | Δv: measured, wanted / asked / QP / contact | contact: touchdown, mid,"
            " push-off | asked - wanted: the same parts"
        )
        for i, r in enumerate(rows):
            dv, ph, pr = r["dv"], r["phase"], r["projected"]
            print(
                f"{i} | {r['td']:.3f}..{r['to']:.3f} | {r['v'][0][axis]:+.2f} ->"
                f" {r['v'][1][axis]:+.2f} ({r['ref'][0][axis]:+.2f} -> {r['ref'][1][axis]:+.2f};"
                f" {r['plan'][0][axis]:+.2f} -> {r['plan'][1][axis]:+.2f}) |"
                f" {r['v'][1][axis] - r['v'][0][axis]:+.2f}, {dv['wanted'][axis]:+.2f} /"
                f" {dv['asked'][axis]:+.2f} / {dv['qp'][axis]:+.2f} / {dv['real'][axis]:+.2f} |"
                f" {ph['impact'][axis]:+.2f}, {ph['mid'][axis]:+.2f}, {ph['push'][axis]:+.2f} |"
                f" {pr['impact'][axis]:+.2f}, {pr['mid'][axis]:+.2f}, {pr['push'][axis]:+.2f}"
            )
    print(
        "stance | landing feet | their v_xy before touchdown [m/s] | pitch rate [deg/s]"
        " | CoM to the pair's line [m]"
    )
    for i, r in enumerate(rows):
        print(
            f"{i} | {r['feet']} | {np.round(r['v_feet'], 2).tolist()} | {r['pitch_rate']:+.0f}"
            f" | {r['line']}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
