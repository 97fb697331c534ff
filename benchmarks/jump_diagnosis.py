"""Per-flight diagnosis of a jump under full physics: runs a scenario's reactive loop
on the multibody robot (`build_multibody_diagram`, or the long-term plan played back
with `--playback`) and prints, per planned flight, the planned and measured take-off
(time, CoM velocity), each stance leg's hip-foot distance against the straight leg's
length at take-off, the touchdown (time and the feet that touched first), the flight's
apex against the plan's, and the share of control ticks with a saturated joint in the
0.1 s before take-off and after touchdown.

Examples:
  python benchmarks/jump_diagnosis.py --scenario jump_slope --duration 2.5
  python benchmarks/jump_diagnosis.py --scenario step_transition --duration 4.5
"""

from __future__ import annotations

import argparse

import numpy as np
from multibody_scenarios import case_scenario
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_locomotion.diagrams.multibody import add_multibody_loop, build_multibody_diagram
from drake_locomotion.gait import aerial_spans
from drake_locomotion.multibody_world import standing_positions_for_plan
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.quadruped import robot_in_plant
from drake_locomotion.simulation import (
    FALL_TILT_DEG,
    FALL_TORSO_HEIGHT_FRACTION,
    closed_loop_timing,
    torso_ground,
)
from drake_locomotion.systems.plan_source import PlanSource
from drake_locomotion.systems.quadruped_controller import ControllerGains
from drake_locomotion.terrain import TerrainModel

# A foot counts as on the ground below this gap [m] (simulation.FLIGHT_FOOT_GAP).
GAP = 0.004


def _build(scenario, plan, terrain, playback: bool, gains=None):
    if not playback:
        built = build_multibody_diagram(scenario, plan, terrain, gains=gains)
        built.loop.mpc = built.planner.mpc
        return built.diagram, built.loop
    builder = DiagramBuilder()
    loop = add_multibody_loop(builder, scenario, terrain, gains=gains)
    loop.plant.SetDefaultPositions(standing_positions_for_plan(loop.plant, plan, scenario, terrain))
    source = builder.AddSystem(PlanSource(plan))
    builder.Connect(source.mpc_solution_output, loop.controller.mpc_solution_input)
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    builder.Connect(zero.get_output_port(), loop.perturbation.disturbance_input)
    return builder.Build(), loop


def simulator(scenario, plan, playback: bool, gains=None):
    """The loop of `_build` in a Simulator: (terrain, loop, simulator, the plant's and
    the controller's contexts, the robot's parts in the plant)."""
    terrain = TerrainModel(scenario.terrain)
    diagram, loop = _build(scenario, plan, terrain, playback, gains)
    sim = Simulator(diagram)
    context = sim.get_mutable_context()
    pc = loop.plant.GetMyContextFromRoot(context)
    cc = loop.controller.GetMyContextFromRoot(context)
    return terrain, loop, sim, pc, cc, robot_in_plant(loop.plant)


def _contact_forces(plant, pc, feet) -> np.ndarray:
    """The ground's force on each foot (4, 3) from the plant's contact results [N]."""
    out = np.zeros((4, 3))
    index = {foot.index(): i for i, foot in enumerate(feet)}
    results = plant.get_contact_results_output_port().Eval(pc)
    for k in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(k)
        f = info.contact_force()  # on body B, from A
        if info.bodyB_index() in index:
            out[index[info.bodyB_index()]] += f
        elif info.bodyA_index() in index:
            out[index[info.bodyA_index()]] -= f
    return out


def record_with_mpc_solve(scenario, plan, duration: float, solve) -> dict:
    """`record` (no playback) with `Mpc.solve` replaced by `solve` for the run, and
    restored after it."""
    from drake_locomotion.reactive import mpc as mpc_module

    original = mpc_module.Mpc.solve
    mpc_module.Mpc.solve = solve
    try:
        return record(scenario, plan, duration, playback=False)
    finally:
        mpc_module.Mpc.solve = original


