"""Physical consistency of a loaded scenario (`validate_scenario`) and the sqp options'
ranges."""

import dataclasses
import math
import re

from drake_locomotion.planning.solver_options import SolverOptionError, normalize_solver_options
from drake_locomotion.robots.catalog import ROBOT_MODELS
from drake_locomotion.scenario.fields import _check_node, _require, _require_one_of
from drake_locomotion.scenario.sqp_options import Solver, SqpOptions
from drake_locomotion.scenario.tree import (
    CONTACT_APPROXIMATIONS,
    GAIT_KINDS,
    MAX_OBSTACLES,
    MAX_PUSHES,
    OBSTACLE_KINDS,
    PLANT_KINDS,
    SOLVER_NAMES,
    TERRAIN_KINDS,
    GaitSegment,
    Scenario,
    ScenarioError,
)


def _option_path(where: str, name: str) -> str:
    return f"{where}.options.{name}" if re.fullmatch(r"\w+", name) else f"{where}.options.'{name}'"


def _with_normalized_options(solver: Solver, where: str) -> Solver:
    """`solver` with its Drake options as Drake's solver takes them (solver_options.py);
    raises ScenarioError naming a bad option. The sqp solver takes none."""
    if solver.name == "sqp":
        if solver.options:
            raise ScenarioError(
                f"{where}.options: the sqp solver takes no Drake options (got "
                f"{', '.join(map(str, solver.options))}); its options are {where}.sqp"
            )
        return solver
    try:
        options = normalize_solver_options(solver.name, solver.options)
    except SolverOptionError as e:
        raise ScenarioError(f"{_option_path(where, e.option)}: {e.message}") from None
    return dataclasses.replace(solver, options=options)


SQP_QP_SOLVERS = ("piqp", "clarabel")
SQP_HESSIAN_MODES = ("augmented", "projected", "gauss_newton")


def _validate_sqp_options(where: str, o: SqpOptions) -> None:
    """The sqp options' kinds are checked by the schema; their ranges and names here."""
    for name in (
        "tolerance",
        "kkt_tolerance",
        "feasibility_tolerance",
        "qp_tolerance",
        "real_time_tolerance",
        "real_time_horizon_tolerance",
        "real_time_lifted_tolerance",
    ):
        value = getattr(o, name)
        _require(0 < value < 1, f"{where}.sqp.{name}: must lie in (0, 1), got {value}")
    soft = o.real_time_soft_lifted_tolerance
    _require(
        soft is None or 0 < soft < 1,
        f"{where}.sqp.real_time_soft_lifted_tolerance: must lie in (0, 1), got {soft}",
    )
    for name in ("regularization", "augmentation", "elastic_weight", "real_time_elastic_proximal"):
        value = getattr(o, name)
        _require(0 <= value < 1e12, f"{where}.sqp.{name}: must lie in [0, 1e12), got {value}")
    _require(
        0 <= o.real_time_elastic_settled < 1,
        f"{where}.sqp.real_time_elastic_settled: must lie in [0, 1),"
        f" got {o.real_time_elastic_settled}",
    )
    _require(
        1 <= o.real_time_hard_qp_iterations <= 200,
        f"{where}.sqp.real_time_hard_qp_iterations: must lie in [1, 200],"
        f" got {o.real_time_hard_qp_iterations}",
    )
    _require(
        0 <= o.real_time_elastic_carry <= 100,
        f"{where}.sqp.real_time_elastic_carry: must lie in [0, 100],"
        f" got {o.real_time_elastic_carry}",
    )
    _require(
        0 <= o.real_time_elastic_predict <= 1,
        f"{where}.sqp.real_time_elastic_predict: must lie in [0, 1],"
        f" got {o.real_time_elastic_predict}",
    )
    _require(
        0 <= o.far_row_margin < 100,
        f"{where}.sqp.far_row_margin: must lie in [0, 100), got {o.far_row_margin}",
    )
    _require(
        1 <= o.max_iterations <= 10000,
        f"{where}.sqp.max_iterations: must lie in [1, 10000], got {o.max_iterations}",
    )
    _require_one_of(o.qp_solver, SQP_QP_SOLVERS, f"{where}.sqp.qp_solver", "QP solver")
    _require_one_of(o.hessian, SQP_HESSIAN_MODES, f"{where}.sqp.hessian", "mode")


