"""The robot in a MultibodyPlant: loading a `RobotDescription`, finding its parts, and
whole-body inverse kinematics with the torso pose given (`LegIk`). Depends on the robot
description alone, not on the scenario tree, so that `robots.derive` can use it while a
scenario is loaded; `quadruped` re-exports these names."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.solvers import ChooseBestSolver, MakeSolver, MathematicalProgramResult

from drake_locomotion.robots.catalog import BUILTIN
from drake_locomotion.robots.description import (
    LEG_NAMES,
    RobotDescription,
    load_description,
    plant_description,
)


def add_quadruped(
    plant: MultibodyPlant,
    parser: Parser | None = None,
    description: RobotDescription | None = None,
) -> ModelInstanceIndex:
    """Loads the robot of `description` (default: the built-in model) with its packages
    registered with `parser` (made on `plant` if None), floating base, default posture
    standing on flat ground at z = 0 (the built-in model: hips 0.54 m high)."""
    description = description or load_description(BUILTIN)
    return description.add_to_plant(plant, parser)


class RobotInPlant(NamedTuple):
    """Where a RobotDescription's parts are in a finalized plant."""

    description: RobotDescription
    model: ModelInstanceIndex
    # The floating base body (torso frame B).
    base: object
    # Bodies whose origins are the foot sphere centres, LEG_NAMES order.
    feet: list
    # Index in q of each leg's (hip_aa, hip_fe, knee), shape (4, 3).
    q_index: np.ndarray
    # Index in v of each leg's joints, shape (4, 3).
    v_index: np.ndarray


def robot_in_plant(
    plant: MultibodyPlant, description: RobotDescription | None = None
) -> RobotInPlant:
    """The bodies and joint indices of `description` in `plant` (by default the robot the
    plant holds, `plant_description`)."""
    description = description or plant_description(plant)
    model = plant.GetModelInstanceByName(description.model_name)
    joints = [[plant.GetJointByName(n, model) for n in leg] for leg in description.leg_joints]
    return RobotInPlant(
        description=description,
        model=model,
        base=plant.GetBodyByName(description.base_body, model),
        feet=[plant.GetBodyByName(name, model) for name in description.foot_bodies],
        q_index=np.array([[j.position_start() for j in leg] for leg in joints]),
        v_index=np.array([[j.velocity_start() for j in leg] for leg in joints]),
    )


@dataclass
class FootTrajectories:
    """Feet and torso sampled at a plan's knots."""

    # Knot times t_k, shape (N+1,) [s].
    times: np.ndarray
    # Contact point p_WC of each foot, shape (N+1, 4, 3), legs in LEG_NAMES order [m].
    feet: np.ndarray
    # Torso origin p_WB (= the CoM), shape (N+1, 3) [m].
    torso_position: np.ndarray
    # Torso yaw ψ (roll = pitch = 0), shape (N+1,) [rad].
    torso_yaw: np.ndarray
    # Whether each foot supports on interval [t_k, t_k+1) (all True at the last knot),
    # shape (N+1, 4) [-].
    in_stance: np.ndarray

    @property
    def num_knots(self) -> int:
        return len(self.times)


# Weight of the IK's pull of the torso quaternion to level at the step's yaw [-].
ATTITUDE_WEIGHT = 10.0


