"""Does a loaded foot obey Coulomb friction in the multibody plant? A minimal check of
the "loaded feet sliding with zero tangential force" finding of `jump_diagnosis.py`.

A free sphere of the foot's radius and mass is pressed onto the ground of a scenario
(the plant of `multibody_world.multibody_plant_config`, the ground of
`add_terrain_geometry`, the foot's friction μ = `robot.friction_coefficient`) by an
applied force whose normal part rises and falls like a push-off, f_n(t) = F sin(π t/T)
on 0 <= t <= T, with a tangential part ρ f_n(t), ρ < μ: Coulomb friction holds the
sphere still. Per discrete contact approximation (lagged, similar, tamsi) and push-off
time T it prints the plant's contact results while loaded (f_n > 20 N): the least and
mean |f_t|/f_n, the largest slip speed at the contact point (the plant's
`slip_speed`) and the sphere's largest speed along the ground.

`--contact` sets the contact parameters of every geometry explicitly
(point_contact_stiffness [N/m] and hunt_crossley_dissipation [s/m]), e.g.
`--contact 1e6,50` (Drake's defaults, which the plant uses: the same output as without)
or `--contact 1e6,1`.

`--run CASE` also checks a closed-loop multibody run of a `multibody_scenarios` case
(the loop of `jump_diagnosis`, up to `--duration`, `--scenario_text` merged over it,
`--contact` set on its SceneGraph context): per foot, the loaded sliding episodes by the
sphere centre's speed along the ground (`jump_diagnosis.slips`'s measure, which counts
the rolling of the foot) and by the plant's slip speed at the contact point, with the
force ratio, the number of contact pairs and the separation speed.

Examples:
  python benchmarks/contact_friction_check.py
  python benchmarks/contact_friction_check.py --contact 1e6,1
  python benchmarks/contact_friction_check.py --periods 0.1 --run jump_slope
  python benchmarks/contact_friction_check.py --periods 0.1 --run jump_slope
      --scenario_text '{simulation: {contact_approximation: similar}}'
"""

from __future__ import annotations

import argparse
import dataclasses

import jump_diagnosis
import numpy as np
from multibody_scenarios import case_scenario
from pydrake.common.value import AbstractValue
from pydrake.geometry import ProximityProperties, RoleAssign, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    ExternallyAppliedSpatialForce_,
)
from pydrake.multibody.tree import (
    BodyIndex,
    JacobianWrtVariable,
    PrismaticJoint,
    SpatialInertia,
    UnitInertia,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_locomotion.multibody_world import (
    add_multibody_quadruped,
    add_terrain_geometry,
    multibody_plant_config,
    scene_graph_config,
)
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.quadruped import FOOT_RADIUS
from drake_locomotion.simulation import FALL_TILT_DEG

APPROXIMATIONS = ("lagged", "similar", "sap", "tamsi")
# Loaded: the plant's normal force above this [N] (jump_diagnosis.LOADED).
LOADED = 20.0
# The foot sphere's mass [kg] (a light foot: the applied force is the leg's push).
FOOT_MASS = 0.5
# SceneGraph's default point contact parameters per geometry (DefaultProximityProperties:
# point_stiffness [N/m], hunt_crossley_dissipation [s/m]), which every geometry of the
# plant gets: combined k = 5e5 N/m, d = 50 s/m (`simulation.contact_dissipation` sets d).
DEFAULT_CONTACT = (1.0e6, 50.0)


class PushOff(LeafSystem):
    """The applied force on the sphere: -f_n(t) ẑ + ρ f_n(t) x̂, f_n = F sin(π t/T) on
    [t0, t0 + T], zero elsewhere."""

    def __init__(self, body_index, peak: float, period: float, ratio: float, t0: float):
        super().__init__()
        self._args = (body_index, peak, period, ratio, t0)
        self.DeclareAbstractOutputPort(
            "force",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce_[float]()]),
            self._calc,
        )

    def _calc(self, context, output) -> None:
        body_index, peak, period, ratio, t0 = self._args
        s = (context.get_time() - t0) / period
        fn = peak * np.sin(np.pi * s) if 0.0 <= s <= 1.0 else 0.0
        force = ExternallyAppliedSpatialForce_[float]()
        force.body_index = body_index
        force.p_BoBq_B = np.zeros(3)
        force.F_Bq_W = SpatialForce(np.zeros(3), np.array([ratio * fn, 0.0, -fn]))
        output.set_value([force])