# Largest number of samples in a long-term plan [-] (walk_long has 300).
MAX_PLAN_SAMPLES = 20_000


def _aerial_reach(seg: GaitSegment) -> float:
    """The longest aerial duration a step of `seg` may have: its own, or the bound of a
    free one (whose samples the program holds) [s]."""
    if seg.timing is not None and len(seg.timing.aerial_duration) == 2:
        return max(seg.aerial_duration, seg.timing.aerial_duration[1])
    return seg.aerial_duration


def _validate_step_timing(p: str, seg: GaitSegment) -> None:
    """Each bound pair of `seg.timing` is empty or [min, max] around the segment's value."""
    if seg.timing is None:
        return
    for name in ("stance_duration", "aerial_duration"):
        bounds = getattr(seg.timing, name)
        where = f"{p}.timing.{name}"
        if not bounds:
            continue
        _require(len(bounds) == 2, f"{where}: needs [min, max] [s], got {bounds}")
        lo, hi = bounds
        _require(lo <= hi, f"{where}: min {lo} s is above max {hi} s")
        value = getattr(seg, name)
        _require(
            lo - 1e-9 <= value <= hi + 1e-9,
            f"{where}: the segment's {name} {value} s (the guess) is outside [{lo}, {hi}] s",
        )
    least = seg.timing.flight_duration_min
    if least is not None:
        bounds = seg.timing.aerial_duration
        where = f"{p}.timing.flight_duration_min"
        _require(len(bounds) == 2, f"{where}: needs a free aerial_duration [min, max]")
        _require(
            least <= bounds[1] + 1e-9,
            f"{where}: {least} s is above aerial_duration's max {bounds[1]} s",
        )


