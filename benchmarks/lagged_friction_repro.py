"""Minimal reproducer: under Drake's `lagged` approximation a loaded contact that pivots
gets no friction.

A rigid spoke (20 kg, a foot sphere of radius 2 cm at 0.3 m below its centre; x, z and
the pitch θ free) stands on a half-space and pivots about its contact point at ω. Its
centre moves at ω·L along x (L from the centre to the contact point), so the contact
point is still. An applied force presses it down (`--load`, so f_n is about load + m g
- m ω² L) and pushes it along x by `--push` times the load, less than μ. Coulomb's law
keeps the contact point still.

Drake's lagged approximation bounds the friction impulse by μ n0, with
n0 = δt·k·x0·(1 - d·vn0)₊. Here vn0 is the contact's normal velocity at the step's
start: the previous step's velocity mapped through the *new* configuration's contact
Jacobian. The solve that produced that velocity held the contact velocity J(q_n)·v_{n+1}
near zero. Mapped through J(q_{n+1}), the same v_{n+1} carries the drift J̇·v·δt: for a
pivoting contact, the centripetal ω²·L·δt, pointing out of the ground. Once the drift
exceeds 1/d, n0 = 0 and the contact has no friction at all, whatever its load. That is
2 cm/s at SceneGraph's default d = 50 s/m (ω ≈ 8 rad/s at L = 0.32 m, δt = 1 ms). It
is friction, not separation: the normal impulse of the same step is solved at the new
velocity and stays near the load. Under `similar`, `sap` and `tamsi` friction uses the
normal impulse of the same solve, and the contact sticks.

Pure pydrake (no project code): per approximation and ω, the least and mean |f_t|/f_n
and the largest slip speed over the first `--steps` plant steps, with ω²·L·δt·d
(friction is gone when it is >= 1).

  python benchmarks/lagged_friction_repro.py
  python benchmarks/lagged_friction_repro.py --dissipation 5      # d on both geometries
  python benchmarks/lagged_friction_repro.py --time_step 0.0005
"""

from __future__ import annotations

import argparse

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import HalfSpace, ProximityProperties, RoleAssign, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    ExternallyAppliedSpatialForce_,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource

MASS = 20.0  # the spoke [kg]
SPOKE = 0.3  # its centre to the foot sphere's centre [m]
FOOT = 0.02  # the foot sphere's radius [m]
MU = 0.8
# The spoke's inertia is a solid sphere's of this radius [m]: large, so that the push
# on its centre must be held by friction at the contact (not taken up by pitching).
GYRATION = 1.5
# SceneGraph's default point stiffness per geometry [N/m]: combined k = 5e5 N/m.
COMBINED_STIFFNESS = 0.5e6
DEFAULT_DISSIPATION = 50.0  # SceneGraph's default hunt_crossley_dissipation [s/m]
APPROXIMATIONS = ("lagged", "similar", "sap", "tamsi")


