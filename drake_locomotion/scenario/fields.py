"""Checks of raw YAML against the scenario tree: each field's kind and the range of each
number (`_LIMITS_TEXT`), reported with the field's path."""

import dataclasses
import difflib
import math
import typing

from drake_locomotion.planning.solver_options import (
    Interval,
    check_number,
)
from drake_locomotion.scenario.mpc_options import (
    Mpc,
    MpcPushEstimate,
    MpcSupportLine,
    MpcTakeoffPhase,
    MpcTiming,
)
from drake_locomotion.scenario.sqp_options import SqpOptions
from drake_locomotion.scenario.tree import (
    CostWeights,
    GaitSegment,
    Obstacle,
    ObstacleAvoidance,
    Planner,
    Push,
    Robot,
    ScenarioError,
    Simulation,
    StepTiming,
    TakeoffRows,
    Task,
    Terrain,
    VectorField,
)

# The range of every number in the tree, by dataclass and field, with its unit: a
# value outside it (1e308, inf, nan included) is bad input, caught before anything is
# computed from it. Lists take the range element-wise.
_LIMITS_TEXT: dict[type, dict[str, str]] = {
    Robot: {
        "mass": "(0, 1000] kg",
        "nominal_com_height": "(0, 5] m",
        "leg_length_min": "(0, 5] m",
        "leg_length_max": "(0, 5] m",
        "step_forward_min": "[-5, 5] m",
        "step_forward_max": "[-5, 5] m",
        "step_lateral_min": "[-5, 5] m",
        "step_lateral_max": "[-5, 5] m",
        "cop_forward_min": "[-1, 1] m",
        "cop_forward_max": "[-1, 1] m",
        "cop_lateral_min": "[-1, 1] m",
        "cop_lateral_max": "[-1, 1] m",
        "hip_half_length": "[0, 5] m",
        "hip_half_width": "[0, 5] m",
        "friction_coefficient": "[0, 10]",
        "com_height_min": "(0, 5] m",
        "com_height_max": "(0, 5] m",
        "com_speed_max": "(0, 20] m/s",
        "com_acceleration_max": "(0, 500] m/s²",
    },
    GaitSegment: {
        "steps": "[1, 1000]",
        "stance_duration": "(0, 60] s",
        "aerial_duration": "[0, 10] s",
    },
    StepTiming: {
        "stance_duration": "(0, 60] s",
        "aerial_duration": "[0, 10] s",
        "duration_weight": "[0, 1e6] 1/s",
        "flight_duration_min": "(0, 10] s",
    },
    Terrain: {
        "height": "[-1000, 1000] m",
        "slope_angle_deg": "[-60, 60] deg",
        "slope_direction_deg": "[-360, 360] deg",
        "step_height": "[-5, 5] m",
        "step_x": "[-1000, 1000] m",
        "step_edge_margin": "[0, 1] m",
        "map_origin": "[-1000, 1000] m",
        "map_spacing": "[0.001, 100] m",
        "map_heights": "[-1000, 1000] m",
    },
    Obstacle: {
        "center": "[-1000, 1000] m",
        "radius": "(0, 100] m",
        "security_radius": "[0, 10] m",
    },
    ObstacleAvoidance: {
        "torso_sample_spacing": "[0.01, 1] m",
        "torso_margin": "[0, 1] m",
        "torso_plan_margin": "[0, 1] m",
        "torso_tube_rate": "[0, 10] m/s",
        "torso_tube_max": "[0, 1] m",
        "torso_leg_length_min": "(0, 5] m",
    },
    Task: {
        "start": "[-1000, 1000] m",
        "target": "[-1000, 1000] m",
        "final_position_tolerance": "(0, 10] m",
        "final_velocity_tolerance": "[0, 10] m/s",
        "desired_speed": "[0, 20] m/s",
    },
    CostWeights: {
        "forward_velocity": "[0, 1e6] s/m²",
        "lateral_velocity": "[0, 1e6] s/m²",
        "vertical_velocity": "[0, 1e6] s/m²",
        "acceleration": "[0, 1e6] s³/m²",
        "cop": "[0, 1e6] s³/m⁴",
        "com_height": "[0, 1e6] 1/(m² s)",
    },
    SqpOptions: {
        "max_iterations": "[1, 10000]",
        "tolerance": "(0, 1)",
        "kkt_tolerance": "(0, 1)",
        "feasibility_tolerance": "(0, 1)",
        "qp_tolerance": "(0, 1)",
        "regularization": "[0, 1e12)",
        "augmentation": "[0, 1e12)",
        "elastic_weight": "[0, 1e12)",
        "real_time_elastic_proximal": "[0, 1e12)",
        "real_time_elastic_settled": "[0, 1)",
        "real_time_hard_qp_iterations": "[1, 200]",
        "real_time_elastic_carry": "[0, 100]",
        "real_time_elastic_predict": "[0, 1]",
        "real_time_tolerance": "(0, 1)",
        "real_time_horizon_tolerance": "(0, 1)",
        "real_time_lifted_tolerance": "(0, 1)",
        "real_time_soft_lifted_tolerance": "(0, 1)",
        "far_row_margin": "[0, 100)",
    },
    Planner: {"sample_interval": "[0.001, 1] s", "step_forward_max": "(0, 5] m"},
    TakeoffRows: {
        "reach": "(0, 5] m",
        "torso_pitch_deg": "[0, 45] deg",
        "acceleration": "(0, 500] m/s²",
    },
    VectorField: {
        "convergence_speed": "(0, 10] m/s",
        "convergence_ratio": "[1, 100]",
        "convergence_distance": "(0, 100] m",
    },
    Mpc: {
        "horizon_steps": "[1, 20]",
        "max_consecutive_failures": "[1, 1000]",
        "accept_violation": "[0, 1]",
        "terminal_weight": "[0, 1e6] 1/m²",
        "capture_weight": "[0, 1e6] 1/m²",
        "capture_dead_band": "[0, 1] m",
        "reseed_last_foothold_within": "[0, 10] m",
        "reseed_at_predicted_com": "[0, 10] m",
        "landing_sqp_iterations": "[1, 10000]",
        "max_replans": "[0, 1000]",
        "halt_timeout": "(0, 3600] s",
        "replan_moving_after": "[0, 3600] s",
    },
    MpcTiming: {
        "max_shorten_samples": "[0, 100]",
        "max_lengthen_samples": "[0, 100]",
        "min_improvement": "[0, 1)",
        "cut_cost": "[0, 1e6]",
    },
    MpcTakeoffPhase: {
        "max_hold_samples": "[0, 20]",
        "lead_stances": "[0, 10]",
        "push_samples": "[0, 100]",
        "min_lag": "[0, 10] s",
    },
    MpcPushEstimate: {
        "gain": "[0, 1]",
        "max_acceleration": "[0, 50] m/s²",
        "fade_time": "(0, 100] s",
    },
    MpcSupportLine: {
        "current_sample_half_width": "[0, 0.1] m",
        "half_width": "[0, 0.1] m",
        "flight_mean_half_width": "[0, 0.1] m",
    },
    Push: {
        "steps": "[0, 10000]",
        "time_window": "[0, 3600] s",
        "acceleration": "[-50, 50] m/s²",
    },
    Simulation: {
        "time_limit": "(0, 3600] s",
        "target_tolerance": "(0, 10] m",
        "stop_speed": "(0, 10] m/s",
        "multibody_time_step": "[1e-5, 0.01] s",
        "contact_dissipation": "[0, 1000] s/m",
        "controller_period": "[1e-5, 0.01] s",
        "swing_height": "[0, 1] m",
        "flight_swing_height": "[0, 1] m",
        "flight_carry_free_feet": "[0, 4]",
        "takeoff_pitch_momentum": "[0, 5] rad/m",
        "takeoff_window": "[0, 1] s",
        "takeoff_crouch": "[0, 0.2] m",
        "straddle_pitch_time": "[0, 2] s",
        "landing_low_flight_margin": "[0, 0.3] m",
        "takeoff_arc_stroke": "[0, 60] m/s²",
        "walk_line_max_offset": "[0, 0.2] m",
        "failed_foothold_max_shift": "[0, 0.4] m",
        "force_every": "[1, 10]",
        "target_realtime_rate": "[0, 1000]",
        "visualizer_publish_period": "[0.001, 1] s",
    },
}