def record(scenario, plan, duration: float, playback: bool, gains=None) -> dict:
    """Logs of the run at every plant step: time, point-mass CoM and velocity, per foot
    the gap to the ground, the hip-foot distance, the controller's stance, and the
    largest |u| / limit per leg."""
    terrain, loop, sim, pc, cc, parts = simulator(scenario, plan, playback, gains)
    context = sim.get_mutable_context()
    plant, ctrl = loop.plant, loop.controller
    r = parts.description.foot_radius
    hips = [
        plant.GetJointByName(names[0], parts.model).child_body()
        for names in parts.description.leg_joints
    ]
    offset = ctrl.com_height_offset
    limits = ctrl.effort_limits
    dt = scenario.simulation.multibody_time_step
    log = {
        k: []
        for k in (
            "t",
            "c",
            "v",
            "gap",
            "reach",
            "stance",
            "sat",
            "u",
            "fz",
            "rpy",
            "ref",
            "w",
            "L",
            "p",
            "hip",
            "grf",
            "real",
        )
    }
    fall_height = FALL_TORSO_HEIGHT_FRACTION * scenario.robot.nominal_com_height
    sim.Initialize()
    t = 0.0
    fell = ""
    mpc = getattr(loop, "mpc", None)
    statuses, last = [], None
    while t < duration - 1e-9:
        t += dt
        sim.AdvanceTo(t)
        c = plant.CalcCenterOfMassPositionInWorld(pc) + (0.0, 0.0, offset)
        v = plant.CalcCenterOfMassTranslationalVelocityInWorld(pc)
        gap, reach = np.zeros(4), np.zeros(4)
        log["p"].append([plant.EvalBodyPoseInWorld(pc, f).translation() for f in parts.feet])
        log["hip"].append([plant.EvalBodyPoseInWorld(pc, h).translation() for h in hips])
        for i, (foot, hip) in enumerate(zip(parts.feet, hips)):
            p = plant.EvalBodyPoseInWorld(pc, foot).translation()
            h = plant.EvalBodyPoseInWorld(pc, hip).translation()
            gap[i] = p[2] - r - float(terrain.height(p[0], p[1]))
            reach[i] = np.linalg.norm(p - h) / ctrl._leg_length
        u = np.abs(ctrl.actuation_output.Eval(cc)) / limits
        stance = cc.get_discrete_state(1).value().copy()
        log["t"].append(t)
        if mpc is not None:
            sol = mpc.get_solution(mpc.GetMyContextFromRoot(context))
            if sol is not None and sol is not last:
                last = sol
                if not sol.success:
                    statuses.append(f"{t:.3f} {sol.status[:90]}")
        log["c"].append(c)
        log["v"].append(v)
        log["gap"].append(gap)
        log["reach"].append(reach)
        log["stance"].append(stance)
        log["sat"].append(u.reshape(4, 3).max(axis=1))
        log["u"].append(u)
        log["fz"].append(ctrl.last_grf[:, 2].copy())
        log["grf"].append(ctrl.last_grf.copy())
        log["real"].append(_contact_forces(plant, pc, parts.feet))
        log["ref"].append(ctrl.last_reference.copy())
        X = plant.EvalBodyPoseInWorld(pc, parts.base)
        log["rpy"].append(RollPitchYaw(X.rotation()).vector())
        log["w"].append(plant.EvalBodySpatialVelocityInWorld(pc, parts.base).rotational())
        com = plant.CalcCenterOfMassPositionInWorld(pc)
        log["L"].append(plant.CalcSpatialMomentumInWorldAboutPoint(pc, com).rotational())
        # The fall check of simulation.run (multibody).
        torso = X.translation()
        R = X.rotation().matrix()
        tilt = max(abs(float(v)) for v in log["rpy"][-1][:2])
        if torso[2] - torso_ground(
            terrain, torso, R, scenario.robot.hip_half_length
        ) < fall_height or tilt > np.radians(FALL_TILT_DEG):
            fell = f"fell at {t:.3f}"
            break
    out = {k: np.array(val) for k, val in log.items()}
    out["fell"] = fell
    out["statuses"] = statuses
    out["landing_solves"] = list(getattr(ctrl, "landing_solves", []))
    if mpc is not None:
        out["mpc_failures"] = np.array(
            mpc.get_stats(mpc.GetMyContextFromRoot(context)).failure_times
        )
    return out