def pivot_run(approximation, omega, time_step, dissipation, load, push, steps):
    """Per plant step of the pivoting spoke: (f_n, |f_t|, slip speed) of its contact."""
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(
        time_step=time_step, contact_model="point", discrete_contact_approximation=approximation
    )
    plant, scene_graph = AddMultibodyPlant(config, builder)
    friction = CoulombFriction(MU, MU)
    plant.RegisterCollisionGeometry(
        plant.world_body(), RigidTransform(), HalfSpace(), "ground", friction
    )
    tiny = SpatialInertia(1e-3, np.zeros(3), UnitInertia.SolidSphere(0.01))
    slider_x = plant.AddRigidBody("slider_x", tiny)
    slider_z = plant.AddRigidBody("slider_z", tiny)
    spoke = plant.AddRigidBody(
        "spoke", SpatialInertia(MASS, np.zeros(3), UnitInertia.SolidSphere(GYRATION))
    )
    x = plant.AddJoint(PrismaticJoint("x", plant.world_frame(), slider_x.body_frame(), [1, 0, 0]))
    z = plant.AddJoint(PrismaticJoint("z", slider_x.body_frame(), slider_z.body_frame(), [0, 0, 1]))
    pitch = plant.AddJoint(
        RevoluteJoint("pitch", slider_z.body_frame(), spoke.body_frame(), [0, 1, 0])
    )
    plant.RegisterCollisionGeometry(
        spoke, RigidTransform([0.0, 0.0, -SPOKE]), Sphere(FOOT), "foot", friction
    )
    plant.Finalize()
    if dissipation is not None:
        inspector = scene_graph.model_inspector()
        for gid in inspector.GetAllGeometryIds():
            props = ProximityProperties(inspector.GetProximityProperties(gid))
            props.UpdateProperty("material", "hunt_crossley_dissipation", float(dissipation))
            scene_graph.AssignRole(plant.get_source_id(), gid, props, RoleAssign.kReplace)
    force = ExternallyAppliedSpatialForce_[float]()
    force.body_index = spoke.index()
    force.p_BoBq_B = np.zeros(3)
    force.F_Bq_W = SpatialForce(np.zeros(3), np.array([push * load, 0.0, -load]))
    source = builder.AddSystem(ConstantValueSource(AbstractValue.Make([force])))
    builder.Connect(source.get_output_port(), plant.get_applied_spatial_force_input_port())
    sim = Simulator(builder.Build())
    pc = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    # Pressed to its static depth, pivoting about the contact point (lever L).
    depth = (load + MASS * 9.81 - MASS * omega**2 * (SPOKE + FOOT)) / COMBINED_STIFFNESS
    lever = SPOKE + FOOT - depth
    z.set_translation(pc, lever)
    x.set_translation_rate(pc, omega * lever)
    pitch.set_angular_rate(pc, omega)
    sim.Initialize()
    rows = []
    for i in range(1, steps + 1):
        sim.AdvanceTo(i * time_step)
        results = plant.get_contact_results_output_port().Eval(pc)
        fn = ft = slip = 0.0
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            f = info.contact_force()
            fn, ft, slip = abs(f[2]), float(np.hypot(f[0], f[1])), info.slip_speed()
        rows.append((fn, ft, slip))
    return np.array(rows)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--omegas", default="0,4,7,9,12", help="pivot rates [rad/s]")
    parser.add_argument("--time_step", type=float, default=1e-3, help="[s]")
    parser.add_argument("--dissipation", type=float, default=None, help="d of both [s/m]")
    parser.add_argument("--load", type=float, default=1500.0, help="pressing force [N]")
    parser.add_argument("--push", type=float, default=0.2, help="push along x / load")
    parser.add_argument("--steps", type=int, default=10, help="plant steps")
    args = parser.parse_args(argv)
    d = DEFAULT_DISSIPATION if args.dissipation is None else args.dissipation
    print(
        f"spoke {MASS} kg, lever {SPOKE + FOOT} m, μ = {MU}, load {args.load} N, push"
        f" {args.push} of it, δt = {args.time_step} s, d = {d} s/m; first {args.steps} steps"
    )
    for omega in (float(w) for w in args.omegas.split(",")):
        drift = omega**2 * (SPOKE + FOOT) * args.time_step
        for approximation in APPROXIMATIONS:
            rows = pivot_run(
                approximation,
                omega,
                args.time_step,
                args.dissipation,
                args.load,
                args.push,
                args.steps,
            )
            ratio = rows[:, 1] / np.maximum(rows[:, 0], 1e-9)
            print(
                f"ω {omega:5.1f} rad/s (ω²Lδt·d = {drift * d:5.2f}) {approximation:8s}"
                f" f_n {rows[:, 0].min():6.0f}..{rows[:, 0].max():6.0f} N,"
                f" |f_t|/f_n least {ratio.min():.2f} mean {ratio.mean():.2f},"
                f" slip up to {rows[:, 2].max():.3f} m/s"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
