"""What one program is asked to do: the data that the assembler turns into a program.

The long-term planner and the MPC fill the same `ProblemSpec`; only its contents differ
(the whole task with final boxes versus three steps from the measured state with a
velocity sequence from the vector field).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from drake_locomotion.gait import Schedule, build_schedule, support_line
from drake_locomotion.obstacles import clearance_radius, push_out_of_obstacles
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.scenario import CostWeights, Gait, Obstacle, Robot, Scenario
from drake_locomotion.terrain import TerrainModel
from drake_locomotion.torso import TorsoBox, duck_below, row_clearance, torso_box_from_model

# The CoP may sit this far from the line between the two supporting feet, at both ends
# of every stance sample [m]: half the model's foot-sphere radius (0.025 m). Exactly on
# the line (0) is infeasible for walking with piecewise-constant c̈ (see
# constraints.add_support_line_eq13); 5 mm stalls the SQP on walk_flat; at 1 cm the
# MPC overshoots the path by 1.5 cm after tests/test_systems.py's lateral push. The
# knot-only formulation left the end-of-sample CoP up to 1.8 cm off the line.
SUPPORT_LINE_HALF_WIDTH = 0.0125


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
    # Eq. (9)'s r_low at the knots of step 0 (the MPC: what the measured state can still
    # keep, after a landing lower than the plan's), or None for robot.leg_length_min [m].
    first_step_leg_length_min: float | None = None
    # Eq. (9)'s r_upp at the knots of step 0 (the MPC: what the take-off from the
    # measured state needs), or None for robot.leg_length_max [m].
    first_step_leg_length_max: float | None = None
    # Eq. (8)'s lower CoM height above the foothold at the knots of step 0 (the MPC:
    # what a landing's measured sink can still keep, scenario.Mpc.landing_height_min),
    # or None for robot.com_height_min [m].
    first_step_height_min: float | None = None
    # The same bound per step (S,) on the stances after the horizon's own flights (the
    # MPC: what each predicted landing's sink can keep, scenario.Mpc.
    # predicted_landing_height_min; NaN: robot.com_height_min), or None [m].
    step_height_mins: np.ndarray | None = None
    # MPC terminal cost target (x, y) and weight (costs.add_terminal_cost), or None.
    terminal_position: np.ndarray | None = None
    terminal_weight: float = 0.0
    # MPC only: weight of the lateral capture term at the horizon's end
    # (costs.add_capture_cost_eq4) [1/m²]; 0: none (the paper's program).
    capture_weight: float = 0.0
    # Its dead band [m]: only |e_lᵀ(ξ_N - p_S)| beyond it is penalized (a slack
    # variable, formulation.Variables.s); 0: the whole offset.
    capture_dead_band: float = 0.0
    # Initial guess: per-knot CoM positions (N+1, 3) and per-step footholds (S, 3).
    guess_positions: np.ndarray | None = None
    guess_footholds: np.ndarray | None = None
    # Optional guessed accelerations (N, 3): when given, the guessed CoM trajectory is
    # their exact integration from the initial state (dynamics rows hold exactly).
    guess_accelerations: np.ndarray | None = None
    # Half-width w of the strip around the support line that the CoP must stay in at
    # both ends of every stance sample (Eq. 13, constraints.add_support_line_eq13) [m].
    support_line_half_width: float = SUPPORT_LINE_HALF_WIDTH
    # The torso box kept clear of the obstacles too (obstacle_rows.add_torso_clearance_eq16),
    # or None for the CoM point alone.
    torso: TorsoBox | None = None
    # The strip's half-width on the program's first sample (interval 0) alone, or None
    # for `support_line_half_width` there too [m]. The MPC widens it to the foot radius
    # (scenario.MpcSupportLine): see `reactive.mpc.Mpc._spec`.
    first_sample_half_width: float | None = None
    # Half-width of the strip that the mean of each stance interval's two end moments,
    # (μ_i + μ⁺_i) / 2, must keep in a program with a flight, or None for no such row
    # [m] (constraints.add_support_line_eq13; the MPC's, scenario.MpcSupportLine).
    flight_mean_half_width: float | None = None
    # A known extra CoM acceleration beside the contact force and gravity, (3,) or one
    # per sample (N, 3) (the MPC's estimate of a push), or None [m/s²]; it
    # enters the dynamics rows alone (constraints.add_dynamics): every contact row
    # (friction, CoP, support line, unilateral contact) is on c̈ = f/m + g.
    external_acceleration: np.ndarray | None = None
    # The take-off rows (a scenario.TakeoffRows, planning/takeoff_rows.py), or None:
    # the long-term plan's with planner.takeoff_rows, the MPC's with its in_mpc.
    takeoff_rows: object | None = None
    # The take-off rows whose stances get Eq. (8)'s c̈_z bound raised to their a_leg
    # (`takeoff_rows.takeoff_upper_eq8`; their acceleration_eq8, in the MPC
    # acceleration_eq8_in_mpc), or None: a_max on every stance sample.
    takeoff_eq8: object | None = None
    # Name used in messages.
    name: str = "program"
    extras: dict = field(default_factory=dict)

    def strip_half_widths(self, samples) -> np.ndarray:
        """The support-line strip's half-width w of each sample index in `samples` [m]."""
        ks = np.asarray(samples, dtype=int)
        w = np.full(ks.shape, float(self.support_line_half_width))
        if self.first_sample_half_width is not None:
            w[ks == 0] = float(self.first_sample_half_width)
        return w

    def strip_mean_half_widths(self, samples) -> np.ndarray:
        """Per sample index in `samples`, the half-width of the strip of the interval's
        mean moment (`flight_mean_half_width`), NaN where there is no such row: every
        stance sample of a schedule with an aerial sample, none without one [m]."""
        ks = np.asarray(samples, dtype=int)
        w = self.flight_mean_half_width
        if w is None or self.schedule.stance.all():
            return np.full(ks.shape, np.nan)
        return np.full(ks.shape, float(w))

    @property
    def support_lines(self) -> np.ndarray:
        """r_trot per step (Eq. 13-14) [m], a new array each call. Computed once per
        (schedule, robot, headings) in `_SUPPORT_LINES`: an MPC period reads it 3-4
        times (the guess's support-line rises, the measured leg bounds, the plan read
        back), each a Python loop over the steps."""
        headings = np.asarray(self.headings)
        key = (id(self.schedule), id(self.robot), headings.dtype.str, headings.tobytes())
        hit = _SUPPORT_LINES.get(key)
        if hit is None or hit[0] is not self.schedule or hit[1] is not self.robot:
            lines = np.array(
                [
                    support_line(step, self.robot, headings[step.index])
                    for step in self.schedule.steps
                ]
            ).reshape(-1, 3)
            # The schedule and robot are kept with their lines, so their ids stay theirs.
            hit = _SUPPORT_LINES[key] = (self.schedule, self.robot, lines)
            if len(_SUPPORT_LINES) > _SUPPORT_LINES_KEPT:
                _SUPPORT_LINES.pop(next(iter(_SUPPORT_LINES)))
        return hit[2].copy()


