"""Whether the robot's legs can reach the long-term plan's take-offs, and how the MPC
plans the landing stances, for a jump onto a step (step_transition).

Part 1 (the plan alone, no simulation): per planned flight, the stance pair's feet
(the plan's foothold ± half its support line, on the terrain, at the foot sphere's
centre), the hips of the standing robot placed at the plan's take-off CoM with a level
torso at the plan's heading, and each hip-foot distance against the straight leg's
length L. The point-mass plan bounds ||c - p|| by Eq. (9) from the pair's foothold,
whose height on a pair straddling the step's edge is the mean of its two levels
(Eq. 15's pair rule), so the foot on the lower level is about half the step height
farther from its hip than Eq. (9) sees. Also printed: the highest CoM (same x-y,
level torso) at which every stance leg still reaches its foot, and the nose-up pitch
that would bring the lowest hip down to its foot's reach at the plan's CoM, and the
highest CoM with the torso at the controller's largest terrain pitch (a pair on two
levels only). Last, the slack Eq. (10)'s step box leaves the two steps that cross the
edge (`edge_crossing_slack`).

Part 2 (`--run`, the closed loop under full physics, as `jump_diagnosis.py`): per
control period in the stance after each planned flight, the MPC's Eq. (9) r_low for
that stance (relaxed from the measured landing, `step_guess.landing_leg_length_min`),
the measured leg length ||c - p|| and the range it plans over the stance (or why it failed),
and per flight the measured take-off (height, vertical velocity, the stance legs'
reach as a fraction of L).

Examples:
  python benchmarks/straddle_takeoff_check.py
  python benchmarks/straddle_takeoff_check.py --run --duration 3.5
"""

from __future__ import annotations

import jump_diagnosis
import numpy as np
from jump_diagnosis import diagnosis_case, diagnosis_parser, record, report
from pydrake.multibody.plant import MultibodyPlant

from drake_locomotion.gait import aerial_spans
from drake_locomotion.multibody_world import standing_com_offset
from drake_locomotion.point_mass import rotation_z
from drake_locomotion.quadruped import add_quadruped, robot_in_plant
from drake_locomotion.systems.controller_gains import ControllerGains
from drake_locomotion.terrain import TerrainModel


def standing_geometry():
    """(hips relative to the point-mass CoM in the base frame (4, 3), straight leg
    length L, foot radius) of the built-in robot standing, torso level [m]."""
    plant = MultibodyPlant(time_step=0.0)
    add_quadruped(plant)
    plant.Finalize()
    parts = robot_in_plant(plant)
    ctx = plant.CreateDefaultContext()
    com = plant.CalcCenterOfMassPositionInWorld(ctx, [parts.model])
    com = com + (0.0, 0.0, standing_com_offset(plant))
    hips, feet = [], []
    for names, foot in zip(parts.description.leg_joints, parts.feet):
        hip_body = plant.GetJointByName(names[0], parts.model).child_body()
        hips.append(plant.EvalBodyPoseInWorld(ctx, hip_body).translation() - com)
        feet.append(foot)
    # The straight leg: every joint of the first leg at zero.
    for name in parts.description.leg_joints[0]:
        plant.GetJointByName(name, parts.model).set_angle(ctx, 0.0)
    hip_body = plant.GetJointByName(parts.description.leg_joints[0][0], parts.model).child_body()
    hip = plant.EvalBodyPoseInWorld(ctx, hip_body).translation()
    foot = plant.EvalBodyPoseInWorld(ctx, feet[0]).translation()
    return np.array(hips), float(np.linalg.norm(foot - hip)), parts.description.foot_radius


def _signed_rise(hip, foot, reach: float) -> float:
    """How far `hip` may move straight up (negative: must move down) until
    |hip - foot| = reach [m] (-inf when the foot is out of reach sideways)."""
    d = np.asarray(hip, dtype=float) - np.asarray(foot, dtype=float)
    disc = reach * reach - float(d[:2] @ d[:2])
    if disc <= 0.0:
        return -np.inf
    return float(np.sqrt(disc)) - float(d[2])


