"""Reading scenario files: YAML parsing, named scenarios, `--scenario_text` overrides,
the derived robot fields, and `load_scenario`."""

import copy
import dataclasses
import re
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed

from drake_locomotion.robots.catalog import BUILTIN, ROBOT_MODELS
from drake_locomotion.scenario.fields import _check_node, _require_one_of, _shown
from drake_locomotion.scenario.tree import Scenario, ScenarioError
from drake_locomotion.scenario.validate import _with_normalized_options, validate_scenario


def _merge(base: dict, override: dict) -> dict:
    out = dict(base)
    for key, item in override.items():
        if isinstance(item, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], item)
        else:
            out[key] = item
    return out


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, reading YAML 1.2 floats too (1e-6 is a number, not the
    string that YAML 1.1 makes of it), and refusing a key given twice in one mapping
    (PyYAML keeps the last one silently)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:
                    continue  # unhashable: PyYAML reports it
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        None,
                        None,
                        f"key {_shown(key)} appears twice in one mapping",
                        key_node.start_mark,
                    )
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _drop_options_of_replaced_solvers(base: dict, override: dict) -> dict:
    """Options belong to their solver: where `override` names another solver than
    `base` without giving options, returns a copy of `base` without that solver's
    options (so `--solver ipopt` does not hand sqp options to IPOPT)."""
    out = copy.deepcopy(base) if isinstance(base, dict) else {}
    for path in (("solver",), ("mpc", "solver")):
        b, o = out, override
        for key in path:
            b = b.get(key) if isinstance(b, dict) else None
            o = o.get(key) if isinstance(o, dict) else None
        if isinstance(o, dict) and isinstance(b, dict) and "name" in o and "options" not in o:
            if b.get("name", "sqp") != o["name"]:
                b.pop("options", None)
    return out


def _parse_yaml(text: str, where: str):
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = f": line {mark.line + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise ScenarioError(f"{where}{line}: malformed YAML: {problem}") from None
    except RecursionError:
        raise ScenarioError(f"{where}: malformed YAML: nested too deeply") from None


def scenario_names(scenario_file: str | Path) -> list[str]:
    """The names of the scenarios in a file."""
    path = Path(scenario_file)
    raw = _read_file(path)
    return list(raw)


# Largest scenario file read [bytes].
_MAX_FILE_BYTES = 16 * 2**20


def _read_file(path: Path) -> dict:
    if path.is_dir():
        raise ScenarioError(f"{path}: is a directory, not a scenario file")
    if path.exists() and not path.is_file():
        raise ScenarioError(f"{path}: is not a regular file (a scenario file is YAML text)")
    if not path.is_file():
        raise ScenarioError(f"{path}: no such scenario file")
    try:
        data = path.read_bytes()
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read the scenario file: {e.strerror or e}") from None
    if len(data) > _MAX_FILE_BYTES:
        raise ScenarioError(
            f"{path}: {len(data)} bytes; a scenario file is YAML text of at most"
            f" {_MAX_FILE_BYTES} bytes"
        )
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ScenarioError(
            f"{path}: not a UTF-8 text file (byte 0x{data[e.start]:02x} at offset {e.start}); "
            "a scenario file is YAML text"
        ) from None
    raw = _parse_yaml(text, str(path))
    if not isinstance(raw, dict) or not raw:
        raise ScenarioError(
            f"{path}: expected a mapping from scenario names to scenarios, got {_shown(raw)}"
        )
    for name in raw:
        if not isinstance(name, str) or not name.strip():
            raise ScenarioError(
                f"{path}: scenario name {_shown(name)}: a scenario name must be a non-empty string"
            )
    return raw


def resolve_scenario_name(scenario_file: str | Path, scenario_name: str | None) -> str:
    """The scenario that `scenario_name` picks in the file: the only one, or the one
    named after the file's stem when no name is given."""
    path = Path(scenario_file)
    raw = _read_file(path)
    if scenario_name is None:
        if len(raw) == 1:
            return next(iter(raw))
        if path.stem in raw:
            return path.stem
        raise ScenarioError(
            f"{path}: holds several scenarios ({', '.join(raw)}); pick one with --scenario_name"
        )
    if scenario_name not in raw:
        raise ScenarioError(f"{path}: no scenario named '{scenario_name}' (has: {', '.join(raw)})")
    return scenario_name


