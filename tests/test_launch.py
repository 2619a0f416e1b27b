"""The launch file and the RViz configuration: parsed and checked where launch is not installed."""

from __future__ import annotations

import importlib.util
import py_compile
from pathlib import Path

import pytest
import yaml

from snake_statics_core.io.config import load_robot_params
from snake_statics_core.io.urdf import robot_urdf
from snake_statics_core.errors import InputError
from snake_statics_ros.launch_support import (default_params_file, frame_prefix, launch_frame_prefix, parse_remappings,
                                              robot_description, rviz_config, state_publisher_remappings)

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
    assert names == {"namespace", "params_file", "extra_params_file", "frame_prefix", "remappings", "managed",
                     "autostart", "use_sim_time", "rviz"}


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


def test_the_frame_prefix_is_the_namespaces_unless_given_and_rviz_follows_it():
    """Two robots in /left and /right: robot_state_publisher prefixes their TF frames, the node's outputs carry
    the same prefix (one launch argument for both), and RViz's fixed frame and RobotModel follow it."""
    assert launch_frame_prefix("auto", "/left") == "left/" and launch_frame_prefix("auto", "") == ""
    assert launch_frame_prefix("", "/left") == "" and launch_frame_prefix("arm_a/", "/left") == "arm_a/"
    with pytest.raises(InputError, match="frame_prefix must be empty or end with '/'"):
        launch_frame_prefix("left_", "/left")
    shipped = RVIZ.read_text()
    for prefix, fixed, tf_prefix in (("left/", "left/base_link", "left"), ("", "base_link", "")):
        doc = yaml.safe_load(rviz_config(shipped, prefix))
        assert doc["Visualization Manager"]["Global Options"]["Fixed Frame"] == fixed
        models = [d for d in doc["Visualization Manager"]["Displays"] if d["Class"].endswith("/RobotModel")]
        assert models and all(d["TF Prefix"] == tf_prefix for d in models)
        assert _topics(doc["Visualization Manager"]["Displays"]) == _topics(yaml.safe_load(shipped)
                                                                           ["Visualization Manager"]["Displays"])


def test_the_remappings_argument_and_robot_state_publisher_following_joint_states():
    remaps = parse_remappings(" cable_tensions:=/joint_states  joint_states:=estimated_joint_states ")
    assert remaps == [("cable_tensions", "/joint_states"), ("joint_states", "estimated_joint_states")]
    assert state_publisher_remappings(remaps) == [("joint_states", "estimated_joint_states")]
    assert parse_remappings("") == [] and state_publisher_remappings([("cable_tensions", "x")]) == []
    for bad in ("cable_tensions", "cable_tensions:=", ":=x", "a:=b:=c"):
        with pytest.raises(InputError, match="remappings: each remap is FROM:=TO"):
            parse_remappings(bad)
