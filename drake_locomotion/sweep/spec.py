"""The sweep file: a base scenario and the axes along which its cases vary.

A sweep file is a YAML mapping from sweep names to `Sweep` nodes, read like a scenario
file: the raw YAML is checked against this tree (an unknown field or a wrong type is
reported with its path), then built with `pydrake.common.yaml.yaml_load_typed`, then
checked for consistency (every axis path names a scenario field, every value fits it).
Every error is one `SweepError` line naming the file, the sweep and the field.

An axis varies one field. Its `path` is either a field of the scenario tree, dotted with
list indices (`terrain.slope_angle_deg`, `task.target`, `obstacles[0].center`,
`solver.name`, `simulation.plant`, `gait.segments[0].steps`), or a field of the sweep's
`push` (`push.magnitude`, `push.direction_deg`, `push.step`, `push.phase`,
`push.duration`). In a `grid` sweep the cases are the product of every axis's values;
in a `random` sweep each of `samples` cases draws every axis (a distribution, or one of
its values) from a generator seeded by `seed`.
"""

import dataclasses
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed

from drake_locomotion.scenario import Scenario, ScenarioError, _check_node, _parse_yaml

SWEEP_MODES = ("grid", "random")
DISTRIBUTION_KINDS = ("uniform", "normal", "integers")
PUSH_PREFIX = "push."


class SweepError(Exception):
    """A bad sweep file or results file: the message names the file and the field."""


@dataclass
class BaseScenario:
    """The scenario every case starts from (what apps/simulate.py would be given)."""

    # Scenario file, relative to the working directory as on the command line.
    scenario_file: str = ""
    # Scenario in the file (empty: the only one, or the one named after the file).
    scenario_name: str = ""
    # YAML merged over the scenario before the axes are applied (like --scenario_text).
    scenario_text: str = "{}"


@dataclass
class SweepPush:
    """The one push of every case; it replaces the base scenario's pushes. Its fields
    are fixed here or varied by `push.*` axes."""

    # Horizontal push acceleration |a_push| [m/s²] (the paper's pushes: 0.3).
    magnitude: float = 0.3
    # Direction of the push in the world x-y plane, from the x axis toward y [deg].
    direction_deg: float = 0.0
    # Step (0-based, on the nominal step clock of systems/perturbation.py) in which the
    # push starts [-].
    step: int = 2
    # Fraction of that step's nominal duration after which the push starts [-], in [0, 1).
    phase: float = 0.0
    # How long the push acts [s].
    duration: float = 0.5


@dataclass
class Distribution:
    """A random distribution of an axis's value (random sweeps only)."""

    # uniform on [low, high), normal (mean, std), or integers on low..high inclusive.
    kind: str = "uniform"
    # Lower bound (uniform, integers).
    low: float = 0.0
    # Upper bound (uniform, integers).
    high: float = 1.0
    # Mean (normal).
    mean: float = 0.0
    # Standard deviation (normal), >= 0.
    std: float = 1.0


@dataclass
class Axis:
    """One varied field; give exactly one of values, choices, vectors, distribution."""

    # Field path: a scenario field (`terrain.slope_angle_deg`, `obstacles[0].center`)
    # or a field of the sweep's push (`push.magnitude`).
    path: str = ""
    # Column name in the results (default: the path).
    name: str = ""
    # Numbers, for a number field (integral ones for an integer field).
    values: typing.List[float] = field(default_factory=list)
    # Strings, for a string field (solver.name: sqp, ipopt; simulation.plant), or
    # true / false for a boolean field.
    choices: typing.List[str] = field(default_factory=list)
    # Vectors, for a list-of-numbers field (task.target: [[2.5, 0.0], [2.5, 0.3]]).
    vectors: list[list[float]] = field(default_factory=list)
    # A distribution, for a number field in a random sweep.
    distribution: typing.Optional[Distribution] = None


@dataclass
class Sweep:
    """A family of cases: the base scenario, the push, the axes and how to sample them."""

    base: BaseScenario = field(default_factory=BaseScenario)
    # The push of every case (none: the cases keep the base scenario's pushes).
    push: typing.Optional[SweepPush] = None
    # The varied fields, in the order their columns appear.
    axes: typing.List[Axis] = field(default_factory=list)
    # grid (the product of the axes' values) or random (`samples` draws).
    mode: str = "grid"
    # Number of cases of a random sweep [-] (a grid sweep takes 0).
    samples: int = 0
    # Seed of a random sweep's generator [-].
    seed: int = 0
    # Wall-clock limit of one case, planning included [s]; a case that takes longer is
    # recorded as timed out and the sweep goes on.
    case_timeout: float = 300.0