def planned_flights(plan) -> list[tuple[int, int]]:
    """(first aerial knot, first knot of the next stance) of each flight of the plan."""
    return aerial_spans(plan.step_of_sample)


def flown_flights(log) -> list[tuple[int, int]]:
    """(first, one past the last) index into `log["t"]` of each flight of the run: the
    runs of more than 5 records with every foot off the ground (gap >= GAP)."""
    idx = np.flatnonzero(~(log["gap"] < GAP).any(axis=1))
    if idx.size == 0:
        return []
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    return [(int(r[0]), int(r[-1]) + 1) for r in runs if r.size > 5]


def report(plan, log, terrain) -> list[dict]:
    t = log["t"]
    on = log["gap"] < GAP
    airborne = ~on.any(axis=1)
    rows = []
    for k0, k1 in planned_flights(plan):
        tp0, tp1 = float(plan.times[k0]), float(plan.times[min(k1, len(plan.times) - 1)])
        if tp0 > t[-1]:
            break
        near = np.where(airborne & (t > tp0 - 0.2) & (t < tp1 + 0.1))[0]
        row = {
            "plan_takeoff_t": tp0,
            "plan_touchdown_t": tp1,
            "plan_v": np.asarray(plan.com_velocity[k0]),
            "plan_c": np.asarray(plan.com_position[k0]),
        }
        if near.size:
            i0 = near[0]
            run = np.split(near, np.where(np.diff(near) > 1)[0] + 1)[0]
            i1 = run[-1] + 1
            row.update(
                takeoff_t=float(t[i0]),
                v=log["v"][i0],
                c=log["c"][i0],
                reach=log["reach"][i0 - 1],
                touchdown_t=float(t[min(i1, len(t) - 1)]),
                touch_feet=[int(j) for j in np.where(on[min(i1, len(t) - 1)])[0]],
                apex=float(
                    max(
                        log["c"][j, 2] - float(terrain.height(*log["c"][j, :2]))
                        for j in range(i0, min(i1, len(t)))
                    )
                ),
            )
            pre = (t > t[i0] - 0.1) & (t <= t[i0])
            post = (t >= t[min(i1, len(t) - 1)]) & (t < t[min(i1, len(t) - 1)] + 0.1)
            row["sat_pre"] = float((log["sat"][pre].max(axis=1) > 0.999).mean())
            row["sat_post"] = float((log["sat"][post].max(axis=1) > 0.999).mean())
            # The torso's attitude and angular velocity and the centroidal angular
            # momentum (about the CoM, world frame) at take-off and at touchdown.
            j1 = min(i1, len(t) - 1)
            row["rpy_to"], row["rpy_td"] = log["rpy"][i0], log["rpy"][j1]
            row["w_to"], row["w_td"] = log["w"][i0], log["w"][j1]
            row["L_to"], row["L_td"] = log["L"][i0], log["L"][j1]
            # Largest leg extension over the push-off (0.15 s before the plan's take-off).
            # A take-off more than 0.15 s early has no such window: NaN.
            push = (t > tp0 - 0.15) & (t <= t[i0])
            reach = log["reach"]
            row["max_reach_push"] = (
                reach[push].max(axis=0) if push.any() else np.full(reach.shape[1:], np.nan)
            )
        rows.append(row)
    return rows


# A loaded foot slides when faster than this along the ground [m/s] ...
SLIP_SPEED = 0.05
# ... under a normal force above this [N].
LOADED = 20.0
JOINTS = ("hip_aa", "hip_fe", "knee")