# `ProblemSpec.support_lines` of the last specs read, oldest first.
_SUPPORT_LINES: dict = {}
_SUPPORT_LINES_KEPT = 64


def _min_jerk(s: np.ndarray) -> np.ndarray:
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _smoothstep(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3 - 2 * u)


def detour_sides(start_xy, target_xy, obstacles, robot: Robot) -> list[int]:
    """Per obstacle, the side (+1 left, -1 right of the start-target line, 0 none) the
    first detour guess passes it on: the side away from its center, which is the
    shorter way round a single cylinder; left when the center is on the line."""
    out = []
    for ob, blocking in _blocking(start_xy, target_xy, obstacles, robot):
        if not blocking:
            out.append(0)
            continue
        _, lateral = _line_coordinates(start_xy, target_xy, ob.center)
        out.append(-1 if lateral > 0 else 1)
    return out


def _line_coordinates(start_xy, target_xy, point):
    """(along, lateral) coordinates of `point` on the start-target line [m]."""
    d = np.asarray(target_xy, dtype=float) - np.asarray(start_xy, dtype=float)
    e = d / max(np.linalg.norm(d), 1e-12)
    n = np.array([-e[1], e[0]])
    q = np.asarray(point, dtype=float)[:2] - np.asarray(start_xy, dtype=float)
    return float(q @ e), float(q @ n)