def plan_takeoff_reach(
    plan, terrain, hips_b, leg: float, radius: float, pitch: float
) -> list[dict]:
    """Per planned flight, the stance pair's hip-foot distances at the plan's take-off
    (module docstring, part 1); `pitch` [rad]: a nose-up torso pitch for the second
    highest-CoM figure."""
    rows = []
    for k0, _k1 in aerial_spans(plan.step_of_sample):
        j = int(plan.step_of_sample[k0 - 1])
        c = np.asarray(plan.com_position[k0], dtype=float)
        R = rotation_z(float(plan.headings[j]))
        hips = c + hips_b @ R.T
        half = 0.5 * np.asarray(plan.support_lines[j], dtype=float)
        pair = []
        for sign in (1.0, -1.0):
            q = np.asarray(plan.footholds[j], dtype=float)[:2] + sign * half[:2]
            foot = np.array([q[0], q[1], float(terrain.height(q[0], q[1])) + radius])
            i = int(np.argmin(np.linalg.norm(hips[:, :2] - foot[:2], axis=1)))
            pair.append((i, foot, float(np.linalg.norm(hips[i] - foot))))
        rise = min(_signed_rise(hips[i], foot, leg) for i, foot, _ in pair)
        # The same with the torso pitched nose-up by `pitch` (about its lateral axis).
        s, co = np.sin(pitch), np.cos(pitch)
        Ry = np.array([[co, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, co]])
        tilted = c + hips_b @ (R @ Ry).T
        rise_pitched = min(_signed_rise(tilted[i], foot, leg) for i, foot, _ in pair)
        # Nose-up pitch θ lowers a hip at x_b behind the CoM by about x_b sin θ.
        low = max(pair, key=lambda item: item[2])
        excess = low[2] - leg
        back = -float(hips_b[low[0], 0])
        needed = (
            float(np.degrees(np.arcsin(min(1.0, excess / back))))
            if excess > 0 and back > 0
            else 0.0
        )
        rows.append(
            {
                "t": float(plan.times[k0]),
                "step": j,
                "c": c,
                "v_z": float(plan.com_velocity[k0, 2]),
                "pair": pair,
                "z_max": float(c[2] + rise),
                "pitch_needed_deg": needed,
                "z_max_pitched": float(c[2] + rise_pitched),
            }
        )
    return rows


LEGS = ("FL", "FR", "HL", "HR")


def print_plan_rows(rows, leg: float, pitch: float) -> None:
    for n, row in enumerate(rows):
        feet = ", ".join(
            f"{LEGS[i]} at ({foot[0]:.2f}, {foot[2]:.3f}): {dist:.3f} m = {dist / leg:.2f} L"
            for i, foot, dist in row["pair"]
        )
        print(
            f"flight {n}: plan take-off {row['t']:.3f} s from step {row['step']},"
            f" c = ({row['c'][0]:.3f}, {row['c'][2]:.3f}), v_z {row['v_z']:.2f} m/s"
        )
        print(f"    hip-foot (level torso, foot centre x, z): {feet}")
        print(
            f"    highest CoM every stance leg reaches: {row['z_max']:.3f} m"
            f" ({row['z_max'] - row['c'][2]:+.3f} against the plan's)"
            + (
                f"; or a nose-up pitch of {row['pitch_needed_deg']:.1f} deg at the plan's CoM"
                if row["pitch_needed_deg"] > 0
                else ""
            )
        )
        if abs(row["pair"][0][1][2] - row["pair"][1][1][2]) < 1e-6:
            continue  # one level: the controller does not pitch the torso
        print(
            f"    ... with the torso {np.degrees(pitch):.1f} deg nose-up (max_terrain_pitch):"
            f" {row['z_max_pitched']:.3f} m ({row['z_max_pitched'] - row['c'][2]:+.3f})"
        )


