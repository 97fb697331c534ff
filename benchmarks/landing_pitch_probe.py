"""Why a flying trot's torso lands pitched and its stance after the landing slows: per
flight of a multibody run (the loop of `jump_diagnosis.py`), the plan's and the run's
take-off velocity, the torso's pitch and pitch rate and the whole robot's angular
momentum about its CoM (L_y) at take-off and touchdown, how far each pair's feet move
forward relative to their hips through the flight (the landing pair's and the free
pair's sweep, whose reaction turns the torso while L stays put), and in the stance
after the landing the CoM's v_x / v_y at touchdown, 30 ms after it (the impact), its
lowest v_x and at the next take-off.

Examples:
  python benchmarks/landing_pitch_probe.py --scenario jump_slope --duration 5
  python benchmarks/landing_pitch_probe.py --duration 5 --gains flight_carry_free_feet=2

Prints one block of three lines per flight, then the means over the flights.
"""

from __future__ import annotations

import numpy as np
from jump_diagnosis import diagnosis_case, diagnosis_parser, gains_from_text, record, report

from drake_locomotion.terrain import TerrainModel

# The impact's loss is measured this long after the touchdown [s].
AFTER_IMPACT = 0.03


def flight_rows(plan, log, terrain) -> list[dict]:
    """Per flight of `report` that took off and landed: its row with the feet's sweep
    and the next stance's speeds added."""
    rows = [row for row in report(plan, log, terrain) if "takeoff_t" in row]
    t = log["t"]
    feet, hips = np.asarray(log["p"]), np.asarray(log["hip"])
    v = np.asarray(log["v"])
    out = []
    for j, row in enumerate(rows):
        i0 = int(np.searchsorted(t, row["takeoff_t"]))
        i1 = min(int(np.searchsorted(t, row["touchdown_t"])), len(t) - 1)
        if i1 <= i0:
            continue
        # Forward (x) motion of each foot relative to its hip over the flight [m].
        rel = (feet[i1] - hips[i1]) - (feet[i0] - hips[i0])
        # The diagonal pair of the first foot down (FL-HR or FR-HL).
        landing = row["touch_feet"] or [0]
        pair = [0, 3] if landing[0] in (0, 3) else [1, 2]
        free = [leg for leg in range(4) if leg not in pair]
        row["sweep_landing"] = float(rel[pair, 0].mean())
        row["sweep_free"] = float(rel[free, 0].mean())
        row["lift_free"] = float(rel[free, 2].mean())
        end = rows[j + 1]["takeoff_t"] if j + 1 < len(rows) else float(t[-1])
        i2 = min(int(np.searchsorted(t, row["touchdown_t"] + AFTER_IMPACT)), len(t) - 1)
        i3 = min(int(np.searchsorted(t, end)), len(t) - 1)
        row["v_td"], row["v_impact"] = v[i1], v[i2]
        row["v_min_x"] = float(v[i1 : i3 + 1, 0].min()) if i3 > i1 else float("nan")
        row["v_next"] = v[i3] if j + 1 < len(rows) else None
        out.append(row)
    return out


def main(argv=None) -> int:
    args = diagnosis_parser(__doc__, 5.0).parse_args(argv)
    scenario, plan = diagnosis_case(args)
    terrain = TerrainModel(scenario.terrain)
    log = record(scenario, plan, args.duration, False, gains_from_text(args.gains))
    print(log["fell"] or f"no fall in {args.duration} s")
    tilt = np.degrees(np.abs(np.asarray(log["rpy"])[:, :2]).max())
    print(f"largest roll/pitch {tilt:.1f} deg; MPC failures {len(log.get('mpc_failures', []))}")
    rows = flight_rows(plan, log, terrain)
    deg = np.degrees
    for i, r in enumerate(rows):
        pv, v = r["plan_v"], r["v"]
        print(
            f"flight {i}: take-off {r['takeoff_t']:.3f} v plan ({pv[0]:.2f}, {pv[1]:+.2f},"
            f" {pv[2]:.2f}) run ({v[0]:.2f}, {v[1]:+.2f}, {v[2]:.2f}); touchdown"
            f" {r['touchdown_t']:.3f} (plan {r['plan_touchdown_t']:.3f})"
        )
        print(
            f"    pitch TO {deg(r['rpy_to'][1]):+.1f} TD {deg(r['rpy_td'][1]):+.1f} deg,"
            f" rate TO {deg(r['w_to'][1]):+.0f} TD {deg(r['w_td'][1]):+.0f} deg/s,"
            f" roll TD {deg(r['rpy_td'][0]):+.1f}; L_y {r['L_to'][1]:+.2f} N m s;"
            f" feet vs hips in x: landing {100 * r['sweep_landing']:+.1f},"
            f" free {100 * r['sweep_free']:+.1f} cm (free lift {100 * r['lift_free']:+.1f})"
        )
        nxt = r["v_next"]
        print(
            f"    stance after: v_x TD {r['v_td'][0]:.2f}, +30 ms {r['v_impact'][0]:.2f},"
            f" least {r['v_min_x']:.2f}, next take-off "
            + ("-" if nxt is None else f"{nxt[0]:.2f}")
            + f"; v_y TD {r['v_td'][1]:+.2f}, +30 ms {r['v_impact'][1]:+.2f}, next "
            + ("-" if nxt is None else f"{nxt[1]:+.2f}")
        )
    if rows:
        td = np.array([deg(r["rpy_td"][1]) for r in rows])
        turn = np.array([deg(r["rpy_td"][1] - r["rpy_to"][1]) for r in rows])
        loss = [r["v_td"][0] - r["v_min_x"] for r in rows if r["v_next"] is not None]
        print(
            f"mean over {len(rows)} flights: pitch at touchdown {td.mean():+.1f} deg"
            f" (most nose-up {td.min():+.1f}), pitch change in flight {turn.mean():+.1f} deg,"
            f" stance v_x loss (touchdown - least) {np.mean(loss) if loss else np.nan:.2f} m/s"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