def _body_clearance(ob: Obstacle, robot: Robot, margin: float) -> float:
    """Lateral distance from a vertical cylinder's axis at which the detour guess passes
    it: the CoM's clearance r_obs + r_sec plus `margin` [m]. (Wider, to keep the feet
    clear too, made the SQP slower: the solver finds the pair's way past the cylinder.)"""
    del robot
    return clearance_radius(ob) + margin


def _blocking(start_xy, target_xy, obstacles, robot: Robot, margin: float = 0.05):
    """(obstacle, whether the straight start-target line passes too close to it)."""
    length = float(
        np.linalg.norm(np.asarray(target_xy, dtype=float) - np.asarray(start_xy, dtype=float))
    )
    out = []
    for ob in obstacles:
        if ob.kind != "vertical":
            out.append((ob, False))
            continue
        along, lateral = _line_coordinates(start_xy, target_xy, ob.center)
        D = _body_clearance(ob, robot, margin)
        out.append((ob, abs(lateral) < D and -D < along < length + D))
    return out


def detour_offsets(
    along: np.ndarray, start_xy, target_xy, obstacles, robot: Robot, sides, margin: float = 0.05
) -> np.ndarray:
    """The lateral offset [m] of the detour guess at each `along` coordinate [m]: for
    each blocking vertical cylinder, a plateau at the side's passing distance (the axis'
    lateral coordinate ± `_body_clearance`) over the cylinder's extent plus a body
    half-length on each side, joined to the straight line by smoothstep ramps as long as
    the lateral step bound allows (at most robot.step_lateral_max per forward step).
    Offsets of several cylinders are combined by the largest magnitude."""
    along = np.asarray(along, dtype=float)
    length = float(
        np.linalg.norm(np.asarray(target_xy, dtype=float) - np.asarray(start_xy, dtype=float))
    )
    out = np.zeros_like(along)
    for (ob, blocking), side in zip(
        _blocking(start_xy, target_xy, obstacles, robot, margin), sides
    ):
        if not blocking or side == 0:
            continue
        u_c, y_c = _line_coordinates(start_xy, target_xy, ob.center)
        D = _body_clearance(ob, robot, margin)
        amplitude = y_c + side * D
        plateau = clearance_radius(ob) + robot.hip_half_length
        # The ramp's steepest slope is 1.5 A / H: keep it under the lateral step bound
        # per (about) a quarter of the forward step bound.
        slope = robot.step_lateral_max / max(0.5 * robot.step_forward_max, 1e-3)
        ramp = 1.5 * abs(amplitude) / max(slope, 1e-3)
        up = min(ramp, max(u_c - plateau, 1e-3))
        down = min(ramp, max(length - (u_c + plateau), 1e-3))
        rise = _smoothstep((along - (u_c - plateau - up)) / up)
        fall = 1.0 - _smoothstep((along - (u_c + plateau)) / down)
        y = amplitude * np.minimum(rise, fall)
        out = np.where(np.abs(y) > np.abs(out), y, out)
    return out


def remaining_gait(gait: Gait, from_step: int) -> Gait:
    """The segments of `gait` from step `from_step` on (0-based): the segment in progress
    keeps its remaining steps, later segments are kept whole."""
    total = sum(seg.steps for seg in gait.segments)
    if not 0 <= from_step < total:
        raise ValueError(f"from_step {from_step} is outside the gait's {total} steps")
    segments = []
    first = 0
    for seg in gait.segments:
        last = first + seg.steps
        if last > from_step:
            segments.append(replace(seg, steps=last - max(first, from_step)))
        first = last
    return Gait(segments=segments)


# A re-plan's heading keeps the halted robot's body envelope this far outside the
# rows of Eq. (16) round a vertical cylinder at its start (`start_clear_heading_eq16`)
# [m]: from a start 0.4 mm inside them every re-plan of obstacle_target's halt hit the
# SQP's iteration limit, from 0.8-4 mm outside they converged in 5-6 iterations.
START_ROW_MARGIN = 0.005
# Headings tried between the direction to the target and the robot's own [-].
START_HEADING_TRIES = 8