def set_contact(props: ProximityProperties, stiffness: float, dissipation: float) -> None:
    """Sets point_contact_stiffness and hunt_crossley_dissipation of `props`."""
    for name, value in (
        ("point_contact_stiffness", stiffness),
        ("hunt_crossley_dissipation", dissipation),
    ):
        if props.HasProperty("material", name):
            props.UpdateProperty("material", name, value)
        else:
            props.AddProperty("material", name, value)


def contact_roles(scene_graph, contact):
    """(geometry id, its proximity properties with (stiffness, dissipation) `contact`
    set) for every proximity geometry of `scene_graph`'s model."""
    inspector = scene_graph.model_inspector()
    for gid in inspector.GetAllGeometryIds():
        props = inspector.GetProximityProperties(gid)
        if props is not None:
            props = ProximityProperties(props)
            set_contact(props, *contact)
            yield gid, props


def set_all_contact(scene_graph, plant, root_context, contact) -> None:
    """Sets `contact` on every proximity geometry in the SceneGraph context of
    `root_context` (the diagram's)."""
    sg_context = scene_graph.GetMyMutableContextFromRoot(root_context)
    for gid, props in contact_roles(scene_graph, contact):
        scene_graph.AssignRole(sg_context, plant.get_source_id(), gid, props, RoleAssign.kReplace)


def heaviest_body_mass(scenario) -> float:
    """The largest body mass of the scenario's multibody robot plant [kg]."""
    plant, _, _ = add_multibody_quadruped(DiagramBuilder(), scenario)
    return max(plant.get_body(BodyIndex(i)).default_mass() for i in range(1, plant.num_bodies()))


