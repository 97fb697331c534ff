"""Poses the quadruped from the current reactive plan, for viewers of a point-mass run.

`RobotPoser` reads the CoM state and the MPC's latest solution and outputs the
quadruped's generalized positions q: the torso at the CoM with the step's yaw, the
supporting pair of feet on the current foothold (each foothold is the midpoint of its
pair, feet at p^f ± r_trot / 2), the other pair swinging on `quadruped.swing_point` from
where it stood on the previous step to where the MPC now plans the next one, and the
joints from one `LegIk` program (reused for every publish). Feed q to a
`MultibodyPositionToGeometryPose` of a kinematic plant and a SceneGraph to see it; the
output is computed on demand, so it costs one IK solve per publish.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from drake_locomotion.quadruped import LegIk, pair_of_step, rotate_xy, swing_point
from drake_locomotion.reactive.mpc import StepClock
from drake_locomotion.scenario import Robot
from drake_locomotion.terrain import TerrainModel


def feet_of_clock(clock: StepClock, foothold, t_in_step: float, dt: float, robot: Robot,
                  swing_height: float, terrain: TerrainModel) -> np.ndarray:
    """The four feet (LEG_NAMES order), shape (4, 3) [m], `t_in_step` seconds into the
    step that `clock` describes, standing on `foothold`."""

    def on_ground(xy):
        return np.array([xy[0], xy[1], float(terrain.height(xy[0], xy[1]))])

    feet = np.zeros((4, 3))
    (front, hind), d = pair_of_step(clock.support, clock.parity, robot)
    offset = rotate_xy(clock.heading, d)
    here = np.asarray(foothold if foothold is not None else clock.previous_foothold, dtype=float)
    feet[front] = on_ground(here[:2] + offset)
    feet[hind] = on_ground(here[:2] - offset)
    (pf, ph), dp = pair_of_step(clock.previous_support, 1 - clock.parity, robot)
    (nf, nh), dn = pair_of_step(clock.next_support, 1 - clock.parity, robot)
    prev = np.asarray(clock.previous_foothold if clock.previous_foothold is not None else here, dtype=float)
    nxt = np.asarray(clock.next_foothold if clock.next_foothold is not None else here, dtype=float)
    duration = max(clock.stance_samples + clock.aerial_samples, 1) * dt
    s = float(np.clip(t_in_step / duration, 0.0, 1.0))
    for leg_prev, leg_next, sign in ((pf, nf, 1.0), (ph, nh, -1.0)):
        start = on_ground(prev[:2] + sign * rotate_xy(clock.heading, dp))
        end = on_ground(nxt[:2] + sign * rotate_xy(clock.heading, dn))
        if leg_prev == leg_next:
            feet[leg_prev] = swing_point(start, end, s, swing_height, terrain.height)
        else:  # a trot/pace change: the legs of the pairs differ; both land directly
            feet[leg_prev] = start
            feet[leg_next] = end
    return feet


class RobotPoser(LeafSystem):
    """Input ports: com_state (6), mpc_solution (abstract MpcSolution).
    Output port: q (the quadruped plant's positions, from `LegIk`)."""

    def __init__(self, robot: Robot, terrain: TerrainModel, swing_height: float, dt: float, ik: LegIk | None = None):
        super().__init__()
        self._robot, self._terrain = robot, terrain
        self._swing_height, self._dt = float(swing_height), float(dt)
        self._ik = ik or LegIk()
        self.com_state_input = self.DeclareVectorInputPort(name="com_state", size=6)
        self.mpc_solution_input = self.DeclareAbstractInputPort(
            name="mpc_solution", model_value=AbstractValue.Make(None)
        )
        self._nq = self._ik.plant.num_positions()
        self.q_output = self.DeclareVectorOutputPort(name="q", size=self._nq, calc=self._calc_q)

    @property
    def plant(self):
        """The kinematic plant whose positions `q` are."""
        return self._ik.plant

    def _calc_q(self, context, output) -> None:
        c = self.com_state_input.Eval(context)[:3]
        solution = self.mpc_solution_input.Eval(context)
        if solution is None or solution.clock is None:
            q = self._ik.nominal_positions
            q[4:7] = c
            output.SetFromVector(q)
            return
        clock = solution.clock
        t_in_step = context.get_time() - solution.time + clock.sample_in_step * self._dt
        foothold = solution.current_foothold
        feet = feet_of_clock(clock, foothold, t_in_step, self._dt, self._robot, self._swing_height, self._terrain)
        q, _ = self._ik.solve(c, clock.heading, feet)
        output.SetFromVector(q)


def add_robot_view(builder, com_state_port, mpc_solution_port, scenario, meshcat, dt: float, prefix: str = "robot_model"):
    """Adds to `builder` a RobotPoser on the given ports, a kinematic quadruped plant
    registered with its own SceneGraph, MultibodyPositionToGeometryPose and a
    MeshcatVisualizer (prefix `prefix`, publishing at 1/dt), so that the robot is posed
    from the current plan at every publish. Returns the visualizer (for recording)."""
    from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, SceneGraph
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.systems.rendering import MultibodyPositionToGeometryPose

    from drake_locomotion.quadruped import add_quadruped

    scene_graph = builder.AddNamedSystem("robot_view_scene_graph", SceneGraph())
    plant = MultibodyPlant(0.0)
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    add_quadruped(plant)
    plant.Finalize()
    poser = builder.AddNamedSystem(
        "robot_poser",
        RobotPoser(scenario.robot, TerrainModel(scenario.terrain), scenario.simulation.swing_height, dt),
    )
    builder.Connect(com_state_port, poser.com_state_input)
    builder.Connect(mpc_solution_port, poser.mpc_solution_input)
    to_pose = builder.AddNamedSystem("robot_view_pose", MultibodyPositionToGeometryPose(plant))
    builder.Connect(poser.q_output, to_pose.get_input_port())
    builder.Connect(to_pose.get_output_port(), scene_graph.get_source_pose_port(plant.get_source_id()))
    params = MeshcatVisualizerParams()
    params.prefix = prefix
    params.publish_period = dt
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    # Keep the plant alive with the diagram's systems.
    poser._view_plant = plant
    return visualizer


class MpcHorizonPublisher(LeafSystem):
    """Draws the MPC's current horizon in Meshcat every `period` [s] (live view): the
    predicted CoM path, the footholds of the steps in the horizon and the CoP of the
    interval being applied.

    Input ports:
        mpc_solution (abstract MpcSolution).
    """

    def __init__(self, meshcat, period: float, prefix: str = "mpc_horizon", max_steps: int = 6):
        from pydrake.geometry import Rgba, Sphere

        super().__init__()
        self._meshcat, self._prefix, self._max_steps = meshcat, prefix, max_steps
        self.mpc_solution_input = self.DeclareAbstractInputPort(
            name="mpc_solution", model_value=AbstractValue.Make(None)
        )
        for i in range(max_steps):
            meshcat.SetObject(f"{prefix}/footholds/{i}", Sphere(0.03), Rgba(1.0, 0.55, 0.0, 0.9))
            meshcat.SetProperty(f"{prefix}/footholds/{i}", "visible", False)
        meshcat.SetObject(f"{prefix}/cop", Sphere(0.02), Rgba(0.9, 0.1, 0.8, 1.0))
        self.DeclarePeriodicPublishEvent(period_sec=period, offset_sec=0.0, publish=self._draw)

    def _draw(self, context) -> None:
        from pydrake.geometry import Rgba
        from pydrake.math import RigidTransform

        solution = self.mpc_solution_input.Eval(context)
        if solution is None:
            return
        horizon = solution.horizon
        m = self._meshcat
        m.SetLine(f"{self._prefix}/com_path", np.asfortranarray(horizon.com_position.T), 3.0, Rgba(1.0, 0.55, 0.0, 1.0))
        for i in range(self._max_steps):
            path = f"{self._prefix}/footholds/{i}"
            visible = i < len(horizon.footholds)
            m.SetProperty(path, "visible", visible)
            if visible:
                m.SetTransform(path, RigidTransform(horizon.footholds[i]))
        cop = horizon.cop()[0]
        m.SetProperty(f"{self._prefix}/cop", "visible", bool(np.all(np.isfinite(cop))))
        if np.all(np.isfinite(cop)):
            m.SetTransform(f"{self._prefix}/cop", RigidTransform(cop))
