"""Robot parameters from a ROS 2 parameter-file YAML (docs/CONVENTIONS.md).

The file maps node names (or the ``/**`` wildcard) to ``ros__parameters``; the
command line reads the first node's. Robot keys build a
:class:`~snake_statics_core.model.params.RobotParams`; the keys the node
declares are checked as its declaration checks them (kind and range,
:func:`check_node_values`) and left to each command to use or name as unused;
any other key is an error, so a misspelt parameter is never silently ignored.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import yaml

from ..errors import DataFormatError, ParameterError
from ..model.params import MAX_LINKS, RobotParams
from .parameters import (LIST_KINDS, LIST_PARAMETERS, NODE_PARAMETER_NAMES, PARAMETERS, REQUIRED,
                         ROBOT_PARAMETER_NAMES, empty_list_message)

__all__ = ["NODE_WILDCARD", "DEFAULT_NODE_NAME", "ROBOT_PARAMETER_NAMES", "NODE_PARAMETER_NAMES", "LIST_PARAMETERS", "MAX_LINKS", "load_robot_params",
           "robot_params_from_mapping", "read_parameter_file", "read_parameter_document", "parameter_text_values",
           "ParameterFile", "load_parameter_file", "check_node_values", "parameter_file_text", "ParameterFileLoader"]

#: The key of a parameter file's section for every node: the shipped files and --write-config use it, so one
#: file serves the node under any namespace (``-r __ns:=/left``) and name.
NODE_WILDCARD = "/**"
#: The node's name when not remapped; a section keyed by it alone also serves the node in any namespace.
DEFAULT_NODE_NAME = "snake_statics"


class ParameterFileLoader(yaml.SafeLoader):
    """PyYAML's safe loader, reading numbers as ROS 2's parameter parser does, refusing duplicate keys.

    PyYAML follows YAML 1.1, where ``12e-3`` and ``1e-3`` (no dot) are
    strings; ROS 2 reads them as doubles, as YAML 1.2 does, so a file would
    mean one thing to the node and another to the command line. Here a
    number with a dot or an exponent (``12e-3``, ``.5``, ``1.``), ``.inf``
    and ``.nan`` are floats; integers stay integers. A key given twice in one
    mapping is an error, not the last value silently.
    """

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark, f"found duplicate key {key!r}",
                    key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_FLOAT, _INT = "tag:yaml.org,2002:float", "tag:yaml.org,2002:int"
ParameterFileLoader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag not in (_FLOAT, _INT)]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
# YAML 1.2's core schema, as ROS 2 reads numbers: no underscores (1_0), no octal (012) or base-60 (1:30) integers
ParameterFileLoader.add_implicit_resolver(_INT, re.compile(r"^[-+]?[0-9]+$"), list("-+0123456789"))
ParameterFileLoader.add_implicit_resolver(
    _FLOAT, re.compile(r"""^(?:[-+]?(?:[0-9]+\.[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?
                        |[-+]?[0-9]+[eE][-+]?[0-9]+
                        |[-+]?\.(?:inf|Inf|INF)
                        |\.(?:nan|NaN|NAN))$""", re.X), list("-+0123456789."))


def read_parameter_file(path: str | Path) -> tuple[str, dict[str, Any]]:
    """The first node's name and ``ros__parameters`` from a parameter file (see :class:`ParameterFileLoader`)."""
    return _first_node(Path(path), read_parameter_document(path))


def read_parameter_document(path: str | Path) -> dict[Any, Any]:
    """The whole parameter file (every node's section), read and checked as :func:`read_parameter_file` reads
    it (its first node must have a ``ros__parameters`` mapping)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise DataFormatError(f"{path}: cannot read the parameter file: {err.strerror}") from err
    except UnicodeDecodeError as err:
        raise DataFormatError(f"{path}: not UTF-8 text (byte {err.start})") from err
    try:
        doc = yaml.load(text, Loader=ParameterFileLoader)     # noqa: S506 - a safe loader
    except yaml.YAMLError as err:
        raise DataFormatError(f"{path}: not valid YAML: {' '.join(str(err).split())}") from err
    except RecursionError:                             # a structure nested thousands deep: no parameter file
        raise DataFormatError(f"{path}: nested too deep to be a parameter file") from None
    if not isinstance(doc, dict) or not doc:
        raise DataFormatError(f"{path}: expected a mapping of node names to 'ros__parameters'")
    _first_node(path, doc)
    return doc


def _first_node(path: Path, doc: dict[Any, Any]) -> tuple[str, dict[str, Any]]:
    node, body = next(iter(doc.items()))
    if not isinstance(body, dict) or "ros__parameters" not in body:
        raise DataFormatError(f"{path}: node '{node}' has no 'ros__parameters' mapping")
    params = body["ros__parameters"]
    if not isinstance(params, dict):
        raise DataFormatError(f"{path}: '{node}.ros__parameters' must be a mapping")
    return str(node), params


def parameter_text_values(text: str) -> dict[str, Any]:
    """The first node's ``ros__parameters`` of a parameter file's text that :func:`parameter_file_text` wrote."""
    doc = yaml.load(text, Loader=ParameterFileLoader)     # noqa: S506 - a safe loader
    return dict(next(iter(doc.values()))["ros__parameters"])


#: What a robot list parameter lists, for the error that it was given one value.
_LISTS = {"cable_angles": "angles [rad], one per cable", "tip_force": "3 numbers [N], x, y, z in base_link",
          "tip_moment": "3 numbers [N m], x, y, z in base_link", "base_tilt": "3 numbers [rad], x, y, z in base_link",
          "frame_rotation": "3 numbers [rad], x, y, z in base_link",
          "frame_translation": "3 numbers [m], x, y, z in base_link",
          "tension_gain": "one number per cable", "tension_bias": "one number per cable [N]",
          "segment_links": "links per segment, base to tip", "segment_orientation_angle": "one angle [rad] per segment",
          "cable_radii": "one radius [m] per cable", "cable_segment": "one segment (1-based) per cable",
          "link_masses": "one mass [kg] per link of 2..n"}


def robot_params_from_mapping(values: Mapping[str, Any], source: str = "parameters") -> RobotParams:
    """Build :class:`RobotParams` from a parameter mapping; errors name ``source`` and the key."""
    unknown = sorted(set(values) - set(ROBOT_PARAMETER_NAMES) - set(NODE_PARAMETER_NAMES))
    if unknown:
        raise DataFormatError(
            f"{source}: unknown parameter(s) {', '.join(unknown)}; robot parameters are "
            f"{', '.join(ROBOT_PARAMETER_NAMES)}")
    missing = [k for k in REQUIRED if k not in values]
    if missing:
        raise DataFormatError(f"{source}: missing required parameter(s) {', '.join(missing)}")
    for key, value in values.items():          # the node cannot be given an empty list: one rule for both
        if key in PARAMETERS and PARAMETERS[key].kind in LIST_KINDS and isinstance(value, list) and not value:
            raise DataFormatError(f"{source}: {empty_list_message(key)}")
    kwargs = {k: values[k] for k in ROBOT_PARAMETER_NAMES if k in values}
    for key, value in kwargs.items():          # a list key given one value: named here, with what it lists
        if PARAMETERS[key].kind in LIST_KINDS and value is not None and not isinstance(value, (list, tuple)):
            raise DataFormatError(f"{source}: {key} must be a list ({_LISTS.get(key, PARAMETERS[key].description)}), "
                                  f"got {value!r}")
    try:
        return RobotParams(**kwargs)
    except ParameterError as err:
        raise DataFormatError(f"{source}: {err}") from err


def parameter_file_text(node: str, values: Mapping[str, Any], comment: str = "") -> str:
    """A ROS 2 parameter file (``node: ros__parameters: ...``) of ``values``, that this module reads back.

    Floats are written in full precision (repr), lists inline; ``comment`` lines lead the file.
    """
    def plain(v: Any) -> Any:
        if isinstance(v, (list, tuple)):
            return [plain(item) for item in v]
        return float(v) if isinstance(v, float) else v

    body = yaml.safe_dump({node: {"ros__parameters": {k: plain(v) for k, v in values.items()}}},
                          default_flow_style=None, sort_keys=False, width=120)
    head = "".join(f"# {line}\n" if line else "#\n" for line in comment.splitlines())
    return head + body


#: The type a value of each kind of parameter has in a file, as the node declares it: rclpy refuses a value of
#: another type (``1`` for a double, ``[0, 0, 0, 1]`` for a list of doubles, ``1.0`` for an integer).
_KINDS = {"double": (float, "a double (written with a dot or an exponent: 1.0, not 1)"),
          "integer": (int, "an integer"), "bool": (bool, "true or false"), "string": (str, "a string"),
          "doubles": (float, "a list of doubles (each written with a dot or an exponent: [0.0, 1.0], not [0, 1])"),
          "integers": (int, "a list of integers ([6, 6], not [6.0, 6.0])"), "strings": (str, "a list of strings")}


def _of_type(value: Any, kind: type) -> bool:
    return isinstance(value, kind) and (kind is bool or not isinstance(value, bool))


#: rclpy's own keys of a parameter file and their kinds (``qos_overrides``, a mapping of QoS settings, is the
#: node's to read).
_ROS_KINDS = {"use_sim_time": "bool"}


def check_node_values(values: Mapping[str, Any], source: str) -> dict[str, Any]:
    """Every key of ``values`` checked as the node's declaration checks it: of its kind (:data:`_KINDS`; the
    robot's keys too, and rclpy's ``use_sim_time``) and within its declared range; returned are the node's keys
    (run-time, node-only, URDF and rclpy's), lists as tuples. Errors name ``source`` and the key (an unknown key
    or an empty list is :func:`robot_params_from_mapping`'s error, for every key)."""
    out: dict[str, Any] = {}
    for name, value in values.items():
        spec = PARAMETERS.get(name)
        kind_name = spec.kind if spec is not None else _ROS_KINDS.get(name)
        if kind_name is not None:
            kind, what = _KINDS[kind_name]
            items = value if kind_name in LIST_KINDS and isinstance(value, list) else None
            if not (all(_of_type(v, kind) for v in items) if items is not None else
                    kind_name not in LIST_KINDS and _of_type(value, kind)):
                raise DataFormatError(f"{source}: {name} must be {what}, as the node declares it, got {value!r}")
            if spec is not None and spec.low is not None and not spec.low <= value <= spec.high:   # (rclpy's too)
                raise DataFormatError(f"{source}: {name} must be from {spec.low:g} to {spec.high:g}, got {value!r}")
            value = tuple(items) if items is not None else value
        if name in NODE_PARAMETER_NAMES:
            out[name] = value
    return out


@dataclass(frozen=True)
class ParameterFile:
    """A parameter file as every command reads it (docs/CONVENTIONS.md, "Command line"): its robot and the
    node's keys it gives, each of its kind and in its range (:func:`check_node_values`); what they mean for a
    command is the command's to settle."""

    path: str
    node: str
    robot: RobotParams
    node_values: Mapping[str, Any]

    @property
    def source(self) -> str:
        """The file and its node, as errors name them."""
        return f"{self.path} ({self.node})"


def load_parameter_file(path: str | Path) -> ParameterFile:
    """The robot and the node's keys of a parameter file, from one reading of it (see :class:`ParameterFile`)."""
    node, values = read_parameter_file(path)
    source = f"{path} ({node})"
    robot = robot_params_from_mapping(values, source)
    return ParameterFile(str(path), node, robot, check_node_values(values, source))


def load_robot_params(path: str | Path) -> RobotParams:
    """Robot parameters from the first node of a ROS 2 parameter file.

    Raises
    ------
    DataFormatError
        Unreadable file, bad YAML, missing/unknown key, or an invalid value;
        the message names the file and the key.
    """
    node, values = read_parameter_file(path)
    return robot_params_from_mapping(values, f"{path} ({node})")