def episodes(mask: np.ndarray, gap: int = 3, shortest: int = 5) -> list[np.ndarray]:
    """The runs of True in `mask` (indices; runs closer than `gap` merged, shorter than
    `shortest` dropped)."""
    idx = np.where(mask)[0]
    if idx.size == 0:
        return []
    runs = np.split(idx, np.where(np.diff(idx) > gap)[0] + 1)
    return [r for r in runs if len(r) >= shortest]


def slips(log, terrain) -> list[str]:
    """Per foot, the episodes in which it slides while loaded (the plant's contact
    force on it): time span, largest sliding speed, the mean and least ratio of the
    ground's tangential to normal force (μ = 0.8 would hold it)."""
    t, p, real = log["t"], log["p"], log["real"]
    v = np.gradient(p, t, axis=0)
    lines = []
    for leg in range(4):
        n = np.array(terrain.normal(p[:, leg, 0], p[:, leg, 1]), dtype=float).reshape(-1, 3)
        fn = np.einsum("ij,ij->i", real[:, leg], n)
        ft = np.linalg.norm(real[:, leg] - fn[:, None] * n, axis=1)
        vn = np.einsum("ij,ij->i", v[:, leg], n)
        vt = np.linalg.norm(v[:, leg] - vn[:, None] * n, axis=1)
        for r in episodes((fn > LOADED) & (vt > SLIP_SPEED)):
            ratio = ft[r] / fn[r]
            lines.append(
                f"  foot {leg} slides {t[r[0]]:.3f}-{t[r[-1]]:.3f} s: up to {vt[r].max():.2f}"
                f" m/s, |f_t|/f_n mean {ratio.mean():.2f} least {ratio.min():.2f}"
            )
    return lines