# ----------------------------------------------------------------------------------
# Field paths.

_TOKEN = re.compile(r"([A-Za-z_][A-Za-z_0-9]*)((?:\[[0-9]+\])*)")


def parse_path(path: str) -> list[str | int]:
    """`a.b[0].c` -> ["a", "b", 0, "c"]; raises ValueError when malformed."""
    parts: list[str | int] = []
    for token in path.split("."):
        m = _TOKEN.fullmatch(token)
        if m is None:
            raise ValueError(f"malformed field path '{path}'")
        parts.append(m.group(1))
        parts += [int(i) for i in re.findall(r"\[([0-9]+)\]", m.group(2))]
    return parts


def field_type(root, parts: list[str | int], path: str):
    """The type of the field `parts` names under the dataclass `root`; raises ValueError
    naming `path` when no such field exists."""
    schema = root
    for part in parts:
        if isinstance(part, int):
            if typing.get_origin(schema) not in (list, typing.List):
                raise ValueError(f"'{path}' indexes a field that is not a list")
            schema = typing.get_args(schema)[0]
            continue
        if typing.get_origin(schema) is typing.Union:
            schema = next(a for a in typing.get_args(schema) if a is not type(None))
        if not dataclasses.is_dataclass(schema):
            raise ValueError(f"'{path}': '{part}' is below a field that has no fields")
        hints = typing.get_type_hints(schema)
        if part not in hints:
            raise ValueError(f"'{path}': no field '{part}' (known: {', '.join(hints)})")
        schema = hints[part]
    return schema


def axis_field_type(path: str):
    """The type of the field an axis path names (a scenario field, or a `push.*`)."""
    parts = parse_path(path)
    if path.startswith(PUSH_PREFIX):
        return field_type(SweepPush, parts[1:], path)
    return field_type(Scenario, parts, path)


def is_number_list(schema) -> bool:
    return typing.get_origin(schema) in (list, typing.List) and typing.get_args(schema)[0] in (
        float,
        int,
    )


# ----------------------------------------------------------------------------------
# Loading.


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise SweepError(message)


def _validate_axis(sweep: Sweep, i: int, axis: Axis) -> None:
    p = f"axes[{i}]"
    _require(axis.path != "", f"{p}.path: needs a field path")
    try:
        schema = axis_field_type(axis.path)
    except ValueError as e:
        raise SweepError(f"{p}.path: {e}") from None
    given = [name for name in ("values", "choices", "vectors") if getattr(axis, name)] + (
        ["distribution"] if axis.distribution is not None else []
    )
    _require(
        len(given) == 1,
        f"{p}: give exactly one of values, choices, vectors, distribution (got"
        f" {', '.join(given) or 'none'})",
    )
    kind = given[0]
    if schema in (float, int):
        _require(
            kind in ("values", "distribution"),
            f"{p}.{kind}: '{axis.path}' is a number; give values or a distribution",
        )
        if schema is int and kind == "values":
            bad = [v for v in axis.values if v != int(v)]
            _require(not bad, f"{p}.values: '{axis.path}' is an integer, got {bad[0]}")
    elif schema is str:
        _require(kind == "choices", f"{p}.{kind}: '{axis.path}' is a string; give choices")
    elif schema is bool:
        _require(kind == "choices", f"{p}.{kind}: '{axis.path}' is true or false; give choices")
        bad = [c for c in axis.choices if c not in ("true", "false")]
        _require(not bad, f"{p}.choices: '{axis.path}' is true or false, got '{bad[0]}'")
    elif is_number_list(schema):
        _require(kind == "vectors", f"{p}.{kind}: '{axis.path}' is a list of numbers; give vectors")
    else:
        raise SweepError(
            f"{p}.path: '{axis.path}' is not a number, string, boolean or list of numbers"
        )
    if kind == "distribution":
        d = axis.distribution
        _require(
            sweep.mode == "random", f"{p}.distribution: a grid sweep takes values; use mode: random"
        )
        _require(
            d.kind in DISTRIBUTION_KINDS,
            f"{p}.distribution.kind: unknown distribution '{d.kind}' (expected one of"
            f" {', '.join(DISTRIBUTION_KINDS)})",
        )
        if d.kind in ("uniform", "integers"):
            _require(
                d.low <= d.high, f"{p}.distribution: needs low <= high, got [{d.low}, {d.high}]"
            )
        if d.kind == "normal":
            _require(d.std >= 0, f"{p}.distribution.std: must be >= 0, got {d.std}")
        if schema is int:
            _require(
                d.kind == "integers",
                f"{p}.distribution.kind: '{axis.path}' is an integer; use integers",
            )
    if axis.path.startswith(PUSH_PREFIX):
        _require(
            sweep.push is not None,
            f"{p}.path: '{axis.path}' varies the push, but the sweep has no push",
        )


