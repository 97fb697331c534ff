"""The quadruped: its model, the layout of a step's supporting pair, swing arcs, and
whole-body inverse kinematics (the feet along a plan are `foot_placement`'s).

The robot is any `robots.description.RobotDescription` (`robot.model`: the built-in
model or a real one of example-robot-data); `add_quadruped`, `robot_in_plant` and `LegIk`
take one, by default the built-in model or the robot the plant holds. The built-in model
(drake_locomotion/models/quadruped.urdf, package `drake_locomotion_models`) is a
40 kg robot of the paper's size: hips at (±0.30, ±0.15, 0) in the torso frame B, three
revolute joints per leg (hip ab/adduction about x, hip flexion about y, knee about y, knee
bent backward), 0.30 m upper and lower legs, a foot sphere of radius 0.025 m centred on
the frame `<leg>_foot`.

A point-mass foothold p^f_j is the midpoint of the pair of feet supporting step j. The feet
are placed at p^f_j ± R_z(ψ_j) d, with d the body-frame half offset of the pair:

    diagonal pair 0 (front-right, hind-left):  d = ( L, -W)
    diagonal pair 1 (front-left, hind-right):  d = ( L,  W)
    same-side pair 0 (front-left, hind-left):  d = ( L,  0)
    same-side pair 1 (front-right, hind-right): d = ( L,  0)

(L, W = Robot.hip_half_length, hip_half_width; the front foot takes the + sign.) With the
torso at the CoM c and yawed to ψ_j, each diagonal stance foot then lies at c - r below its
hip (r = c - p^f, the planner's leg vector), so ||r|| is the hip-to-foot distance.

Foot positions here are CONTACT points p_WC (on the ground in stance). The foot frame's
origin, the sphere's centre, is held `contact_offset` (the sphere radius) above p_WC, so a
foot placed on flat ground touches it without penetrating.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.solvers import ChooseBestSolver, MakeSolver, MathematicalProgramResult

from drake_locomotion.gait import DIAGONAL, POINT, SAME_SIDE
from drake_locomotion.point_mass import rotate_xy
from drake_locomotion.robots.catalog import BUILTIN
from drake_locomotion.robots.description import (
    BUILTIN_PACKAGE,
    BUILTIN_URL,
    LEG_NAMES,
    RobotDescription,
    builtin_leg_geometry,
    builtin_models_dir,
    load_description,
    planar_leg_angles,
    plant_description,
)
from drake_locomotion.scenario import Robot

# Name of the ROS package that holds the built-in robot model.
PACKAGE_NAME = BUILTIN_PACKAGE
# URL of the built-in quadruped model.
MODEL_URL = BUILTIN_URL
# Name of the built-in model's instance (the URDF's robot name).
MODEL_NAME = "quadruped"
# Joints of a built-in leg, in their order along the leg; joint names are f"{leg}_{joint}".
LEG_JOINTS = ("hip_aa", "hip_fe", "knee")
FRONT_LEFT, FRONT_RIGHT, HIND_LEFT, HIND_RIGHT = range(4)


def models_dir() -> Path:
    """The folder holding package.xml and quadruped.urdf: the package data folder
    `drake_locomotion/models`, in a checkout and in an installed package alike."""
    return builtin_models_dir()


# Hip positions p_BH in the torso frame B, shape (4, 3), rows in LEG_NAMES order [m];
# upper and lower leg lengths, foot radius of the built-in model [m].
HIP_OFFSETS, UPPER_LEG_LENGTH, LOWER_LEG_LENGTH, FOOT_RADIUS = builtin_leg_geometry()
HIP_OFFSETS.setflags(write=False)


def standing_joint_angles(hip_height: float) -> tuple[float, float]:
    """(hip_fe, knee) [rad] that put a built-in foot's contact point straight below its
    hip at `hip_height` [m] (hip_aa = 0), on the knee-backward branch (knee < 0)."""
    return planar_leg_angles(hip_height - FOOT_RADIUS, UPPER_LEG_LENGTH, LOWER_LEG_LENGTH)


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


class StepLayout(NamedTuple):
    """The supporting pair of a step: its front and hind legs (indices into LEG_NAMES)
    and the body-frame half offset d between them (front foot at p^f + R_z(ψ) d, hind
    foot at p^f - R_z(ψ) d) [m]."""

    front: int
    hind: int
    offset: np.ndarray

    def feet_xy(self, foothold_xy, heading: float) -> tuple[np.ndarray, np.ndarray]:
        """(front, hind) foot positions in x-y around the pair's midpoint `foothold_xy`
        at the heading ψ [rad] [m]."""
        d = rotate_xy(heading, self.offset)
        p = np.asarray(foothold_xy, dtype=float)[:2]
        return p + d, p - d


def step_layout(support: str, parity: int, robot: Robot) -> StepLayout:
    """The StepLayout of a step with support kind `support` and pair parity `parity`
    (see the module docstring). A point support (biped) is given the diagonal pairs."""
    L, W = robot.hip_half_length, robot.hip_half_width
    if support == SAME_SIDE:
        legs = (FRONT_LEFT, HIND_LEFT) if parity == 0 else (FRONT_RIGHT, HIND_RIGHT)
        return StepLayout(*legs, np.array([L, 0.0]))
    if support not in (DIAGONAL, POINT):
        raise ValueError(f"unknown support kind '{support}'")
    if parity == 0:
        return StepLayout(FRONT_RIGHT, HIND_LEFT, np.array([L, -W]))
    return StepLayout(FRONT_LEFT, HIND_RIGHT, np.array([L, W]))


def hip_xy(robot: Robot) -> np.ndarray:
    """Body-frame hip positions (x, y) of Robot's parameters, shape (4, 2), rows in
    LEG_NAMES order [m]."""
    L, W = robot.hip_half_length, robot.hip_half_width
    return np.array([[L, W], [L, -W], [-L, W], [-L, -W]])


def _smoothstep(s: float) -> float:
    """Quintic 10s³ - 15s⁴ + 6s⁵: zero velocity and acceleration at both ends."""
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def swing_point(
    p_start: np.ndarray,
    p_end: np.ndarray,
    s: float,
    swing_height: float,
    terrain_height_fn: Callable,
) -> np.ndarray:
    """Swing foot at phase s ∈ [0, 1] from contact point p_start to p_end [m].

    Horizontal: p_start + σ(s) (p_end - p_start), σ the quintic smoothstep. Vertical:
    z = z_0 + (z_top - z_0) sin(π s) for s ≤ 1/2 and z_1 + (z_top - z_1) sin(π s) after,
    z_top = max(z_0, z_1) + swing_height (C¹ at the apex), then lifted to at least
    f_terr(x, y) + swing_height sin(π s) so that the arc clears the terrain beneath it.
    """
    xy = p_start[:2] + _smoothstep(s) * (p_end[:2] - p_start[:2])
    z_top = max(p_start[2], p_end[2]) + swing_height
    z_from = p_start[2] if s <= 0.5 else p_end[2]
    lift = np.sin(np.pi * s)
    z = z_from + (z_top - z_from) * lift
    z = max(z, float(terrain_height_fn(xy[0], xy[1])) + swing_height * lift)
    return np.array([xy[0], xy[1], z])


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


__all__ = [
    "FOOT_RADIUS",
    "HIP_OFFSETS",
    "LEG_JOINTS",
    "LEG_NAMES",
    "LOWER_LEG_LENGTH",
    "MODEL_NAME",
    "MODEL_URL",
    "PACKAGE_NAME",
    "UPPER_LEG_LENGTH",
    "FootTrajectories",
    "LegIk",
    "RobotInPlant",
    "robot_in_plant",
    "add_quadruped",
    "models_dir",
    "StepLayout",
    "hip_xy",
    "step_layout",
    "standing_joint_angles",
    "swing_point",
]
