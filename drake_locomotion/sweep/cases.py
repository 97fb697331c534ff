"""A sweep's cases: each a full scenario, the base scenario file and name plus one
`--scenario_text` override, so that any case can be rerun alone with apps/simulate.py.

`expand_cases` draws the axes' values (the grid's product, or `samples` seeded draws),
writes them into a copy of the base override, turns the sweep's push into a
`simulation.pushes` entry with its time window on the nominal step clock, and loads
every case's scenario once to check it (a bad value stops the sweep before it starts).
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import math
import shlex
from dataclasses import dataclass

import numpy as np
import yaml

from drake_locomotion.gait import build_schedule
from drake_locomotion.scenario import (
    Scenario,
    ScenarioError,
    _parse_yaml,
    load_scenario,
    resolve_scenario_name,
)
from drake_locomotion.sweep.spec import (
    PUSH_PREFIX,
    Axis,
    Sweep,
    SweepError,
    SweepPush,
    axis_field_type,
    parse_path,
)
from drake_locomotion.systems.perturbation import nominal_step_start

# Push accelerations and times are rounded to this many decimals in the case text, so
# that cos(90°) is written 0.0 and a command reads cleanly [-].
TEXT_DECIMALS = 9
# The parameter columns a sweep with a push always has, in this order.
PUSH_COLUMNS = tuple(PUSH_PREFIX + f.name for f in dataclasses.fields(SweepPush))


@dataclass
class Case:
    """One run of a sweep: a full scenario and the parameters that made it."""

    # Position in the sweep's expansion order [-], and its id ("c0007").
    index: int
    case_id: str
    # Scenario file and name, and the YAML merged over them (apps/simulate.py's
    # --scenario_file, --scenario_name, --scenario_text).
    scenario_file: str
    scenario_name: str
    scenario_text: str
    # Column name -> value of every varied field (and of the push's fields).
    parameters: dict
    # simulation.plant of the case's scenario.
    plant: str

    @property
    def key(self) -> str:
        """A digest of the scenario the case runs: a results row belongs to this case
        when its key matches (resuming a changed sweep reruns the changed cases)."""
        text = "\n".join((self.scenario_file, self.scenario_name, self.scenario_text))
        return hashlib.sha1(text.encode()).hexdigest()[:16]

    def rerun_command(self) -> str:
        """The command that runs this case alone."""
        return (
            f"python apps/simulate.py --scenario_file {shlex.quote(self.scenario_file)}"
            f" --scenario_name {shlex.quote(self.scenario_name)}"
            f" --scenario_text {shlex.quote(self.scenario_text)}"
        )

    def load(self) -> Scenario:
        """The case's scenario (raises ScenarioError)."""
        return load_scenario(self.scenario_file, self.scenario_name, self.scenario_text)


def dump_text(override: dict) -> str:
    """A YAML mapping on one line, in flow style."""
    return yaml.safe_dump(override, default_flow_style=True, width=1 << 30, sort_keys=False).strip()


def axis_column(axis: Axis) -> str:
    return axis.name or axis.path


def parameter_columns(sweep: Sweep) -> list[str]:
    """The parameter columns of the sweep's results, in order."""
    columns = list(PUSH_COLUMNS) if sweep.push is not None else []
    return columns + [axis_column(a) for a in sweep.axes if axis_column(a) not in columns]


def _grid_values(axis: Axis) -> list:
    schema = axis_field_type(axis.path)
    if axis.values:
        return [int(v) if schema is int else float(v) for v in axis.values]
    if axis.choices:
        return [c == "true" for c in axis.choices] if schema is bool else list(axis.choices)
    return [[float(x) for x in v] for v in axis.vectors]


def _draw(axis: Axis, rng: np.random.Generator):
    d = axis.distribution
    if d is None:
        values = _grid_values(axis)
        return values[int(rng.integers(len(values)))]
    if d.kind == "uniform":
        return float(rng.uniform(d.low, d.high))
    if d.kind == "normal":
        return float(rng.normal(d.mean, d.std))
    return int(rng.integers(int(math.ceil(d.low)), int(math.floor(d.high)) + 1))


def draw_parameters(sweep: Sweep) -> list[dict]:
    """Per case, axis column -> value: the grid's product in the axes' order (the last
    axis varying fastest), or `samples` draws from `default_rng(seed)`, axis by axis."""
    if sweep.mode == "grid":
        grids = [_grid_values(a) for a in sweep.axes]
        return [
            {axis_column(a): v for a, v in zip(sweep.axes, combo)}
            for combo in itertools.product(*grids)
        ]
    rng = np.random.default_rng(sweep.seed)
    return [{axis_column(a): _draw(a, rng) for a in sweep.axes} for _ in range(sweep.samples)]


