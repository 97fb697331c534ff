"""The flight swing's landing feet, tick by tick, against the plan's touchdown (issue
12, step_transition's late landing): runs the scenario as benchmarks/jump_diagnosis.py
does and prints, at the controller's ticks of each planned flight (from `--from` s on,
every `--every`-th tick), per landing foot: the swing arc's target z (before the
touchdown posture), the terrain height under the target, the foot's lowest reachable
gap from its hip (`control.takeoff.lowest_reach_gap`), the common gap held, the final
target z, the measured foot z and hip-foot distance / leg length, and the swing's end
time (the plan's touchdown sample).

  PYTHONPATH=$PWD python benchmarks/flight_swing_probe.py --scenario step_transition \
      --duration 2.76 --from 2.40 [--scenario_text "{...}"] [--gains name=value]
"""

from __future__ import annotations

import numpy as np
from jump_diagnosis import diagnosis_case, diagnosis_parser, gains_from_text, record

from drake_locomotion.control.takeoff import lowest_reach_gap
from drake_locomotion.systems.controller_flight import FlightPhases
from drake_locomotion.systems.controller_swing import SwingTargets


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 2.76)
    parser.add_argument("--from", dest="t_from", type=float, default=2.4)
    parser.add_argument("--every", type=int, default=4)
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    original = FlightPhases._touchdown_posture
    original_target = SwingTargets._swing_target
    rows, now = [], [np.nan]

    def swing_target(self, info, k, leg, t, t0, p0, shift):
        now[0] = t
        return original_target(self, info, k, leg, t, t0, p0, shift)

    def posture(self, targets, flying, c_dot, *rest):
        before = {leg: targets[leg][0].copy() for leg in flying}
        original(self, targets, flying, c_dot, *rest)
        info = self._info
        reach = self._gains.landing_reach * self._leg_length
        r = self._foot_radius
        for leg in flying:
            hip = self._plant.EvalBodyPoseInWorld(self._context, self._hip_bodies[leg])
            hip = hip.translation()
            p_d = before[leg]
            ground = float(self._terrain_height(p_d[0], p_d[1]))
            kn = int(self._swing_next[leg])
            t1 = info.t0 + kn * info.dt if kn >= 0 else np.nan
            p = self._p_feet[leg]
            rows.append(
                (
                    now[0],
                    leg,
                    p_d[2] - r,
                    ground,
                    lowest_reach_gap(hip, p_d[:2], ground + r, reach),
                    targets[leg][0][2] - r,
                    p[2] - r,
                    float(self._terrain_height(p[0], p[1])),
                    np.linalg.norm(p - hip) / self._leg_length,
                    t1,
                    hip[2],
                    c_dot[2],
                )
            )

    FlightPhases._touchdown_posture = posture
    SwingTargets._swing_target = swing_target
    try:
        log = record(scenario, plan, args.duration, False, gains_from_text(args.gains))
    finally:
        FlightPhases._touchdown_posture = original
        SwingTargets._swing_target = original_target
    print(log["fell"] or f"no fall in {args.duration} s")
    print(
        "t leg | arc z | ground | reach gap | target z | foot z | ground@foot |"
        " |p-hip|/L | swing end | hip z | v_z"
    )
    last = {}
    for row in rows:
        if row[0] < args.t_from - 1e-9:
            continue
        n = last.get(row[1], -1) + 1
        last[row[1]] = n
        if n % args.every:
            continue
        print(
            f"{row[0]:.3f} {row[1]} | {row[2]:.3f} | {row[3]:.3f} | {row[4]:+.3f} |"
            f" {row[5]:.3f} | {row[6]:.3f} | {row[7]:.3f} | {row[8]:.3f} | {row[9]:.3f} |"
            f" {row[10]:.3f} | {row[11]:+.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