def mpc_landing_probe(mpc, plan) -> list[str]:
    """Wraps `mpc` (an Mpc) so that each solve in a stance right after a planned flight
    appends a line (module docstring, part 2) to the returned list."""
    lines: list[str] = []
    specs = []
    build_spec, solve = mpc._spec, mpc.solve

    def spec_logged(*args, **kwargs):
        spec = build_spec(*args, **kwargs)
        specs.append(spec)
        return spec

    def solve_logged(state, com_position, com_velocity, *args, **kwargs):
        out = solve(state, com_position, com_velocity, *args, **kwargs)
        after_flight = state.plan_step > 0 and mpc._step_layout(state.plan_step - 1)[1] > 0
        sol = out[1]
        if not specs or not after_flight or not sol.in_stance:
            return out
        spec = specs[-1]
        r_low = spec.first_step_leg_length_min
        fixed = spec.fixed_first_foothold
        measured = np.nan if fixed is None else float(np.linalg.norm(com_position - fixed))
        text = (
            f"  {sol.time:.3f} s step {state.step}: r_low"
            f" {'-' if r_low is None else f'{r_low:.3f}'}, measured ||c - p|| {measured:.3f}"
            f" (c_z {com_position[2]:.3f}, v_z {com_velocity[2]:+.2f},"
            f" foothold z {np.nan if fixed is None else fixed[2]:.3f})"
        )
        if sol.success:
            h = sol.horizon
            first = np.flatnonzero(np.asarray(h.step_of_sample) == 0)
            r = np.linalg.norm(h.com_position[first] - h.footholds[0], axis=1)
            text += f"; plans {r.min():.3f}-{r.max():.3f} in the stance"
        else:
            text += f"; failed ({sol.status[:40]})"
        lines.append(text)
        return out

    mpc._spec, mpc.solve = spec_logged, solve_logged
    return lines


def edge_crossing_slack(scenario, plan) -> str:
    """How much Eq. (10)'s step box leaves the two steps that cross the edge: the last
    pair with both feet on the ground has its foothold at most step_x - margin - h (its
    front foot off the edge band), the first with both on the top at least
    step_x + margin + h (h: half the pair's length along x), so the two steps from one
    to the other (one straddling pair between) cover at least 2 (margin + h), against
    2 l_upp; and the plan's own steps."""
    t, r = scenario.terrain, scenario.robot
    h = 0.5 * float(np.max(np.abs(np.asarray(plan.support_lines)[:, 0])))
    low, high = t.step_x - t.step_edge_margin - h, t.step_x + t.step_edge_margin + h
    steps = np.diff(np.asarray(plan.footholds)[:, 0])
    across = [
        f"{s:.3f}"
        for s, a in zip(steps, np.asarray(plan.footholds)[:-1, 0])
        if low - 0.01 < a < high - 0.01
    ]
    return (
        f"edge crossing: last all-ground foothold <= {low:.3f} m, first all-top >= {high:.3f} m:"
        f" two steps of at least {high - low:.3f} m against 2 l_upp ="
        f" {2 * r.step_forward_max:.3f} m (slack {2 * r.step_forward_max - (high - low):+.3f} m);"
        " the plan's steps from there:"
        f" {', '.join(across)} m"
    )


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 3.5, gains=False)
    parser.set_defaults(scenario="step_transition")
    parser.add_argument("--run", action="store_true", help="also the closed loop (part 2)")
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    terrain = TerrainModel(scenario.terrain)
    hips_b, leg, radius = standing_geometry()
    print(
        f"straight leg L = {leg:.3f} m; Eq. (9): r in [{scenario.robot.leg_length_min},"
        f" {scenario.robot.leg_length_max}] m from the pair's foothold"
    )
    pitch = ControllerGains().max_terrain_pitch
    rows = plan_takeoff_reach(plan, terrain, hips_b, leg, radius, pitch)
    print_plan_rows(rows, leg, pitch)
    print(edge_crossing_slack(scenario, plan))
    if not args.run:
        return 0
    probe: list[list[str]] = []
    build = jump_diagnosis._build

    def build_probed(*a, **k):
        diagram, loop = build(*a, **k)
        probe.append(mpc_landing_probe(loop.mpc.mpc, plan))
        return diagram, loop

    jump_diagnosis._build = build_probed
    try:
        log = record(scenario, plan, args.duration, False)
    finally:
        jump_diagnosis._build = build
    print(log["fell"] or f"no fall in {args.duration} s")
    print("MPC periods in the stance after a planned flight:")
    print("\n".join(probe[0]) if probe and probe[0] else "  none")
    for n, row in enumerate(report(plan, log, terrain)):
        if "takeoff_t" not in row:
            continue
        print(
            f"flight {n}: run take-off {row['takeoff_t']:.3f} s, c_z {row['c'][2]:.3f}"
            f" (plan {row['plan_c'][2]:.3f}), v_z {row['v'][2]:.2f} (plan"
            f" {row['plan_v'][2]:.2f}) m/s, stance legs' reach at take-off"
            f" {np.round(row['reach'], 2).tolist()} L"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