def press(
    scenario,
    approximation: str,
    peak: float,
    period: float,
    ratio: float,
    contact,
    heaviest: float,
):
    """Simulates the sphere pressed by `PushOff` (after 0.2 s of settling) and returns
    per plant step from the push on: time, f_n, |f_t|, the plant's slip speed, the
    sphere's speed along the ground and the penetration depth."""
    sim_cfg = dataclasses.replace(scenario.simulation, contact_approximation=approximation)
    scenario = dataclasses.replace(scenario, simulation=sim_cfg)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        multibody_plant_config(scenario), scene_graph_config(scenario), builder
    )
    mu = float(scenario.robot.friction_coefficient)
    friction = CoulombFriction(mu, mu)
    add_terrain_geometry(plant, scenario.terrain, friction)
    # The foot translates only (x, then z): it cannot roll, so a tangential force that
    # friction holds leaves it still (a free sphere would roll, its centre moving).
    inertia = SpatialInertia(FOOT_MASS / 2, np.zeros(3), UnitInertia.SolidSphere(FOOT_RADIUS))
    slider = plant.AddRigidBody("slider", inertia)
    body = plant.AddRigidBody("foot", inertia)
    z0 = float(scenario.terrain.height) + FOOT_RADIUS
    plant.AddJoint(PrismaticJoint("x", plant.world_frame(), slider.body_frame(), [1.0, 0.0, 0.0]))
    plant.AddJoint(PrismaticJoint("z", slider.body_frame(), body.body_frame(), [0.0, 0.0, 1.0]))
    plant.RegisterCollisionGeometry(body, RigidTransform(), Sphere(FOOT_RADIUS), "foot", friction)
    # Drake estimates the default point contact stiffness and dissipation from the
    # heaviest body of the plant (MultibodyPlant::set_penetration_allowance): a body of
    # the robot's heaviest mass, welded far off, gives the probe the robot's defaults.
    ballast = plant.AddRigidBody(
        "ballast", SpatialInertia(heaviest, np.zeros(3), UnitInertia.SolidSphere(0.1))
    )
    plant.WeldFrames(plant.world_frame(), ballast.body_frame(), RigidTransform([0, 0, 10.0]))
    plant.Finalize()
    if contact is not None:
        for gid, props in list(contact_roles(scene_graph, contact)):
            scene_graph.AssignRole(plant.get_source_id(), gid, props, RoleAssign.kReplace)
    t0 = 0.2
    push = builder.AddSystem(PushOff(body.index(), peak, period, ratio, t0))
    builder.Connect(push.get_output_port(), plant.get_applied_spatial_force_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    context = sim.get_mutable_context()
    pc = plant.GetMyContextFromRoot(context)
    plant.SetPositions(pc, [0.0, z0])
    dt = scenario.simulation.multibody_time_step
    rows = []
    sim.Initialize()
    t = 0.0
    while t < t0 + period + 0.05:
        t += dt
        sim.AdvanceTo(t)
        results = plant.get_contact_results_output_port().Eval(pc)
        f = np.zeros(3)
        slip, depth = 0.0, 0.0
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            sign = 1.0 if info.bodyB_index() == body.index() else -1.0
            f += sign * info.contact_force()
            slip = max(slip, info.slip_speed())
            depth = max(depth, info.point_pair().depth)
        v = plant.EvalBodySpatialVelocityInWorld(pc, body).translational()
        rows.append((t, f[2], np.linalg.norm(f[:2]), slip, np.linalg.norm(v[:2]), depth))
    rows = np.array(rows)
    return rows[rows[:, 0] >= t0]


def summary(rows: np.ndarray) -> str:
    loaded = rows[rows[:, 1] > LOADED]
    if not len(loaded):
        return "never loaded"
    ratio = loaded[:, 2] / loaded[:, 1]
    peak = np.argmax(loaded[:, 1])
    return (
        f"peak f_n {loaded[peak, 1]:.0f} N at depth {1e3 * loaded[peak, 5]:.2f} mm; "
        f"|f_t|/f_n least {ratio.min():.2f} mean {ratio.mean():.2f},"
        f" slip up to {loaded[:, 3].max():.3f} m/s, sphere speed up to"
        f" {rows[:, 4].max():.3f} m/s"
    )


def state_normal_velocities(plant, pc, scene_graph, index) -> tuple[np.ndarray, np.ndarray]:
    """Per foot (`index`: foot body index -> leg), the penetration x0 and the normal
    velocity vn0 (> 0 separating) of its deepest contact at the plant's current state,
    the inputs of the lagged friction bound of the next step:
    vn0 = n̂ · J_C(q_{n+1}) v_{n+1}, the contact point C's velocity with the new
    configuration's Jacobian (Drake's DiscreteContactPair::vn0), not the velocity the
    previous solve held (J_C(q_n) v_{n+1}, the contact results' separation speed)."""
    depth, vn0 = np.zeros(4), np.full(4, np.nan)
    v = plant.GetVelocities(pc)
    inspector = scene_graph.model_inspector()
    query = plant.get_geometry_query_input_port().Eval(pc)
    W = plant.world_frame()
    for pair in query.ComputePointPairPenetration():
        bodies = [plant.GetBodyFromFrameId(inspector.GetFrameId(g)) for g in (pair.id_A, pair.id_B)]
        legs = [index.get(b.index()) for b in bodies]
        leg = legs[0] if legs[0] is not None else legs[1]
        if leg is None or pair.depth <= depth[leg]:
            continue
        p_WC = 0.5 * (pair.p_WCa + pair.p_WCb)
        velocity = []
        for body in bodies:
            p_BC = plant.EvalBodyPoseInWorld(pc, body).inverse() @ p_WC
            J = plant.CalcJacobianTranslationalVelocity(
                pc, JacobianWrtVariable.kV, body.body_frame(), p_BC, W, W
            )
            velocity.append(J @ v)
        # n̂_BA points from B into A: A's velocity relative to B along it separates.
        depth[leg] = pair.depth
        vn0[leg] = float((velocity[0] - velocity[1]) @ pair.nhat_BA_W)
    return depth, vn0


def lagged_friction_bound(mu, stiffness, dissipation, x0, vn0):
    """Drake's lagged bound of the friction force [N]: μ k x0 (1 - d vn0)₊ (SAP's
    Hunt-Crossley constraint, n0 = δt fe0 (1 - d vn0)₊ with fe0 = k x0)."""
    return mu * stiffness * x0 * np.clip(1.0 - dissipation * vn0, 0.0, None)


def run_contacts(scenario, duration: float, contact=None) -> dict:
    """Per plant step of a scenario's closed-loop multibody run (`jump_diagnosis`'s
    loop), per foot: the number of contact pairs, the ground's force on the foot summed
    over them (world frame), the largest plant slip and separation speeds and depth over
    its pairs, and the foot sphere centre's position. With `contact`, every geometry's
    (stiffness, dissipation) is set first."""
    plan = plan_long_term(scenario, name="contact_check").plan
    terrain, loop, sim, pc, _cc, parts = jump_diagnosis.simulator(scenario, plan, False)
    plant = loop.plant
    if contact is not None:
        set_all_contact(loop.scene_graph, plant, sim.get_mutable_context(), contact)
    index = {foot.index(): i for i, foot in enumerate(parts.feet)}
    dt = scenario.simulation.multibody_time_step
    keys = ("t", "pairs", "f", "slip", "sep", "depth", "p", "x0", "vn0")
    log = {k: [] for k in keys}
    log["tilted"] = []
    sim.Initialize()
    t = 0.0
    while t < duration - 1e-9:
        t += dt
        sim.AdvanceTo(t)
        results = plant.get_contact_results_output_port().Eval(pc)
        pairs, f = np.zeros(4), np.zeros((4, 3))
        slip, sep, depth = np.zeros(4), np.full(4, -np.inf), np.zeros(4)
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            if info.bodyB_index() in index:
                i, sign = index[info.bodyB_index()], 1.0
            elif info.bodyA_index() in index:
                i, sign = index[info.bodyA_index()], -1.0
            else:
                continue
            pairs[i] += 1
            f[i] += sign * info.contact_force()
            slip[i] = max(slip[i], info.slip_speed())
            sep[i] = max(sep[i], info.separation_speed())
            depth[i] = max(depth[i], info.point_pair().depth)
        p = [plant.EvalBodyPoseInWorld(pc, foot).translation() for foot in parts.feet]
        # The next step's lagged inputs per foot: x0 and vn0 from the state now.
        state_depth, vn0 = state_normal_velocities(plant, pc, loop.scene_graph, index)
        for key, value in zip(keys, (t, pairs, f, slip, sep, depth, p, state_depth, vn0)):
            log[key].append(value)
        X = plant.EvalBodyPoseInWorld(pc, parts.base)
        torso = X.translation()
        tilt = np.degrees(np.abs(RollPitchYaw(X.rotation()).vector()[:2])).max()
        if tilt > FALL_TILT_DEG and not log["tilted"]:
            log["tilted"] = [t]
        if torso[2] - float(terrain.height(torso[0], torso[1])) < 0.3:
            break
    out = {k: np.array(v) for k, v in log.items()}
    out["terrain"] = terrain
    out["tilted"] = log["tilted"][0] if log["tilted"] else None
    return out


def run_report(log: dict, contact=None, mu: float = 0.8) -> list[str]:
    """Per foot, the loaded sliding episodes two ways: `jump_diagnosis.slips`'s (the
    sphere centre's speed along the ground, np.gradient of its position) and the
    plant's own slip speed at the contact point, with |f_t|/f_n and the separation
    speed over the episode."""
    t, f, terrain = log["t"], log["f"], log["terrain"]
    p = log["p"]
    v = np.gradient(p, t, axis=0)
    lines = [
        f"ran to t = {t[-1]:.3f} s (stops when the torso is below 0.3 m), tilted past"
        f" {FALL_TILT_DEG:.0f} deg (simulation's fall) at {log['tilted'] or 'no time'} s;"
        f" contact pairs per foot: at most {int(log['pairs'].max())}"
    ]
    for leg in range(4):
        n = np.array(terrain.normal(p[:, leg, 0], p[:, leg, 1]), dtype=float).reshape(-1, 3)
        fn = np.einsum("ij,ij->i", f[:, leg], n)
        ft = np.linalg.norm(f[:, leg] - fn[:, None] * n, axis=1)
        vt = np.linalg.norm(v[:, leg] - np.einsum("ij,ij->i", v[:, leg], n)[:, None] * n, axis=1)
        loaded = fn > LOADED
        for what, speed in (("centre", vt), ("plant", log["slip"][:, leg])):
            for r in jump_diagnosis.episodes(loaded & (speed > jump_diagnosis.SLIP_SPEED)):
                ratio = ft[r] / fn[r]
                lines.append(
                    f"  foot {leg} [{what} speed] {t[r[0]]:.3f}-{t[r[-1]]:.3f} s: f_n up to"
                    f" {fn[r].max():.0f} N, |f_t|/f_n mean {ratio.mean():.2f} least"
                    f" {ratio.min():.2f}; centre speed up to {vt[r].max():.2f}, plant slip"
                    f" up to {log['slip'][r, leg].max():.2f}, separation speed"
                    f" {log['sep'][r, leg].min():.3f}..{log['sep'][r, leg].max():.3f} m/s"
                )
    return lines + lagged_report(log, contact, mu)


def lagged_report(log: dict, contact, mu: float) -> list[str]:
    """Over every loaded step whose contact point slides (plant slip speed above
    `jump_diagnosis.SLIP_SPEED`): how many get less than 5 % of f_n as friction, how
    many of those start from a state with vn0 >= 1/d (the lagged bound's zero), and how
    far the friction is from the lagged bound of the state before the step (Drake's
    lagged model gives exactly that bound to a sliding contact)."""
    stiffness, dissipation = (
        DEFAULT_CONTACT if contact is None else contact
    )  # per geometry; equal on both: combined k/2, d
    f, terrain, p = log["f"], log["terrain"], log["p"]
    lines = [
        f"lagged check (k = {stiffness / 2:.3g} N/m, d = {dissipation:g} s/m combined; x0 and"
        " vn0 of the state before each step):"
    ]
    for leg in range(4):
        n = np.array(terrain.normal(p[:, leg, 0], p[:, leg, 1]), dtype=float).reshape(-1, 3)
        fn = np.einsum("ij,ij->i", f[:, leg], n)[1:]
        ft = np.linalg.norm(f[:, leg] - np.einsum("ij,ij->i", f[:, leg], n)[:, None] * n, axis=1)[
            1:
        ]
        x0, vn0 = log["x0"][:-1, leg], log["vn0"][:-1, leg]
        sliding = (fn > LOADED) & (log["slip"][1:, leg] > jump_diagnosis.SLIP_SPEED) & (x0 > 0)
        bound = lagged_friction_bound(mu, stiffness / 2, dissipation, x0, vn0)
        free = sliding & (ft < 0.05 * fn)
        drift = (log["vn0"][:, leg] - log["sep"][:, leg])[np.isfinite(log["sep"][:, leg])]
        lines.append(
            f"  foot {leg}: {int(sliding.sum())} loaded sliding steps, {int(free.sum())} with"
            f" |f_t| < 0.05 f_n ({int((free & (dissipation * vn0 >= 1)).sum())} from"
            f" vn0 >= 1/d); |f_t - lagged bound| up to"
            f" {np.abs(ft - bound)[sliding].max(initial=0.0):.1f} N; vn0 minus the solve's"
            f" separation speed up to {np.nanmax(drift, initial=0.0):.3f} m/s"
        )
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="walk_flat", help="its terrain and μ")
    parser.add_argument("--peak", type=float, default=700.0, help="F [N]")
    parser.add_argument("--periods", default="0.3,0.1,0.05", help="T [s], comma-separated")
    parser.add_argument("--ratio", type=float, default=0.7, help="ρ < μ")
    parser.add_argument("--contact", default="", help="stiffness,dissipation of every geometry")
    parser.add_argument("--run", default="", help="also check a closed-loop run of this case")
    parser.add_argument("--duration", type=float, default=3.6, help="of --run [s]")
    parser.add_argument("--scenario_text", default="{}", help="merged over --run's scenario")
    args = parser.parse_args(argv)
    scenario = case_scenario(args.scenario)
    contact = tuple(float(x) for x in args.contact.split(",")) if args.contact else None
    heaviest = heaviest_body_mass(scenario)
    print(
        f"heaviest body {heaviest:.2f} kg; μ = {scenario.robot.friction_coefficient},"
        f" ρ = {args.ratio}, F = {args.peak} N"
    )
    for period in (float(x) for x in args.periods.split(",")):
        for approximation in APPROXIMATIONS:
            rows = press(scenario, approximation, args.peak, period, args.ratio, contact, heaviest)
            print(f"push-off T = {period:.3f} s {approximation:8s} {summary(rows)}")
    if args.run:
        run = case_scenario(args.run, args.scenario_text)
        print(
            f"{args.run} ({run.simulation.contact_approximation}), {args.duration} s:"
            " loaded feet sliding"
        )
        log = run_contacts(run, args.duration, contact)
        used = contact or (DEFAULT_CONTACT[0], float(run.simulation.contact_dissipation))
        print("\n".join(run_report(log, used, float(run.robot.friction_coefficient))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
