"""What the launch file computes, without launch: the robot description of a parameter file, the share paths,
the frame prefix of a namespace and the RViz configuration that follows it.

``launch/snake_statics.launch.py`` imports this module (launch and launch_ros
are needed only to launch), so its logic is tested where launch is not installed.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from snake_statics_core.errors import InputError
from snake_statics_core.io.config import read_parameter_file, robot_params_from_mapping
from snake_statics_core.io.urdf import joint_limits, robot_urdf

__all__ = ["PACKAGE", "ROOT_FRAME", "robot_description", "default_params_file", "frame_prefix",
           "launch_frame_prefix", "rviz_config", "parse_remappings", "state_publisher_remappings"]

PACKAGE = "snake_statics_ros"
#: The URDF's root link (io.urdf), which robot_state_publisher prefixes like every other frame.
ROOT_FRAME = "base_link"


def robot_description(params_file: str | Path, name: str = "snake_statics") -> str:
    """The URDF of the robot in ``params_file`` (its joint limits too), for robot_state_publisher's
    ``robot_description``."""
    node, values = read_parameter_file(params_file)
    params = robot_params_from_mapping(values, f"{params_file} ({node})")
    return robot_urdf(params, name, comment=f"{Path(params_file).name} at launch", limits=joint_limits(params, values))


def default_params_file(share: str | Path) -> Path:
    """The shipped 12-link robot's parameter file under the package's share directory."""
    return Path(share) / "config" / "experiment_12link.yaml"


def frame_prefix(namespace: str) -> str:
    """robot_state_publisher's ``frame_prefix`` for a robot in ``namespace``: ``left/`` for ``/left``, none at
    the root (two robots' TF frames stay apart)."""
    ns = namespace.strip("/")
    return f"{ns}/" if ns else ""


def launch_frame_prefix(argument: str, namespace: str) -> str:
    """The launch argument ``frame_prefix``: ``auto`` (the default) is the namespace's (:func:`frame_prefix`);
    anything else is taken as given, and must be empty or end with ``/`` (RViz's RobotModel joins its TF
    prefix and a link's name with a ``/``)."""
    if argument == "auto":
        return frame_prefix(namespace)
    if argument and not argument.endswith("/"):
        raise InputError(f"frame_prefix must be empty or end with '/' (RViz's RobotModel adds one), got "
                         f"{argument!r}")
    return argument


def rviz_config(text: str, prefix: str) -> str:
    """The RViz configuration ``text`` for a robot whose TF frames carry ``prefix``: the fixed frame is its
    prefixed root (``left/base_link``) and every RobotModel looks its links up under the prefix (its
    ``TF Prefix``, which RViz joins to a link's name with a ``/``)."""
    doc = yaml.safe_load(text)
    manager = doc["Visualization Manager"]
    manager["Global Options"]["Fixed Frame"] = prefix + ROOT_FRAME
    for display in manager["Displays"]:
        if display.get("Class") == "rviz_default_plugins/RobotModel":
            display["TF Prefix"] = prefix.rstrip("/")
    return yaml.safe_dump(doc, sort_keys=False)


def parse_remappings(text: str) -> list[tuple[str, str]]:
    """The launch argument ``remappings``: space-separated ``FROM:=TO`` topic remaps of the node (e.g.
    ``cable_tensions:=/joint_states joint_states:=snake_joint_states``), or InputError naming the bad one."""
    out = []
    for item in text.split():
        source, sep, target = item.partition(":=")
        if not sep or not source or not target or ":=" in target:
            raise InputError(f"remappings: each remap is FROM:=TO (space-separated), got {item!r}")
        out.append((source, target))
    return out


def state_publisher_remappings(remaps: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """robot_state_publisher's remaps for the node's ``remaps``: it reads the node's ``joint_states``, wherever
    that output is remapped to (it subscribes ``joint_states`` otherwise, where a driver's joint state
    broadcaster publishes)."""
    return [("joint_states", target) for source, target in remaps if source == "joint_states"]