def load_scenario(
    scenario_file: str | Path | None = None,
    scenario_name: str | None = None,
    scenario_text: str = "{}",
    solver_name: str | None = None,
) -> Scenario:
    """Loads, checks and returns one scenario.

    `scenario_file` holds named scenarios; `scenario_name` picks one (see
    `resolve_scenario_name`). `scenario_text` is YAML merged over the chosen scenario
    (e.g. "{task: {target: [3, 0]}}"); `solver_name` then overrides solver.name. Raises
    ScenarioError with a one-line message naming the file and the field.
    """
    where = "<defaults>"
    node: dict = {}
    if scenario_file is not None:
        path = Path(scenario_file)
        scenario_name = resolve_scenario_name(path, scenario_name)
        node = _read_file(path)[scenario_name]
        where = f"{path}: {scenario_name}"
        if not isinstance(node, dict):
            hint = " (write {} for the defaults)" if node is None else ""
            raise ScenarioError(
                f"{where}: expected a mapping of scenario sections (robot, gait, ...), got"
                f" {_shown(node)}{hint}"
            )
    override = _parse_yaml(scenario_text or "{}", "--scenario_text")
    override = {} if override is None else override
    if not isinstance(override, dict):
        raise ScenarioError(
            f"--scenario_text: expected a mapping of scenario sections, got {_shown(override)}"
        )
    if solver_name is not None:
        override = _merge(override, {"solver": {"name": solver_name}})
    node = _drop_options_of_replaced_solvers(node, override)
    for source, data in ((where, node), ("--scenario_text", override)):
        try:
            _check_node(data, Scenario, "")
        except ScenarioError as e:
            raise ScenarioError(f"{source}: {e}") from None
    merged = _with_derived_robot(_merge(node, override), where)
    try:
        scenario = yaml_load_typed(
            schema=Scenario, data=yaml.safe_dump(merged), allow_schema_with_no_yaml=True
        )
    except Exception as e:  # noqa: BLE001 - any loader failure is a bad scenario
        message = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise ScenarioError(f"{where}: {message}") from None
    try:
        validate_scenario(scenario)
        scenario = dataclasses.replace(
            scenario,
            solver=_with_normalized_options(scenario.solver, "solver"),
            mpc=dataclasses.replace(
                scenario.mpc, solver=_with_normalized_options(scenario.mpc.solver, "mpc.solver")
            ),
        )
    except ScenarioError as e:
        raise ScenarioError(f"{where}: {e}") from None
    return scenario


def _with_derived_robot(merged: dict, where: str) -> dict:
    """`merged` with the robot fields it leaves unset derived from a real `robot.model`
    (`robots.derive.derive_robot`); unchanged for the built-in model."""
    robot = merged.get("robot") or {}
    model = robot.get("model", BUILTIN)
    if model == BUILTIN or not isinstance(model, str):
        return merged
    try:
        _require_one_of(model, ROBOT_MODELS, "robot.model", "robot model")
    except ScenarioError as e:
        raise ScenarioError(f"{where}: {e}") from None
    # Imported here: the derivation parses the model and runs the IK (pydrake multibody),
    # needed only for a real robot.
    from drake_locomotion.robots.derive import derive_robot  # noqa: PLC0415
    from drake_locomotion.robots.description import (  # noqa: PLC0415
        INSTALL_HINT,
        RobotUnavailable,
        example_robot_data_share,
    )

    try:
        example_robot_data_share()
        derived = derive_robot(model)
    except RobotUnavailable:
        raise ScenarioError(
            f"{where}: robot.model: '{model}' needs the example-robot-data models: {INSTALL_HINT}"
        ) from None
    return {**merged, "robot": {**derived.fields, **robot}}