def saturations(log) -> list[str]:
    """The episodes in which a joint's torque is at its effort limit, in time order."""
    t, u = log["t"], log["u"]
    found = []
    for j in range(u.shape[1]):
        for r in episodes(u[:, j] > 0.999, shortest=2):
            stance = log["stance"][r[0]].astype(bool)
            what = "stance" if stance[j // 3] else "swing"
            found.append(
                (
                    t[r[0]],
                    f"  leg {j // 3} {JOINTS[j % 3]} at its limit"
                    f" {t[r[0]]:.3f}-{t[r[-1]]:.3f} s ({what})",
                )
            )
    return [line for _, line in sorted(found)]


def diagnosis_parser(doc: str, duration: float, gains: bool = True) -> argparse.ArgumentParser:
    """The arguments every jump diagnosis takes: --scenario (a case of
    multibody_scenarios), --duration [s] (default `duration`), --scenario_text (YAML
    merged over the case) and, with `gains`, --gains (`gains_from_text`); `doc` is the
    script's help text."""
    parser = argparse.ArgumentParser(
        description=doc, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="jump_slope")
    parser.add_argument("--duration", type=float, default=duration)
    parser.add_argument("--scenario_text", default="{}")
    if gains:
        parser.add_argument(
            "--gains", default="", help="ControllerGains overrides, e.g. stance_slip_kd=0,x=1"
        )
    return parser


def diagnosis_case(args):
    """(scenario, long-term plan) of a diagnosis's --scenario and --scenario_text, as
    the closed loop runs them (`simulation.closed_loop_timing`): a plan whose step
    durations were decisions (step_emergent) runs at its solved durations rounded to
    the MPC's samples, as `simulation.run` (the table's runs) does."""
    scenario = case_scenario(args.scenario, args.scenario_text)
    scenario, plan = closed_loop_timing(scenario, plan_long_term(scenario, name=args.scenario).plan)
    if plan is None:
        raise SystemExit(f"{args.scenario}: the plan at its solved durations did not solve")
    return scenario, plan


def gains_from_text(text: str) -> ControllerGains:
    """ControllerGains with the overrides of `text`, "name=value,name=value" ("" for the
    defaults)."""
    pairs = (item.split("=") for item in text.split(",") if item)
    return ControllerGains(**{key: float(value) for key, value in pairs})


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 2.5)
    parser.add_argument("--playback", action="store_true", help="the plan, no MPC")
    parser.add_argument("--npz", default=None, help="also save the logs and the plan here")
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    terrain = TerrainModel(scenario.terrain)
    log = record(scenario, plan, args.duration, args.playback, gains_from_text(args.gains))
    print(log["fell"] or f"no fall in {args.duration} s")
    if len(log["c"]):
        error = np.hypot(*(np.asarray(log["c"][-1])[:2] - scenario.task.target[:2]))
        print(f"CoM to the target at the end: {error:.3f} m")
        tilt = np.degrees(np.abs(np.asarray(log["rpy"])[:, :2]).max())
        print(f"largest roll/pitch: {tilt:.1f} deg")
    if "mpc_failures" in log:
        print("MPC failures at", np.round(log["mpc_failures"], 2).tolist())
        print("\n".join(log["statuses"][:12]))
    for solve in log["landing_solves"]:
        print(
            f"landing solve at {solve['t']:.3f} s (touchdown {solve['touchdown']:.3f}):"
            f" line offset {100 * solve['offset']:+.2f} cm, converged {solve['converged']},"
            f" {1e3 * solve['cpu']:.1f} ms CPU; across the line v at touchdown"
            f" {solve['v_touchdown'] @ solve['normal']:+.2f}, target"
            f" {solve['v_target'] @ solve['normal']:+.2f} m/s at {solve['takeoff']:.3f} s"
            + (
                ""
                if solve["v_predicted"] is None
                else f", predicted {solve['v_predicted'] @ solve['normal']:+.2f}"
            )
            + f", impact {solve['impact_jump']:+.3f}, n = {np.round(solve['normal'][:2], 2)}"
        )
    if args.npz:
        np.save(args.npz.replace(".npz", "_landings.npy"), log["landing_solves"], allow_pickle=True)
    if args.npz:
        ts = log["t"]
        planned = np.array([np.concatenate(plan.sample(min(t, plan.duration))) for t in ts])
        np.savez(
            args.npz,
            plan=planned,
            **{k: v for k, v in log.items() if k not in ("fell", "statuses", "landing_solves")},
        )
    log.pop("mpc_failures", None)
    log.pop("landing_solves")
    print("loaded feet sliding (the plant's contact forces):")
    print("\n".join(slips(log, terrain)) or "  none")
    print("joints at their effort limit:")
    print("\n".join(saturations(log)) or "  none")
    for i, row in enumerate(report(plan, log, terrain)):
        pv = row["plan_v"]
        print(
            f"flight {i}: plan take-off {row['plan_takeoff_t']:.3f} v=({pv[0]:.2f},{pv[2]:.2f})"
            f" c_z={row['plan_c'][2]:.3f}",
            end="",
        )
        if "takeoff_t" not in row:
            print("  run: no flight")
            continue
        v = row["v"]
        print(
            f" | run {row['takeoff_t']:.3f} v=({v[0]:.2f},{v[1]:.2f},{v[2]:.2f})"
            f" c_z={row['c'][2]:.3f} apex {row['apex']:.3f}"
            f" td {row['touchdown_t']:.3f} (plan {row['plan_touchdown_t']:.3f})"
            f" feet {row['touch_feet']}\n    reach@TO {np.round(row['reach'], 3)}"
            f" max push {np.round(row['max_reach_push'], 3)}"
            f" sat pre {row['sat_pre']:.2f} post {row['sat_post']:.2f}"
        )
        deg = np.degrees
        print(
            f"    roll/pitch [deg] TO {np.round(deg(row['rpy_to'][:2]), 1)}"
            f" TD {np.round(deg(row['rpy_td'][:2]), 1)}"
            f" | w [deg/s] TO {np.round(deg(row['w_to']), 0)} TD {np.round(deg(row['w_td']), 0)}"
            f" | L [N m s] TO {np.round(row['L_to'], 2)} TD {np.round(row['L_td'], 2)}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
