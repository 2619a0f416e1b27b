"""What the launch file computes, without launch: the robot description of a parameter file, the share paths.

``launch/snake_statics.launch.py`` imports this module (launch and launch_ros
are needed only to launch), so its logic is tested where launch is not installed.
"""

from __future__ import annotations

from pathlib import Path

from snake_statics_core.io.config import load_robot_params
from snake_statics_core.io.urdf import robot_urdf

__all__ = ["PACKAGE", "robot_description", "default_params_file", "frame_prefix"]

PACKAGE = "snake_statics_ros"


def robot_description(params_file: str | Path, name: str = "snake_statics") -> str:
    """The URDF of the robot in ``params_file``, for robot_state_publisher's ``robot_description``."""
    return robot_urdf(load_robot_params(params_file), name, comment=f"{Path(params_file).name} at launch")


def default_params_file(share: str | Path) -> Path:
    """The shipped 12-link robot's parameter file under the package's share directory."""
    return Path(share) / "config" / "experiment_12link.yaml"


def frame_prefix(namespace: str) -> str:
    """robot_state_publisher's ``frame_prefix`` for a robot in ``namespace``: ``left/`` for ``/left``, none at
    the root (two robots' TF frames stay apart)."""
    ns = namespace.strip("/")
    return f"{ns}/" if ns else ""