_LIMITS = {
    cls: {name: Interval.parse(text) for name, text in fields.items()}
    for cls, fields in _LIMITS_TEXT.items()
}


def field_limit(schema: type, name: str) -> Interval | None:
    """The range of numeric field `name` of dataclass `schema`, or None."""
    return _LIMITS.get(schema, {}).get(name)


def check_field_value(schema: type, name: str, value) -> str | None:
    """Why `value` does not fit field `name` of `schema` (type and range), or None."""
    hint = typing.get_type_hints(schema)[name]
    limit = field_limit(schema, name)
    if limit is None:
        return None
    return check_number(value, limit, integer=hint is int)


# Largest number of YAML nodes a scenario may hold (a guard against alias bombs).
_MAX_NODES = 200_000


def _shown(value) -> str:
    text = "null" if value is None else repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _join(path: str, key) -> str:
    return f"{path}.{key}" if path else str(key)


def _check_node(value, schema, path: str, limit: Interval | None = None, budget=None) -> None:
    """Raises ScenarioError naming `path` where raw YAML `value` does not fit `schema`:
    its shape, its types and the range of its numbers (`limit`)."""
    budget = [_MAX_NODES] if budget is None else budget
    budget[0] -= 1
    if budget[0] < 0:
        raise ScenarioError(f"{path or 'scenario'}: more than {_MAX_NODES} values (YAML aliases?)")
    where = path or "scenario"
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)
    if dataclasses.is_dataclass(schema):
        if not isinstance(value, dict):
            hint = " (write {} for the defaults)" if value is None else ""
            raise ScenarioError(
                f"{where}: expected a mapping of {schema.__name__} fields, got"
                f" {_shown(value)}{hint}"
            )
        hints = typing.get_type_hints(schema)
        for key, item in value.items():
            if key not in hints:
                close = difflib.get_close_matches(str(key), list(hints), n=1)
                hint = f"did you mean '{close[0]}'? " if close else ""
                raise ScenarioError(
                    f"{_join(path, key)}: unknown field ({hint}known: {', '.join(hints)})"
                )
            _check_node(item, hints[key], _join(path, key), field_limit(schema, key), budget)
        return
    if origin is typing.Union:
        if value is None and type(None) in args:
            return
        errors = []
        for arg in args:
            if arg is type(None) or (arg in (int, float) and isinstance(value, bool)):
                continue
            accepted = (int, float) if arg is float else arg  # an integer is a number too
            if arg in (bool, int, float, str) and not isinstance(value, accepted):
                continue
            try:
                _check_node(value, arg, path, limit, budget)
                return
            except ScenarioError as e:
                errors.append(str(e))
        kinds = ", ".join(_type_name(a) for a in args if a is not type(None))
        raise ScenarioError(
            errors[0] if errors else f"{where}: expected one of {kinds}, got {_shown(value)}"
        )
    if origin in (list, typing.List):
        if not isinstance(value, list):
            raise ScenarioError(f"{where}: expected a list, got {_shown(value)}")
        for i, item in enumerate(value):
            _check_node(item, args[0], f"{path}[{i}]", limit, budget)
        return
    if origin in (dict, typing.Dict):
        if not isinstance(value, dict):
            raise ScenarioError(f"{where}: expected a mapping, got {_shown(value)}")
        for key, item in value.items():
            _check_node(item, args[1], _join(path, key), None, budget)
        return
    if schema in (float, int):
        integer = schema is int
        why = check_number(value, limit, integer=integer) if limit is not None else None
        if limit is None:
            if isinstance(value, bool) or not isinstance(value, int if integer else (int, float)):
                why = f"expected {'an integer' if integer else 'a number'}, got {_shown(value)}"
            elif isinstance(value, float) and not math.isfinite(value):
                why = f"{value} is not a finite number"
        if why is not None:
            raise ScenarioError(f"{where}: {why}")
        return
    if schema is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{where}: expected true or false, got {_shown(value)}")
        return
    if schema is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{where}: expected a string, got {_shown(value)}")
        return
    raise ScenarioError(f"{where}: unsupported schema type {_type_name(schema)}")


def _type_name(t) -> str:
    return getattr(t, "__name__", str(t))


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ScenarioError(message)


def _require_one_of(value: str, choices, path: str, what: str) -> None:
    if value in choices:
        return
    close = difflib.get_close_matches(value.lower(), list(choices), n=1, cutoff=0.5)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    raise ScenarioError(
        f"{path}: unknown {what} '{value}' (expected one of {', '.join(choices)}{hint})"
    )