def validate_scenario(s: Scenario) -> None:
    """Checks the kinds and ranges of every field, then physical consistency; raises
    ScenarioError naming the field."""
    _check_node(dataclasses.asdict(s), Scenario, "")
    r = s.robot
    _require_one_of(r.model, ROBOT_MODELS, "robot.model", "robot model")
    _require(r.mass > 0, f"robot.mass: must be positive, got {r.mass}")
    _require(
        0 < r.leg_length_min < r.leg_length_max,
        "robot.leg_length_min/leg_length_max: need 0 < min < max",
    )
    _require(
        r.com_height_min < r.nominal_com_height < r.com_height_max,
        "robot.nominal_com_height: must lie between com_height_min and com_height_max",
    )
    _require(
        r.nominal_com_height <= r.leg_length_max,
        "robot.nominal_com_height: longer than leg_length_max",
    )
    for a, b in (
        ("step_forward_min", "step_forward_max"),
        ("step_lateral_min", "step_lateral_max"),
        ("cop_forward_min", "cop_forward_max"),
        ("cop_lateral_min", "cop_lateral_max"),
    ):
        _require(getattr(r, a) < getattr(r, b), f"robot.{a}: must be below {b}")
    _require(r.friction_coefficient >= 0, "robot.friction_coefficient: must be >= 0")
    _require(len(s.gait.segments) > 0, "gait.segments: needs at least one segment")
    for i, seg in enumerate(s.gait.segments):
        p = f"gait.segments[{i}]"
        _require_one_of(seg.kind, GAIT_KINDS, f"{p}.kind", "gait")
        _require(seg.steps >= 1, f"{p}.steps: must be >= 1")
        _require(seg.stance_duration > 0, f"{p}.stance_duration: must be positive")
        _require(seg.aerial_duration >= 0, f"{p}.aerial_duration: must be >= 0")
        if seg.kind == "flying_trot":
            _require(
                seg.aerial_duration > 0, f"{p}.aerial_duration: a flying_trot needs an aerial phase"
            )
    if s.planner.step_forward_max is not None:
        _require(
            r.step_forward_min < s.planner.step_forward_max <= r.step_forward_max,
            "planner.step_forward_max: must lie in (robot.step_forward_min, "
            "robot.step_forward_max]",
        )
    T = s.planner.sample_interval
    _require(T > 0, "planner.sample_interval: must be positive")
    for i, seg in enumerate(s.gait.segments):
        _validate_step_timing(f"gait.segments[{i}]", seg)
    samples = (
        sum(seg.steps * (seg.stance_duration + _aerial_reach(seg)) for seg in s.gait.segments) / T
    )
    _require(
        samples <= MAX_PLAN_SAMPLES,
        f"gait.segments: {samples:.0f} samples of planner.sample_interval {T} s; a plan may"
        " have at "
        f"most {MAX_PLAN_SAMPLES} (fewer steps or a longer interval)",
    )
    for i, seg in enumerate(s.gait.segments):
        for name in ("stance_duration", "aerial_duration"):
            d = getattr(seg, name)
            _require(
                abs(d / T - round(d / T)) < 1e-6,
                f"gait.segments[{i}].{name}: {d} s is not a multiple of planner.sample_interval"
                f" {T} s",
            )
    t = s.terrain
    _require_one_of(t.kind, TERRAIN_KINDS, "terrain.kind", "terrain")
    if t.kind == "height_map":
        _require(
            len(t.map_heights) >= 2
            and all(len(row) == len(t.map_heights[0]) >= 2 for row in t.map_heights),
            "terrain.map_heights: needs a rectangular grid of at least 2 x 2",
        )
        _require(len(t.map_origin) == 2, "terrain.map_origin: needs (x, y)")
        _require(t.map_spacing > 0, "terrain.map_spacing: must be positive")
    if t.kind == "step":
        _require(t.step_edge_margin >= 0, "terrain.step_edge_margin: must be >= 0")
    for name in ("start", "target"):
        _require(len(getattr(s.task, name)) == 2, f"task.{name}: needs (x, y)")
    _require(s.task.final_position_tolerance > 0, "task.final_position_tolerance: must be positive")
    _require(s.task.final_velocity_tolerance >= 0, "task.final_velocity_tolerance: must be >= 0")
    _require_one_of(s.solver.name, SOLVER_NAMES, "solver.name", "solver")
    _require_one_of(s.mpc.solver.name, SOLVER_NAMES, "mpc.solver.name", "solver")
    for where, solver in (("solver", s.solver), ("mpc.solver", s.mpc.solver)):
        _validate_sqp_options(where, solver.sqp)
        _with_normalized_options(solver, where)
    _require(
        len(s.obstacles) <= MAX_OBSTACLES,
        f"obstacles: {len(s.obstacles)} obstacles; at most {MAX_OBSTACLES}",
    )
    torso = s.obstacle_avoidance.torso
    _require(
        isinstance(torso, bool) or torso == "auto",
        f"obstacle_avoidance.torso: expected true, false or auto, got {torso!r}",
    )
    for i, ob in enumerate(s.obstacles):
        p = f"obstacles[{i}]"
        _require_one_of(ob.kind, OBSTACLE_KINDS, f"{p}.kind", "obstacle")
        _require(len(ob.center) == 2, f"{p}.center: needs two coordinates")
        _require(ob.radius > 0, f"{p}.radius: must be positive")
        _require(ob.security_radius >= 0, f"{p}.security_radius: must be >= 0")
        R = ob.radius + ob.security_radius
        if ob.kind == "vertical":
            for name in ("start", "target"):
                q = getattr(s.task, name)
                _require(
                    math.hypot(q[0] - ob.center[0], q[1] - ob.center[1]) > R,
                    f"task.{name}: {q} lies inside {p} (radius + security radius {R} m)",
                )
        elif s.terrain.kind == "flat":
            # On flat ground the CoM starts exactly at the nominal height (on other
            # terrain the start height depends on the first foothold; not checked).
            x0, z0 = s.task.start[0], s.terrain.height + r.nominal_com_height
            _require(
                math.hypot(x0 - ob.center[0], z0 - ob.center[1]) > R,
                f"task.start: the CoM starts at (x, z) = ({x0}, {z0}) m, inside {p} (radius + "
                f"security radius {R} m)",
            )
    vf = s.vector_field
    _require(vf.convergence_ratio >= 1, "vector_field.convergence_ratio: must be >= 1")
    _require(vf.convergence_distance > 0, "vector_field.convergence_distance: must be positive")
    _require(s.mpc.horizon_steps >= 1, "mpc.horizon_steps: must be >= 1")
    _require_one_of(s.simulation.plant, PLANT_KINDS, "simulation.plant", "plant")
    _require_one_of(
        s.simulation.contact_approximation,
        CONTACT_APPROXIMATIONS,
        "simulation.contact_approximation",
        "contact approximation",
    )
    ticks = s.simulation.controller_period / s.simulation.multibody_time_step
    _require(
        ticks >= 1.0 - 1e-9 and abs(ticks - round(ticks)) <= 1e-6,
        f"simulation.controller_period: {s.simulation.controller_period} s is not a whole"
        f" multiple of simulation.multibody_time_step {s.simulation.multibody_time_step} s",
    )
    _require(
        not (s.simulation.force_every_adaptive and s.simulation.force_every == 1),
        "simulation.force_every_adaptive: needs simulation.force_every >= 2 (the split rate"
        " whose ticks between decisions it makes decide), not 1",
    )
    limit = s.simulation.time_limit
    _require(
        len(s.simulation.pushes) <= MAX_PUSHES,
        f"simulation.pushes: {len(s.simulation.pushes)} pushes; at most {MAX_PUSHES}",
    )
    for i, push in enumerate(s.simulation.pushes):
        p = f"simulation.pushes[{i}]"
        _require(
            len(push.acceleration) == 3,
            f"{p}.acceleration: needs (x, y, z) [m/s²], got {push.acceleration}",
        )
        _require(
            bool(push.time_window or push.steps),
            f"{p}: needs time_window [t0, t1] or steps [first, last]",
        )
        if push.time_window:
            _require(
                len(push.time_window) == 2,
                f"{p}.time_window: needs [t0, t1] [s], got {push.time_window}",
            )
            t0, t1 = push.time_window
            _require(t0 < t1, f"{p}.time_window: t0 = {t0} s must come before t1 = {t1} s")
            _require(
                t0 < limit,
                f"{p}.time_window: starts at {t0} s, not before simulation.time_limit {limit} s"
                " (it would never act)",
            )
        if push.steps:
            _require(
                len(push.steps) in (1, 2),
                f"{p}.steps: needs [step] or [first, last] (0-based step indices), got"
                f" {push.steps}",
            )
            _require(
                push.steps[0] <= push.steps[-1],
                f"{p}.steps: first step {push.steps[0]} comes after last step {push.steps[-1]}",
            )
    # Reachability: the steps must be able to cover the distance.
    dx = s.task.target[0] - s.task.start[0]
    dy = s.task.target[1] - s.task.start[1]
    distance = math.hypot(dx, dy)
    steps = sum(seg.steps for seg in s.gait.segments)
    longest = (
        r.step_forward_max if s.planner.step_forward_max is None else s.planner.step_forward_max
    )
    reach = (steps + 1) * longest
    _require(
        distance <= reach,
        f"task.target: {s.task.target} is {distance:.2f} m away but {steps} steps of at "
        f"most {longest} m reach {reach:.2f} m (add steps or lengthen "
        "robot.step_forward_max or planner.step_forward_max)",
    )
