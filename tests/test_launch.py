"""The launch file and the RViz configuration: parsed and checked where launch is not installed."""

from __future__ import annotations

import importlib.util
import py_compile
from pathlib import Path

import pytest
import yaml

from snake_statics_core.io.config import load_robot_params
from snake_statics_core.io.urdf import robot_urdf
from snake_statics_ros.launch_support import default_params_file, frame_prefix, robot_description

ROOT = Path(__file__).resolve().parent.parent
LAUNCH = ROOT / "launch" / "snake_statics.launch.py"
RVIZ = ROOT / "rviz" / "snake_statics.rviz"
CONFIG = ROOT / "msg_examples" / "config" / "experiment_12link.yaml"


def test_the_launch_file_compiles_and_its_helpers_make_the_urdf_of_the_parameter_file():
    py_compile.compile(str(LAUNCH), doraise=True)
    assert robot_description(CONFIG) == robot_urdf(load_robot_params(CONFIG), comment="experiment_12link.yaml at launch")
    assert default_params_file(ROOT / "msg_examples") == CONFIG
    assert frame_prefix("/left") == "left/" and frame_prefix("") == "" and frame_prefix("/") == ""


def test_the_launch_description_declares_its_arguments():
    if importlib.util.find_spec("launch_ros") is None:
        pytest.skip("launch_ros is not installed here (this machine's package index has no ros-jazzy-launch-ros): the launch "
                    "description is loaded where it is")
    from launch.actions import DeclareLaunchArgument
    spec = importlib.util.spec_from_file_location("snake_statics_launch", LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    names = {a.name for a in description.entities if isinstance(a, DeclareLaunchArgument)}
    assert names == {"namespace", "params_file", "use_sim_time", "rviz"}


def _topics(node) -> list[str]:
    out = []
    if isinstance(node, dict):
        for key, value in node.items():
            if key in ("Topic", "Description Topic") and isinstance(value, dict):
                out.append(value["Value"])
            else:
                out += _topics(value)
    elif isinstance(node, list):
        for item in node:
            out += _topics(item)
    return out


def test_the_rviz_configuration_parses_and_names_only_topics_the_node_publishes():
    pytest.importorskip("rclpy")
    from tests.ros_harness import Harness, overrides_from_file
    from snake_statics_ros.node import SnakeStaticsNode
    doc = yaml.safe_load(RVIZ.read_text())
    displays = doc["Visualization Manager"]["Displays"]
    assert doc["Visualization Manager"]["Global Options"]["Fixed Frame"] == "base_link"
    classes = {d["Class"] for d in displays}
    assert {"rviz_default_plugins/RobotModel", "rviz_default_plugins/TF", "rviz_default_plugins/PoseWithCovariance",
            "rviz_default_plugins/Path", "rviz_default_plugins/MarkerArray"} <= classes
    h = Harness(SnakeStaticsNode, overrides_from_file(CONFIG))
    try:
        published = {pub.topic_name.lstrip("/") for pub in h.node.publishers}
    finally:
        h.close()
    topics = _topics(displays)
    assert len(topics) >= 5
    # robot_description: robot_state_publisher's, which the launch file starts with the node's URDF
    assert set(topics) - {"robot_description"} <= published, set(topics) - published