def start_clear_heading_eq16(
    torso: TorsoBox | None,
    obstacles,
    start,
    start_velocity,
    dt: float,
    direction: float,
    robot_heading: float | None,
) -> float:
    """The heading [rad] of a re-plan from the measured CoM `start` (x, y, z) and
    `start_velocity`: the `direction` to the target, unless the robot's body envelope
    turned to it meets the torso rows of Eq. (16) round a vertical cylinder (within
    START_ROW_MARGIN, `torso.row_clearance`) at the start or where the start velocity
    carries the CoM in one sample interval `dt` [s]. The CoM cannot move out of them in
    one sample, so such a program is infeasible from its first knot (a robot halted
    beside a post, whose yaw is the old plan's `robot_heading`, turned to the target
    swings its side into the post). Then the first of START_HEADING_TRIES headings from
    `direction` toward `robot_heading` whose envelope clears the rows by the margin, or
    if none does the clearest of them and `direction`. Without a torso box, vertical
    cylinders or `robot_heading`: `direction`."""
    posts = [ob for ob in obstacles if ob.kind == "vertical"]
    if torso is None or not posts or robot_heading is None:
        return direction
    c0 = np.asarray(start, dtype=float)[:2]
    points = (c0, c0 + dt * np.asarray(start_velocity, dtype=float)[:2])

    def clearance(psi: float) -> float:
        return min(row_clearance(torso, ob, q, psi) for ob in posts for q in points)

    if clearance(direction) >= START_ROW_MARGIN:
        return direction
    turn = (float(robot_heading) - direction + np.pi) % (2 * np.pi) - np.pi
    tries = [direction + turn * i / START_HEADING_TRIES for i in range(1, START_HEADING_TRIES + 1)]
    for psi in tries:
        if clearance(psi) >= START_ROW_MARGIN:
            return float(psi)
    return float(max([direction, *tries], key=clearance))


