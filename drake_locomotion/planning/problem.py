"""What one program is asked to do: the data that the assembler turns into a program.

The long-term planner and the MPC fill the same `ProblemSpec`; only its contents differ
(the whole task with final boxes versus three steps from the measured state with a
velocity sequence from the vector field).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from drake_locomotion.gait import Schedule, build_schedule, support_line
from drake_locomotion.obstacles import push_out_of_obstacles
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.scenario import CostWeights, Obstacle, Robot, Scenario
from drake_locomotion.terrain import TerrainModel


@dataclass
class ProblemSpec:
    """The data of one program (long-term or MPC horizon)."""

    robot: Robot
    weights: CostWeights
    terrain: TerrainModel
    schedule: Schedule
    # Heading ψ_j of each step [rad]: the robot's forward direction while on step j; it
    # orients the step box (Eq. 10), the CoP box (Eq. 12), the support line (Eq. 13) and
    # the forward/lateral split of the velocity cost (Eq. 4).
    headings: np.ndarray
    # Obstacles the program must keep clear of (Eq. 16-17).
    obstacles: list[Obstacle]
    # CoM position and velocity at t_0 [m], [m/s].
    initial_position: np.ndarray
    initial_velocity: np.ndarray
    # Foothold the first step's length is measured from (Eq. 10), or None [m].
    previous_foothold: np.ndarray | None
    # Desired CoM velocity per knot 1..N (Eq. 4, 25), shape (N, 3) [m/s].
    reference_velocity: np.ndarray
    # Final CoM x-y box center and half-size (Eq. 19), or None [m].
    final_position: np.ndarray | None = None
    final_position_tolerance: float = 0.0
    # Final CoM velocity box half-size (Eq. 18), or None for no box [m/s].
    final_velocity_tolerance: float | None = None
    # Foothold of step 0 held fixed (a step already in contact), or None [m].
    fixed_first_foothold: np.ndarray | None = None
    # MPC terminal cost target (x, y) and weight (costs.add_terminal_cost), or None.
    terminal_position: np.ndarray | None = None
    terminal_weight: float = 0.0
    # Initial guess: per-knot CoM positions (N+1, 3) and per-step footholds (S, 3).
    guess_positions: np.ndarray | None = None
    guess_footholds: np.ndarray | None = None
    # Optional guessed accelerations (N, 3): when given, the guessed CoM trajectory is
    # their exact integration from the initial state (dynamics rows hold exactly).
    guess_accelerations: np.ndarray | None = None
    # Name used in messages.
    name: str = "program"
    extras: dict = field(default_factory=dict)

    @property
    def support_lines(self) -> np.ndarray:
        """r_trot per step (Eq. 13-14) [m]."""
        return np.array(
            [
                support_line(step, self.robot, self.headings[step.index])
                for step in self.schedule.steps
            ]
        ).reshape(-1, 3)


def _min_jerk(s: np.ndarray) -> np.ndarray:
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def long_term_spec(scenario: Scenario, start=None, start_velocity=None) -> ProblemSpec:
    """The whole task of `scenario` as a ProblemSpec, from `start` (x, y) at rest.

    The initial guess follows a minimum-jerk time profile along the straight line from
    start to target, pushed radially out of the obstacles the planner knows, at the
    nominal height over the terrain; footholds at the guess's CoM at mid-stance.
    """
    robot = scenario.robot
    terrain = TerrainModel(scenario.terrain)
    schedule = build_schedule(scenario.gait, scenario.planner.sample_interval)
    start_xy = np.asarray(scenario.task.start if start is None else start, dtype=float)[:2]
    target_xy = np.asarray(scenario.task.target, dtype=float)
    d = target_xy - start_xy
    # The heading of a long-term plan: the direction from start to target (the robot
    # faces the target for the whole plan; every step shares it); along x if they meet.
    heading = float(np.arctan2(d[1], d[0])) if np.linalg.norm(d) > 1e-9 else 0.0
    headings = np.full(len(schedule.steps), heading)
    obstacles = [ob for ob in scenario.obstacles if ob.known_to_planner]

    N = schedule.num_samples
    times = schedule.times
    s = _min_jerk(times / times[-1])
    xy = start_xy + s[:, None] * d
    ground = terrain.height(xy[:, 0], xy[:, 1])
    guess = np.column_stack([xy, ground + robot.nominal_com_height])
    guess = push_out_of_obstacles(guess, obstacles)
    footholds = []
    for step in schedule.steps:
        k = (step.stance_begin + step.stance_end) // 2
        p = np.array([guess[k, 0], guess[k, 1], 0.0])
        footholds.append(p)
    footholds = push_out_of_obstacles(np.array(footholds).reshape(-1, 3), obstacles)
    footholds[:, 2] = terrain.height(footholds[:, 0], footholds[:, 1])
    # CoM guess height over the footholds actually used.
    for k in range(N + 1):
        j = schedule.last_step_of_sample[min(k, N - 1)]
        guess[k, 2] = max(guess[k, 2], footholds[j, 2] + robot.nominal_com_height)

    duration = schedule.duration
    speed = scenario.task.desired_speed
    if speed <= 0:
        speed = np.linalg.norm(d) / duration
    forward = np.array([np.cos(heading), np.sin(heading), 0.0])
    reference = np.tile(speed * forward, (N, 1))
    if start_velocity is None:
        start_velocity = np.zeros(3)
    start_position = np.array([start_xy[0], start_xy[1], guess[0, 2]])
    previous = np.array([start_xy[0], start_xy[1], float(terrain.height(*start_xy))])
    return ProblemSpec(
        robot=robot,
        weights=scenario.costs,
        terrain=terrain,
        schedule=schedule,
        headings=headings,
        obstacles=obstacles,
        initial_position=start_position,
        initial_velocity=np.asarray(start_velocity, dtype=float),
        previous_foothold=previous,
        reference_velocity=reference,
        final_position=target_xy,
        final_position_tolerance=scenario.task.final_position_tolerance,
        final_velocity_tolerance=scenario.task.final_velocity_tolerance,
        guess_positions=guess,
        guess_footholds=footholds,
        name="long-term",
    )


def guess_accelerations(spec: ProblemSpec) -> np.ndarray:
    """Accelerations that reproduce the guessed positions by finite differences, g in
    aerial intervals."""
    T = spec.schedule.dt
    c = spec.guess_positions
    v = np.gradient(c, T, axis=0)
    a = np.diff(v, axis=0) / T
    a[~spec.schedule.stance] = GRAVITY
    return a
