"""Poses the quadruped from the current reactive plan, for viewers of a point-mass run.

`RobotPoser` reads the CoM state and the MPC's latest solution and outputs the
quadruped's generalized positions q: the torso at the CoM with the step's yaw, the
supporting pair of feet on the current foothold (each foothold is the midpoint of its
pair, feet at p^f ± r_trot / 2), the other pair swinging on `quadruped.swing_point` from
where it stood on the previous step to where the MPC now plans the next one, and the
joints from one `LegIk` program (reused for every publish). Feed q to a
`MultibodyPositionToGeometryPose` of the IK's kinematic plant (`RobotPoser.plant`) and a
SceneGraph to see it (`visualization.live.add_robot_view`); the output is computed on
demand, so it costs one IK solve per publish.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from drake_locomotion.quadruped import LegIk, step_layout, swing_point
from drake_locomotion.reactive.mpc import StepClock
from drake_locomotion.robots.description import load_description
from drake_locomotion.scenario import Robot
from drake_locomotion.terrain import TerrainModel


def feet_of_clock(
    clock: StepClock,
    foothold,
    t_in_step: float,
    dt: float,
    robot: Robot,
    swing_height: float,
    terrain: TerrainModel,
) -> np.ndarray:
    """The four feet (LEG_NAMES order), shape (4, 3) [m], `t_in_step` seconds into the
    step that `clock` describes, standing on `foothold`."""

    def on_ground(xy):
        return np.array([xy[0], xy[1], float(terrain.height(xy[0], xy[1]))])

    feet = np.zeros((4, 3))
    here = np.asarray(foothold if foothold is not None else clock.previous_foothold, dtype=float)
    layout = step_layout(clock.support, clock.parity, robot)
    front_xy, hind_xy = layout.feet_xy(here, clock.heading)
    feet[layout.front] = on_ground(front_xy)
    feet[layout.hind] = on_ground(hind_xy)
    previous = step_layout(clock.previous_support, 1 - clock.parity, robot)
    following = step_layout(clock.next_support, 1 - clock.parity, robot)
    prev = np.asarray(
        clock.previous_foothold if clock.previous_foothold is not None else here, dtype=float
    )
    nxt = np.asarray(clock.next_foothold if clock.next_foothold is not None else here, dtype=float)
    duration = max(clock.stance_samples + clock.aerial_samples, 1) * dt
    s = float(np.clip(t_in_step / duration, 0.0, 1.0))
    starts = previous.feet_xy(prev, clock.heading)
    ends = following.feet_xy(nxt, clock.heading)
    legs_prev = (previous.front, previous.hind)
    legs_next = (following.front, following.hind)
    for leg_prev, leg_next, start_xy, end_xy in zip(legs_prev, legs_next, starts, ends):
        start, end = on_ground(start_xy), on_ground(end_xy)
        if leg_prev == leg_next:
            feet[leg_prev] = swing_point(start, end, s, swing_height, terrain.height)
        else:  # a trot/pace change: the legs of the pairs differ; both land directly
            feet[leg_prev] = start
            feet[leg_next] = end
    return feet


class RobotPoser(LeafSystem):
    """Input ports: com_state (6), mpc_solution (abstract MpcSolution).
    Output port: q (the quadruped plant's positions, from `LegIk`)."""

    def __init__(
        self,
        robot: Robot,
        terrain: TerrainModel,
        swing_height: float,
        dt: float,
        ik: LegIk | None = None,
    ):
        super().__init__()
        self._robot, self._terrain = robot, terrain
        self._swing_height, self._dt = float(swing_height), float(dt)
        self._ik = ik or LegIk(description=load_description(robot.model))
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
        if foothold is None and clock.previous_foothold is None:
            # In flight with no foothold known yet (a failed first solve of the step):
            # the feet stand under the CoM until the MPC has chosen one.
            foothold = np.array([c[0], c[1], float(self._terrain.height(c[0], c[1]))])
        feet = feet_of_clock(
            clock, foothold, t_in_step, self._dt, self._robot, self._swing_height, self._terrain
        )
        q, _ = self._ik.solve(c, clock.heading, feet)
        output.SetFromVector(q)