def set_field(override: dict, parts: list, value, full: dict, path: str) -> None:
    """Sets the field `parts` in the override mapping to `value`. A list on the way that
    the override does not hold yet is copied whole from `full` (the base scenario as a
    mapping), since an override replaces a list."""
    node, ref = override, full
    for i, part in enumerate(parts[:-1]):
        nxt = parts[i + 1]
        if isinstance(part, int):
            if part >= len(node):
                raise SweepError(
                    f"'{path}': index {part} is out of range (the base scenario has {len(node)})"
                )
            node = node[part]
            ref = ref[part] if isinstance(ref, list) and part < len(ref) else {}
            continue
        if part not in node or node[part] is None:
            node[part] = copy.deepcopy(ref.get(part)) if isinstance(nxt, int) else {}
            if node[part] is None:
                node[part] = []
        node = node[part]
        ref = ref.get(part, {}) if isinstance(ref, dict) else {}
    last = parts[-1]
    if isinstance(last, int):
        if last >= len(node):
            raise SweepError(
                f"'{path}': index {last} is out of range (the base scenario has {len(node)})"
            )
    node[last] = value


def push_entry(push: SweepPush, scenario: Scenario) -> dict:
    """The sweep's push as a `simulation.pushes` entry: its acceleration and its time
    window [t0, t0 + duration], t0 = s_step + phase · (nominal step duration), s_i the
    nominal start of step i (systems/perturbation.py) from the scenario's gait."""
    schedule = build_schedule(scenario.gait, scenario.planner.sample_interval)
    starts = np.array([s.stance_begin * schedule.dt for s in schedule.steps])
    last = scenario.gait.segments[-1]
    step_duration = last.stance_duration + last.aerial_duration
    start = nominal_step_start(push.step, starts, step_duration)
    span = nominal_step_start(push.step + 1, starts, step_duration) - start
    t0 = round(start + push.phase * span, TEXT_DECIMALS)
    t1 = round(t0 + push.duration, TEXT_DECIMALS)
    angle = math.radians(push.direction_deg)
    a = [
        round(push.magnitude * math.cos(angle), TEXT_DECIMALS) + 0.0,
        round(push.magnitude * math.sin(angle), TEXT_DECIMALS) + 0.0,
        0.0,
    ]
    return {"time_window": [t0, t1], "acceleration": a}


def expand_cases(sweep: Sweep, where: str = "sweep") -> list[Case]:
    """Every case of the sweep, checked (see the module docstring). Raises SweepError
    naming `where` and the case."""
    base = sweep.base
    try:
        name = resolve_scenario_name(base.scenario_file, base.scenario_name or None)
        base_scenario = load_scenario(base.scenario_file, name, base.scenario_text)
        base_override = _parse_yaml(base.scenario_text or "{}", "base.scenario_text") or {}
    except ScenarioError as e:
        raise SweepError(f"{where}: base: {e}") from None
    full = dataclasses.asdict(base_scenario)
    cases = []
    for index, params in enumerate(draw_parameters(sweep)):
        case_id = f"c{index:04d}"
        override = copy.deepcopy(base_override)
        push = sweep.push
        for axis in sweep.axes:
            value = params[axis_column(axis)]
            if axis.path.startswith(PUSH_PREFIX):
                push = dataclasses.replace(push, **{axis.path[len(PUSH_PREFIX) :]: value})
            else:
                try:
                    set_field(override, parse_path(axis.path), value, full, axis.path)
                except SweepError as e:
                    raise SweepError(f"{where}: case {case_id}: {e}") from None
        try:
            if push is not None:
                # The push's window is on the case's own step clock.
                scenario = (
                    load_scenario(base.scenario_file, name, dump_text(override))
                    if override != base_override
                    else base_scenario
                )
                override.setdefault("simulation", {})["pushes"] = [push_entry(push, scenario)]
                params = {
                    **{c: getattr(push, c[len(PUSH_PREFIX) :]) for c in PUSH_COLUMNS},
                    **params,
                }
            text = dump_text(override)
            scenario = load_scenario(base.scenario_file, name, text)
        except (ScenarioError, ValueError) as e:
            raise SweepError(f"{where}: case {case_id} ({params}): {e}") from None
        cases.append(
            Case(index, case_id, base.scenario_file, name, text, params, scenario.simulation.plant)
        )
    return cases
