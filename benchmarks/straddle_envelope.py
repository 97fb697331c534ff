"""The take-off envelope of a jump's stance, measured on the MultibodyPlant robot
(issue 12): the velocity the whole-body controller's own stance and push-off law
deliver at lift-off when asked for a take-off velocity, from the stance the closed loop
reaches.

Each grid point runs the scenario's closed loop (as `jump_diagnosis.py` does: the MPC,
the controller, the plant) from its start; every run is the same run up to the take-off
window of flight `--flight` (1: step_transition's stance straddling the edge, one foot
on the top and the diagonal one below; 0: the take-off from level ground). In that
window the push-off law's target, the MPC's take-off knot (`_takeoff_velocity`,
`_takeoff_height`), is replaced by the asked (v_x, v_z) with no energy correction (the
law then pushes, at most `takeoff_max_acceleration`, until the CoM has v_z, a stance leg
reaches `takeoff_reach`, or the plan's take-off time comes). The start CoM height of the
push is set through the take-off crouch (`--crouch`, fractions of the leg: the stance's
reference lowered by it through the window; `takeoff_window` the stance time the push
may use, `--window`). Per point it prints the measured state at the push's start (the
window's first tick), at the real lift-off (the first tick with a stance foot leaving
after the push began, the largest v_z) and at four-feet-off, and the apex, the torso's
pitch and roll at lift-off, and the largest |u| / effort limit in the push.

  PYTHONPATH=$PWD python benchmarks/straddle_envelope.py --scenario step_transition \
      --flight 1 --vz 1.0,1.5,2.0,3.0 --crouch 0.02,0.08 --window 0.12,0.2 --jobs 2
"""

from __future__ import annotations

import argparse
import itertools
import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from jump_diagnosis import GAP, diagnosis_case, planned_flights, record

from drake_locomotion.systems import quadruped_controller as qc
from drake_locomotion.systems.quadruped_controller import ControllerGains

# The override acts on a take-off window whose take-off time is this close to the
# plan's flight [s] (the MPC re-plans the take-off a sample or two off the plan's).
NEAR = 0.12


def _patch(t_plan: float, v_x: float | None, v_z: float) -> None:
    """Replace the push-off law's target by (v_x, v_z) in the take-off window of the
    flight planned at `t_plan` (the energy correction off: `_takeoff_height` -inf)."""
    cls = qc.QuadrupedController
    original = cls._contact_stance

    def contact_stance(self, *args, **kwargs):
        out = original(self, *args, **kwargs)
        if self._takeoff_time is not None and abs(self._takeoff_time - t_plan) < NEAR:
            v = np.array(self._takeoff_velocity, dtype=float)
            if v_x is not None:
                v[0] = v_x
            v[2] = v_z
            self._takeoff_velocity = v
            self._takeoff_height = -np.inf
        return out

    cls._contact_stance = contact_stance


