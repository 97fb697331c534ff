"""The scenario tree: every input of the planners, the MPC and the simulation.

A scenario file is a YAML mapping from scenario names to `Scenario` nodes. It is read
only through `load_scenario`, which checks the raw YAML against this tree first (so that
an unknown field, a wrong type or a number outside its field's range, `fields._LIMITS_TEXT`,
is reported with its path), then builds the dataclasses with
`pydrake.common.yaml.yaml_load_typed`, then checks physical consistency and the Drake
solvers' options (`planning/solver_options.py`). Every field carries its unit. A
scenario is not edited after loading: derived scenarios are made with
`dataclasses.replace` or with `--scenario_text` overrides at load time.

The package's modules: `tree` (the dataclasses), `fields` (the raw YAML's kinds and
ranges), `loader` (files, overrides, `load_scenario`) and `validate` (physical
consistency). Everything is imported from here.
"""

from drake_locomotion.scenario.fields import (
    _LIMITS,
    _LIMITS_TEXT,
    _check_node,
    check_field_value,
    field_limit,
)
from drake_locomotion.scenario.loader import (
    _merge,
    _parse_yaml,
    load_scenario,
    resolve_scenario_name,
    scenario_names,
)
from drake_locomotion.scenario.mpc_options import (
    Mpc,
    MpcPushEstimate,
    MpcSupportLine,
    MpcTakeoffPhase,
    MpcTiming,
)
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
    CostWeights,
    Gait,
    GaitSegment,
    Obstacle,
    ObstacleAvoidance,
    Planner,
    Push,
    Robot,
    Scenario,
    ScenarioError,
    Simulation,
    StepTiming,
    TakeoffRows,
    Task,
    Terrain,
    VectorField,
)
from drake_locomotion.scenario.validate import (
    MAX_PLAN_SAMPLES,
    SQP_HESSIAN_MODES,
    SQP_QP_SOLVERS,
    validate_scenario,
)

__all__ = [
    "_LIMITS",
    "_LIMITS_TEXT",
    "_check_node",
    "check_field_value",
    "field_limit",
    "_merge",
    "_parse_yaml",
    "load_scenario",
    "resolve_scenario_name",
    "scenario_names",
    "GAIT_KINDS",
    "MAX_OBSTACLES",
    "MAX_PUSHES",
    "OBSTACLE_KINDS",
    "CONTACT_APPROXIMATIONS",
    "PLANT_KINDS",
    "SOLVER_NAMES",
    "TERRAIN_KINDS",
    "CostWeights",
    "Gait",
    "GaitSegment",
    "Mpc",
    "MpcPushEstimate",
    "MpcSupportLine",
    "MpcTakeoffPhase",
    "MpcTiming",
    "Obstacle",
    "ObstacleAvoidance",
    "Planner",
    "Push",
    "Robot",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "Solver",
    "SqpOptions",
    "StepTiming",
    "TakeoffRows",
    "Task",
    "Terrain",
    "VectorField",
    "MAX_PLAN_SAMPLES",
    "SQP_HESSIAN_MODES",
    "SQP_QP_SOLVERS",
    "validate_scenario",
]