def validate_sweep(sweep: Sweep) -> None:
    """Checks the sweep's consistency; raises SweepError naming the field."""
    _require(sweep.base.scenario_file != "", "base.scenario_file: needs the scenario file")
    _require(
        sweep.mode in SWEEP_MODES,
        f"mode: unknown mode '{sweep.mode}' (expected one of {', '.join(SWEEP_MODES)})",
    )
    if sweep.mode == "random":
        _require(
            sweep.samples >= 1, f"samples: a random sweep needs samples >= 1, got {sweep.samples}"
        )
    else:
        _require(
            sweep.samples == 0,
            f"samples: a grid sweep has the product of its axes' values; got samples"
            f" {sweep.samples}",
        )
    _require(sweep.case_timeout > 0, f"case_timeout: must be positive, got {sweep.case_timeout}")
    if sweep.push is not None:
        push = sweep.push
        _require(push.magnitude >= 0, f"push.magnitude: must be >= 0, got {push.magnitude}")
        _require(push.step >= 0, f"push.step: must be >= 0, got {push.step}")
        _require(0 <= push.phase < 1, f"push.phase: must lie in [0, 1), got {push.phase}")
        _require(push.duration > 0, f"push.duration: must be positive, got {push.duration}")
    names = set()
    for i, axis in enumerate(sweep.axes):
        _validate_axis(sweep, i, axis)
        name = axis.name or axis.path
        _require(name not in names, f"axes[{i}]: a second axis named '{name}'")
        names.add(name)


def sweep_names(sweep_file: str | Path) -> list[str]:
    return list(_read_sweep_file(Path(sweep_file)))


def _read_sweep_file(path: Path) -> dict:
    if not path.is_file():
        raise SweepError(f"{path}: no such sweep file")
    try:
        raw = _parse_yaml(path.read_text(), str(path))
    except ScenarioError as e:
        raise SweepError(str(e)) from None
    if not isinstance(raw, dict) or not raw:
        raise SweepError(f"{path}: expected a mapping from sweep names to sweeps")
    return raw


def load_sweep(sweep_file: str | Path, sweep_name: str | None = None) -> tuple[Sweep, str]:
    """Loads, checks and returns one sweep and its name: `sweep_name`, or the only one in
    the file, or the one named after the file. Raises SweepError (one line)."""
    path = Path(sweep_file)
    raw = _read_sweep_file(path)
    if sweep_name is None:
        if len(raw) == 1:
            sweep_name = next(iter(raw))
        elif path.stem in raw:
            sweep_name = path.stem
        else:
            raise SweepError(
                f"{path}: holds several sweeps ({', '.join(raw)}); pick one with --sweep_name"
            )
    if sweep_name not in raw:
        raise SweepError(f"{path}: no sweep named '{sweep_name}' (has: {', '.join(raw)})")
    where = f"{path}: {sweep_name}"
    node = raw[sweep_name] or {}
    try:
        _check_node(node, Sweep, "sweep")
    except ScenarioError as e:
        raise SweepError(f"{where}: {str(e).removeprefix('sweep.')}") from None
    try:
        sweep = yaml_load_typed(
            schema=Sweep, data=yaml.safe_dump(node), allow_schema_with_no_yaml=True
        )
    except Exception as e:  # noqa: BLE001 - any loader failure is a bad sweep
        message = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise SweepError(f"{where}: {message}") from None
    try:
        validate_sweep(sweep)
    except SweepError as e:
        raise SweepError(f"{where}: {e}") from None
    return sweep, sweep_name