def long_term_spec(
    scenario: Scenario,
    start=None,
    start_velocity=None,
    *,
    from_step: int = 0,
    extra_obstacles=(),
    sides=None,
    previous_foothold=None,
    first_foothold=None,
    start_heading=None,
) -> ProblemSpec:
    """The task of `scenario` as a ProblemSpec: the whole task from `task.start` at rest
    by default; or the remaining task, from `start` (x, y, or a measured CoM position
    x, y, z) with `start_velocity`, over the gait's steps from `from_step` on (the
    support pairs keep alternating as in the whole plan), keeping clear of the
    obstacles the planner knows and of `extra_obstacles` (e.g. those the MPC saw).
    With `first_foothold` (x, y, z) the first step stands there (Eq. 11's fixed
    foothold: a re-plan from a stance on its measured feet). With `start_heading` (the
    robot's yaw at a re-plan's `start` [rad]) the plan's heading is turned from the
    direction to the target toward it where the body envelope at the start would meet
    a post's rows (`start_clear_heading_eq16`).

    The initial guess follows a minimum-jerk time profile along the line from start to
    target, detouring around each vertical cylinder near that line on the side `sides`
    gives (per known obstacle, +1 left, -1 right; `detour_sides` by default), then
    pushed radially out of every obstacle, at the nominal height over the terrain;
    footholds at the guess's CoM at mid-stance. With planner.step_forward_max on a step
    terrain, the footholds are then spaced within that bound (`plan_step_box_guess`) and
    the CoM guess re-timed through them (`_com_through_footholds`).
    """
    robot = plan_robot(scenario)
    terrain = TerrainModel(scenario.terrain)
    gait = remaining_gait(scenario.gait, from_step) if from_step else scenario.gait
    schedule = build_schedule(gait, scenario.planner.sample_interval, first_pair=from_step % 2)
    raw_start = np.asarray(scenario.task.start if start is None else start, dtype=float)
    start_xy = raw_start[:2]
    target_xy = np.asarray(scenario.task.target, dtype=float)
    d = target_xy - start_xy
    # The heading of a long-term plan: the direction from start to target (the robot
    # faces the target for the whole plan; every step shares it); along x if they meet.
    direction = float(np.arctan2(d[1], d[0])) if np.linalg.norm(d) > 1e-9 else 0.0
    obstacles = [ob for ob in scenario.obstacles if ob.known_to_planner]
    for ob in extra_obstacles:
        if not any(_same_obstacle(ob, known) for known in obstacles):
            obstacles.append(ob)
    torso = scenario_torso(scenario)
    if torso is not None:  # the plan's extra margin round a post (torso_plan_margin)
        torso = replace(torso, post_margin=scenario.obstacle_avoidance.torso_plan_margin)
    heading = direction
    if start_heading is not None and start is not None:
        heading = start_clear_heading_eq16(
            torso,
            obstacles,
            raw_start,
            np.zeros(3) if start_velocity is None else start_velocity,
            scenario.planner.sample_interval,
            direction,
            start_heading,
        )
    headings = np.full(len(schedule.steps), heading)

    N = schedule.num_samples
    times = schedule.times
    s = _min_jerk(times / times[-1])
    xy = start_xy + s[:, None] * d
    if sides is None:
        sides = detour_sides(start_xy, target_xy, obstacles, robot)
    length = float(np.linalg.norm(d))
    if length > 1e-9 and any(sides):
        normal = np.array([-d[1], d[0]]) / length
        xy = (
            xy
            + detour_offsets(s * length, start_xy, target_xy, obstacles, robot, sides)[:, None]
            * normal
        )
    ground = terrain.height(xy[:, 0], xy[:, 1])
    guess = np.column_stack([xy, ground + robot.nominal_com_height])
    guess = push_out_of_obstacles(guess, obstacles)
    footholds = []
    for step in schedule.steps:
        k = (step.stance_begin + step.stance_end) // 2
        p = np.array([guess[k, 0], guess[k, 1], 0.0])
        footholds.append(p)
    footholds = push_out_of_obstacles(np.array(footholds).reshape(-1, 3), obstacles)
    if scenario.planner.step_forward_max is not None and scenario.terrain.kind == "step":
        start_foothold = start_xy if previous_foothold is None else previous_foothold
        footholds = plan_step_box_guess(footholds, start_foothold, heading, robot)
        guess[:, :2] = _com_through_footholds(guess[:, :2], times, schedule, footholds)
        guess[:, 2] = terrain.height(guess[:, 0], guess[:, 1]) + robot.nominal_com_height
    footholds[:, 2] = terrain.height(footholds[:, 0], footholds[:, 1])
    # CoM guess height over the footholds actually used.
    for k in range(N + 1):
        j = schedule.last_step_of_sample[min(k, N - 1)]
        guess[k, 2] = max(guess[k, 2], footholds[j, 2] + robot.nominal_com_height)
    guess = duck_torso_under(guess, obstacles, torso, heading)

    duration = schedule.duration
    speed = scenario.task.desired_speed
    if speed <= 0:
        speed = np.linalg.norm(d) / duration
    # Toward the target (along the heading unless a re-plan turned it).
    forward = np.array([np.cos(direction), np.sin(direction), 0.0])
    reference = np.tile(speed * forward, (N, 1))
    if start_velocity is None:
        start_velocity = np.zeros(3)
    if raw_start.size >= 3:
        start_position = raw_start[:3].copy()
        guess[0] = start_position
    else:
        start_position = np.array([start_xy[0], start_xy[1], guess[0, 2]])
    if previous_foothold is None:
        previous = np.array([start_xy[0], start_xy[1], float(terrain.height(*start_xy))])
    else:
        previous = np.asarray(previous_foothold, dtype=float).copy()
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
        torso=torso,
        takeoff_rows=scenario.planner.takeoff_rows,
        takeoff_eq8=takeoff_eq8_rows(scenario.planner.takeoff_rows, in_mpc=False),
        name="long-term",
        extras={"detour_sides": list(sides), "from_step": from_step},
        fixed_first_foothold=None
        if first_foothold is None
        else np.asarray(first_foothold, dtype=float).copy(),
    )


def takeoff_eq8_rows(rows, in_mpc: bool):
    """`ProblemSpec.takeoff_eq8` of a program from the scenario's `planner.takeoff_rows`:
    the rows when their acceleration_eq8 (the long-term plan) or acceleration_eq8_in_mpc
    (`in_mpc`: an MPC horizon) is on, else None."""
    if rows is None:
        return None
    on = rows.acceleration_eq8_in_mpc if in_mpc else rows.acceleration_eq8
    return rows if on else None


def scenario_torso(scenario: Scenario) -> TorsoBox | None:
    """The body envelope the programs of `scenario` keep clear of its obstacles, or None
    (obstacle_avoidance.torso off, "auto" for the point-mass plant, or no obstacles)."""
    avoid = scenario.obstacle_avoidance
    on = scenario.simulation.plant == "multibody" if avoid.torso == "auto" else avoid.torso
    if not on or not scenario.obstacles:
        return None
    return torso_box_from_model(avoid.torso_sample_spacing, margin=avoid.torso_margin)


