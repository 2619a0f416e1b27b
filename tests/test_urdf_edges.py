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