class LegIk:
    """Whole-body inverse kinematics of the quadruped with the torso pose given.

    One `InverseKinematics` program, built once: q = [q_WB (quaternion wxyz, xyz), the
    twelve joint angles]; a bounding box pins q_WB to the requested torso pose; four
    position constraints p_WF = p_WC + contact_offset ẑ hold each foot frame F over its
    target contact point C; the plant's joint limits bound the joints; a small cost
    pulls the joints toward the standing posture, to pick a solution when a leg has
    slack. Each solve updates the bounds in place and is warm-started from the last
    solution that reached every foot.
    """

    def __init__(
        self,
        plant: MultibodyPlant | None = None,
        *,
        tolerance: float = 0.01,
        contact_offset: float | None = None,
        posture_weight: float = 1e-3,
        description: RobotDescription | None = None,
    ):
        """`plant`: a finalized plant holding only the robot of `description` (default
        the built-in model) with a floating base (one is built if None). `tolerance`
        [m]: a foot farther than this from its target is reported unreachable.
        `contact_offset` [m]: height of the foot frame's origin above the contact point
        (default the foot radius). `posture_weight` [1/rad²]: weight of the posture
        cost, which pulls toward the description's standing posture."""
        if description is None:
            description = load_description(BUILTIN) if plant is None else plant_description(plant)
        if plant is None:
            plant = MultibodyPlant(time_step=0.0)
            add_quadruped(plant, description=description)
            plant.Finalize()
        self._plant = plant
        self._description = description
        self._tolerance = float(tolerance)
        self._contact_offset = float(
            description.foot_radius if contact_offset is None else contact_offset
        )
        parts = robot_in_plant(plant, description)
        torso = parts.base
        if not torso.is_floating_base_body():
            raise ValueError("the robot's base must be a floating base")
        self._torso_start = torso.floating_positions_start()
        self._foot_frames = [body.body_frame() for body in parts.feet]
        # Position index of each leg's joints, shape (4, 3), (hip_aa, hip_fe, knee).
        self._joint_index = parts.q_index
        self._fk_context = plant.CreateDefaultContext()

        self._ik = InverseKinematics(plant, with_joint_limits=True)
        prog = self._ik.get_mutable_prog()
        q = self._ik.q()
        self._q_nominal = plant.GetDefaultPositions()
        self._q_nominal[self._joint_index] = np.asarray(description.standing_joints)
        height = description.standing_base_height
        torso_q = self._torso_q(np.array([0.0, 0.0, height]), 0.0)
        # The torso's position is pinned; its orientation is pulled to level at the
        # step's yaw by a cost, so it stays level unless a foot is out of reach
        # otherwise (a pair of feet straddling a step edge pitches the torso).
        self._torso_binding = prog.AddBoundingBoxConstraint(
            torso_q[4:], torso_q[4:], q[self._torso_start + 4 : self._torso_start + 7]
        )
        self._attitude_cost = prog.AddQuadraticErrorCost(
            ATTITUDE_WEIGHT * np.eye(4), torso_q[:4], q[self._torso_start : self._torso_start + 4]
        )
        self._foot_bindings = []
        for frame in self._foot_frames:
            p = np.zeros(3)
            self._foot_bindings.append(
                self._ik.AddPositionConstraint(frame, np.zeros(3), plant.world_frame(), p, p)
            )
        joints = self._joint_index.ravel()
        prog.AddQuadraticErrorCost(
            posture_weight * np.eye(len(joints)), self._q_nominal[joints], q[joints]
        )
        self._solver = MakeSolver(ChooseBestSolver(prog))
        self._result = MathematicalProgramResult()
        self._q_guess = self._q_nominal.copy()
        self._lower = plant.GetPositionLowerLimits()
        self._upper = plant.GetPositionUpperLimits()

    @property
    def plant(self) -> MultibodyPlant:
        return self._plant

    @property
    def description(self) -> RobotDescription:
        return self._description

    @property
    def tolerance(self) -> float:
        """Foot error above which a target counts as unreachable [m]."""
        return self._tolerance

    @property
    def joint_position_indices(self) -> np.ndarray:
        """Index in q of each leg's (hip_aa, hip_fe, knee), shape (4, 3) [-]."""
        return self._joint_index.copy()

    @property
    def nominal_positions(self) -> np.ndarray:
        """Standing posture q (the description's), shape (nq,)."""
        return self._q_nominal.copy()

    def reset(self) -> None:
        """Warm-starts the next solve from the standing posture."""
        self._q_guess = self._q_nominal.copy()

    def _torso_q(self, torso_position, torso_yaw: float) -> np.ndarray:
        half = 0.5 * float(torso_yaw)
        return np.concatenate(
            [[np.cos(half), 0.0, 0.0, np.sin(half)], np.asarray(torso_position, dtype=float)]
        )

    def foot_positions(self, q: np.ndarray) -> np.ndarray:
        """Contact points p_WC = p_WF - contact_offset ẑ of the four feet at q, (4, 3) [m]."""
        self._plant.SetPositions(self._fk_context, q)
        out = np.array(
            [
                self._plant.CalcPointsPositions(
                    self._fk_context, frame, np.zeros(3), self._plant.world_frame()
                ).ravel()
                for frame in self._foot_frames
            ]
        )
        out[:, 2] -= self._contact_offset
        return out

    def solve_feet(self, torso_position, torso_yaw: float, feet) -> tuple[np.ndarray, np.ndarray]:
        """Like `solve`, returning each foot's error ||p_WC(q) - target||, shape (4,) [m]."""
        feet = np.asarray(feet, dtype=float).reshape(4, 3)
        torso_q = self._torso_q(torso_position, torso_yaw)
        self._torso_binding.evaluator().set_bounds(torso_q[4:], torso_q[4:])
        self._attitude_cost.evaluator().UpdateCoefficients(
            2 * ATTITUDE_WEIGHT * np.eye(4),
            -2 * ATTITUDE_WEIGHT * torso_q[:4],
            ATTITUDE_WEIGHT * torso_q[:4] @ torso_q[:4],
        )
        for binding, target in zip(self._foot_bindings, feet, strict=True):
            p_WF = target + [0.0, 0.0, self._contact_offset]
            binding.evaluator().set_bounds(p_WF, p_WF)
        guess = self._q_guess.copy()
        guess[self._torso_start : self._torso_start + 7] = torso_q
        self._solver.Solve(self._ik.prog(), guess, None, self._result)
        q = self._result.GetSolution(self._ik.q())
        errors = np.linalg.norm(self.foot_positions(q) - feet, axis=1)
        within_limits = np.all(q >= self._lower - 1e-6) and np.all(q <= self._upper + 1e-6)
        if errors.max() <= self._tolerance and within_limits:
            self._q_guess = q.copy()
        return q, errors

    def solve(self, torso_position, torso_yaw: float, feet) -> tuple[np.ndarray, float]:
        """Joint positions q (nq,) that put the contact points of the feet (4, 3) [m], in
        LEG_NAMES order, on their targets with the torso at `torso_position` [m] and yawed
        `torso_yaw` [rad]; and the largest foot error [m]. The solver's q is returned as
        is, also when a foot is out of reach."""
        q, errors = self.solve_feet(torso_position, torso_yaw, feet)
        return q, float(errors.max())

    def solve_trajectory(
        self, trajectories: FootTrajectories
    ) -> tuple[np.ndarray, np.ndarray, list[tuple[int, str]]]:
        """q at every knot, shape (N+1, nq); foot errors, shape (N+1, 4) [m]; and every
        (knot, leg name) whose foot ends farther than `tolerance` from its target."""
        n = trajectories.num_knots
        q_traj = np.zeros((n, self._plant.num_positions()))
        errors = np.zeros((n, 4))
        for k in range(n):
            q_traj[k], errors[k] = self.solve_feet(
                trajectories.torso_position[k], trajectories.torso_yaw[k], trajectories.feet[k]
            )
        unreachable = [
            (int(k), LEG_NAMES[i])
            for k, i in zip(*np.nonzero(errors > self._tolerance), strict=True)
        ]
        return q_traj, errors, unreachable
