"""The URDF at its edges: names and comments that XML cannot hold, joint limits its readers use."""

from __future__ import annotations

import os
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from snake_statics_core.cli.parser import main

from .conftest import config

ROBOT = config("experiment_12link")


@pytest.mark.parametrize("name, words", [
    ("\x01", "--name must be an XML name"),
    ("", "--name must not be empty"),
    ("two words", "--name must be an XML name"),
    ("1st", "--name must be an XML name"),
    ("a<b", "--name must be an XML name"),
])
def test_a_robot_name_that_is_no_xml_name_is_one_error_line(name, words, tmp_path, capsys):
    out = tmp_path / "robot.urdf"
    code = main(["urdf", "--config", str(ROBOT), "--name", name, "--output", str(out)])
    captured = capsys.readouterr()
    assert code == 1 and captured.out == "", captured
    assert captured.err.startswith("error: ") and captured.err.count("\n") == 1 and words in captured.err
    assert not out.exists()


@pytest.mark.parametrize("name", ["snake_statics", "left.snake-2", "ünter", "ns:robot"])
def test_a_valid_name_gives_well_formed_xml_with_that_name(name, capsys):
    assert main(["urdf", "--config", str(ROBOT), "--name", name]) == 0
    assert ET.fromstring(capsys.readouterr().out).get("name") == name


def test_a_parameter_file_whose_name_xml_cannot_hold_still_gives_well_formed_xml(tmp_path, capsys):
    """The comment names the parameter file: control characters and undecodable bytes in its name are written
    as escapes, '--' broken up."""
    weird = Path(os.fsdecode(os.fsencode(str(tmp_path)) + b"/robot\x01--\xff.yaml"))
    shutil.copy(ROBOT, weird)
    assert main(["urdf", "--config", str(weird)]) == 0
    text = capsys.readouterr().out
    root = ET.fromstring(text)
    assert root.get("name") == "snake_statics"
    assert "<!-- robot\\x01- -\\xff.yaml by snake-statics urdf -->" in text


def _limits(text: str) -> dict[str, tuple[float, float]]:
    """Each revolute joint's (effort, velocity) limits."""
    return {j.get("name"): (float(j.find("limit").get("effort")), float(j.find("limit").get("velocity")))
            for j in ET.fromstring(text).iter("joint") if j.get("type") == "revolute"}


def test_every_joint_has_effort_and_velocity_limits_that_allow_motion(capsys):
    """MoveIt and ros2_control read them: 0 forbade any motion. Defaults: the most the cables can exert at the
    largest tension accepted, and the joint's range in a second (the mimic joints half of it)."""
    from snake_statics_core.io import load_robot_params
    from snake_statics_core.model.limits import MAX_TENSION
    params = load_robot_params(ROBOT)
    for path in sorted((ROBOT.parent.parent / "urdf").glob("*.urdf")):        # the shipped ones too
        assert all(e > 0 and v > 0 for e, v in _limits(path.read_text()).values()), path
    assert main(["urdf", "--config", str(ROBOT)]) == 0
    limits = _limits(capsys.readouterr().out)
    assert limits["joint_1"] == (pytest.approx(4 * MAX_TENSION * params.cable_radius), pytest.approx(3.141592653589793))
    assert limits["joint_1_roll"][1] == pytest.approx(3.141592653589793 / 2)


def test_the_parameter_file_sets_the_joint_limits_for_the_command_the_launch_file_and_the_node(tmp_path, capsys):
    from snake_statics_ros.launch_support import robot_description
    path = tmp_path / "robot.yaml"
    text = ROBOT.read_text()
    path.write_text(text.replace("  ros__parameters:\n", "  ros__parameters:\n    joint_effort_limit: 0.5\n"
                                                         "    joint_velocity_limit: 2.0\n", 1))
    assert main(["urdf", "--config", str(path)]) == 0
    out = capsys.readouterr().out
    assert out == robot_description(path).replace("at launch", "by snake-statics urdf")
    limits = _limits(out)
    assert limits["joint_3"] == (0.5, 2.0) and limits["joint_3_unroll"] == (0.5, 1.0)
    path.write_text(text.replace("  ros__parameters:\n", "  ros__parameters:\n    joint_velocity_limit: 0.0\n", 1))
    code = main(["urdf", "--config", str(path)])
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1 and "joint_velocity_limit must be a finite number > 0, got 0.0" in err
    rclpy = pytest.importorskip("rclpy")
    from snake_statics_core.errors import SnakeStaticsError
    from snake_statics_ros.node import SnakeStaticsNode
    from .ros_harness import Harness, overrides_from_file
    with pytest.raises(SnakeStaticsError, match="joint_velocity_limit must be a finite number > 0"):
        Harness(SnakeStaticsNode, overrides_from_file(path)).close()
    assert rclpy is not None