def one_point(args_tuple) -> dict:
    """One run of the grid: (scenario name, scenario text, flight, v_x, v_z, crouch,
    window, duration after the planned take-off)."""
    name, text, flight, v_x, v_z, crouch, window, after, timed = args_tuple
    ns = argparse.Namespace(scenario=name, scenario_text=text)
    scenario, plan = diagnosis_case(ns)
    k0, k1 = planned_flights(plan)[flight]
    t_plan = float(plan.times[k0])
    if v_z is not None:
        _patch(t_plan, v_x, v_z)
    gains = ControllerGains(takeoff_crouch=crouch, takeoff_window=window, takeoff_timed_push=timed)
    log = record(scenario, plan, t_plan + after, playback=False, gains=gains)
    t, c, v, gap, rpy = log["t"], log["c"], log["v"], log["gap"], log["rpy"]
    stance = log["stance"].astype(bool)
    on = gap < GAP
    out = {
        "flight": flight,
        "v_x_asked": v_x,
        "v_z_asked": v_z,
        "crouch": crouch,
        "window": window,
        "timed": timed,
        "plan_t": t_plan,
        "plan_c_z": float(plan.com_position[k0][2]),
        "plan_v": [float(x) for x in plan.com_velocity[k0]],
        "plan_touchdown_t": float(plan.times[k1]),
        "plan_touchdown_c": [float(x) for x in plan.com_position[k1]],
        "fell": log["fell"],
    }
    start = np.flatnonzero((t >= t_plan - window - 0.01) & (t <= t_plan + NEAR))
    if start.size == 0:
        return out
    i_w = int(start[0])
    # Four feet off (the first run of > 5 ticks with every foot off), after the window.
    air = ~on.any(axis=1)
    idx = np.flatnonzero(air & (t > t[i_w]))
    if idx.size == 0:
        out["no_flight"] = True
        return out
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    runs = [r for r in runs if r.size > 5]
    if not runs:
        out["no_flight"] = True
        return out
    i_off, i_td = int(runs[0][0]), int(runs[0][-1]) + 1
    # The real lift-off: the largest v_z between the window's start and four-feet-off.
    seg = np.arange(i_w, i_off + 1)
    i_lo = int(seg[np.argmax(v[seg, 2])])
    fly = np.arange(i_off, min(i_td, len(t)))
    i_apex = int(fly[np.argmax(c[fly, 2])])
    u = log["u"][seg]
    out.update(
        start_t=float(t[i_w]),
        start_c_z=float(c[i_w, 2]),
        start_v_z=float(v[i_w, 2]),
        low_c_z=float(c[seg, 2].min()),
        liftoff_t=float(t[i_lo]),
        liftoff_c_z=float(c[i_lo, 2]),
        liftoff_v=[float(x) for x in v[i_lo]],
        off_t=float(t[i_off]),
        off_c_z=float(c[i_off, 2]),
        off_v=[float(x) for x in v[i_off]],
        apex=float(c[i_apex, 2]),
        apex_t=float(t[i_apex]),
        rpy_liftoff_deg=[float(x) for x in np.degrees(rpy[i_lo])],
        rpy_off_deg=[float(x) for x in np.degrees(rpy[i_off])],
        reach_off=[float(x) for x in log["reach"][i_off - 1]],
        stance_legs=[int(x) for x in np.flatnonzero(stance[i_w])],
        u_max=float(u.max()),
        touchdown_t=float(t[min(i_td, len(t) - 1)]),
        touchdown_c=[float(x) for x in c[min(i_td, len(t) - 1)]],
    )
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="step_transition")
    parser.add_argument("--scenario_text", default="{}")
    parser.add_argument("--flight", type=int, default=1)
    parser.add_argument(
        "--vz", default="1.0,1.5,2.0,3.0", help="asked v_z [m/s] ('plan': the law's own)"
    )
    parser.add_argument("--vx", default="", help="asked v_x [m/s] ('' the MPC's)")
    parser.add_argument("--crouch", default="0.02", help="takeoff_crouch [leg lengths]")
    parser.add_argument("--window", default="0.12", help="takeoff_window [s]")
    parser.add_argument("--after", type=float, default=0.25, help="run after the take-off [s]")
    parser.add_argument("--timed", default="0", help="takeoff_timed_push per point (0, 1 or 0,1)")
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    vx = [float(x) for x in args.vx.split(",")] if args.vx else [None]
    grid = [
        (args.scenario, args.scenario_text, args.flight, a, b, c, w, args.after, m)
        for a, b, c, w, m in itertools.product(
            vx,
            [None if x == "plan" else float(x) for x in args.vz.split(",")],
            [float(x) for x in args.crouch.split(",")],
            [float(x) for x in args.window.split(",")],
            [x.strip() == "1" for x in args.timed.split(",")],
        )
    ]
    print(
        "v_z asked | crouch | window | push start c_z, v_z | lowest c_z | lift-off t, c_z,"
        " v_x, v_z | four-off t, c_z, v_z | apex | roll, pitch at lift-off [deg] | |u| max"
        " | touchdown t, (c_x, c_z)",
        flush=True,
    )
    rows = []
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for r in pool.map(one_point, grid):
            rows.append(r)
            _print_row(r)
            if args.json:
                with open(args.json, "w") as fh:
                    json.dump(rows, fh, indent=1)
    if rows:
        r = rows[0]
        print(
            f"plan: take-off {r['plan_t']:.3f} s at c_z {r['plan_c_z']:.3f},"
            f" v = ({r['plan_v'][0]:.2f}, {r['plan_v'][2]:.2f}) m/s; touchdown"
            f" {r['plan_touchdown_t']:.3f} s at ({r['plan_touchdown_c'][0]:.3f},"
            f" {r['plan_touchdown_c'][2]:.3f})"
        )
    return 0


def _print_row(r: dict) -> None:
    """One grid point's line of the table."""
    asked = "plan" if r["v_z_asked"] is None else f"{r['v_z_asked']:.2f}"
    timed = " timed" if r.get("timed") else ""
    head = f"{asked} | {r['crouch']:.3f} | {r['window']:.2f}{timed} | "
    if "liftoff_v" not in r:
        print(head + f"no flight {r['fell']}", flush=True)
        return
    lv, ov = r["liftoff_v"], r["off_v"]
    print(
        head + f"{r['start_c_z']:.3f}, {r['start_v_z']:+.2f} | {r['low_c_z']:.3f} | "
        f"{r['liftoff_t']:.3f}, {r['liftoff_c_z']:.3f}, {lv[0]:.2f}, {lv[2]:.2f} | "
        f"{r['off_t']:.3f}, {r['off_c_z']:.3f}, {ov[2]:.2f} | {r['apex']:.3f} | "
        f"{r['rpy_liftoff_deg'][0]:+.1f}, {r['rpy_liftoff_deg'][1]:+.1f} | "
        f"{r['u_max']:.2f} | {r['touchdown_t']:.3f}, ({r['touchdown_c'][0]:.3f},"
        f" {r['touchdown_c'][2]:.3f}) {r['fell']}",
        flush=True,
    )


if __name__ == "__main__":
    raise SystemExit(main())