def mpc_torso(scenario: Scenario) -> TorsoBox | None:
    """`scenario_torso` with the MPC's tube round the vertical cylinders
    (obstacle_avoidance.torso_tube_rate, torso_tube_max; `torso.tube_margins`)."""
    torso = scenario_torso(scenario)
    if torso is None:
        return None
    avoid = scenario.obstacle_avoidance
    return replace(torso, tube_rate=avoid.torso_tube_rate, tube_max=avoid.torso_tube_max)


def plan_step_box_guess(footholds, previous, heading: float, robot: Robot) -> np.ndarray:
    """The guessed footholds (steps x 3) [m] spaced within Eq. (10)'s forward bound
    l_upp = robot.step_forward_max along `heading`: first each one pulled up to at least
    l_upp behind the next (from the last, which stays), then each one held to at most
    l_upp ahead of the one before (from `previous`, the foothold before the first). On a
    step terrain the pieces of Eq. (15) follow the guess (`constraints.pair_pieces`): a
    guess crossing the edge in steps within the bound gives the plan pieces it can reach
    within it. Lateral offsets and z are left as they are."""
    e = np.array([np.cos(heading), np.sin(heading)])
    out = np.array(footholds, dtype=float)
    ahead = out[:, :2] @ e
    bound = float(robot.step_forward_max)
    for j in range(len(ahead) - 2, -1, -1):
        ahead[j] = max(ahead[j], ahead[j + 1] - bound)
    base = float(np.asarray(previous, dtype=float)[:2] @ e)
    for j in range(len(ahead)):
        ahead[j] = min(ahead[j], base + bound)
        base = ahead[j]
    out[:, :2] += np.outer(ahead - out[:, :2] @ e, e)
    return out


def _com_through_footholds(xy, times, schedule, footholds) -> np.ndarray:
    """The CoM guess (samples x 2) [m] re-timed to pass over each guessed foothold at its
    stance's middle sample (piecewise linear in time between them), from the guess's
    first sample to its last."""
    mids = [times[(st.stance_begin + st.stance_end) // 2] for st in schedule.steps]
    knots_t = np.concatenate([[times[0]], mids, [times[-1]]])
    out = np.empty_like(xy)
    for i in range(2):
        knots = np.concatenate([[xy[0, i]], footholds[:, i], [xy[-1, i]]])
        out[:, i] = np.interp(times, knots_t, knots)
    return out


def plan_robot(scenario: Scenario) -> Robot:
    """The robot of the long-term plan: `body_robot`'s, with Eq. (10)'s forward bound
    planner.step_forward_max when that is set (the MPC keeps robot.step_forward_max)."""
    robot = body_robot(scenario)
    if scenario.planner.step_forward_max is None:
        return robot
    return replace(robot, step_forward_max=float(scenario.planner.step_forward_max))


def body_robot(scenario: Scenario) -> Robot:
    """The robot of the programs of `scenario`: with the body envelope kept out
    (`scenario_torso`), Eq. (9)'s r_low is obstacle_avoidance.torso_leg_length_min when
    set (the crouch under a bar); otherwise scenario.robot itself."""
    low = scenario.obstacle_avoidance.torso_leg_length_min
    if low is None or scenario_torso(scenario) is None:
        return scenario.robot
    return replace(scenario.robot, leg_length_min=float(low))


def duck_torso_under(guess: np.ndarray, obstacles, torso: TorsoBox | None, heading: float):
    """The guessed CoM positions (N+1, 3) lowered where the torso box would meet a
    horizontal cylinder above the CoM, so that it passes under it."""
    if torso is None:
        return guess
    out = np.array(guess, dtype=float)
    for ob in obstacles:
        if ob.kind != "horizontal":
            continue
        for k in range(len(out)):
            if ob.center[1] < out[k, 2]:
                continue
            z = duck_below(torso, ob, out[k], heading)
            if z is not None and z < out[k, 2]:
                out[k, 2] = z
    return out


def _same_obstacle(a: Obstacle, b: Obstacle) -> bool:
    return (
        a.kind == b.kind
        and list(a.center) == list(b.center)
        and a.radius == b.radius
        and a.security_radius == b.security_radius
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
