"""The repository builds with colcon in a workspace, and the installed node imports."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
COLCON = Path(sys.executable).parent / "colcon"


@pytest.mark.skipif(not COLCON.exists(), reason="colcon is installed with the test extra")
def test_colcon_build_and_import_the_installed_node(tmp_path):
    src = tmp_path / "ws" / "src" / "snake_statics"
    ignore = shutil.ignore_patterns(".venv", ".git", "build", "install", "log", "__pycache__", "*.egg-info")
    shutil.copytree(ROOT, src, ignore=ignore)
    ws = tmp_path / "ws"
    res = subprocess.run([str(COLCON), "build", "--base-paths", "src"], cwd=ws, capture_output=True,
                         text=True, check=False, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    prefix = ws / "install" / "snake_statics_ros"
    site = next(prefix.glob("lib/python3*/site-packages"))
    assert (prefix / "lib" / "snake_statics_ros" / "snake_statics_node").exists()   # where ros2 run looks
    assert (prefix / "share" / "snake_statics_ros" / "package.xml").exists()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / "snake_statics_ros").exists()
    assert (prefix / "share" / "snake_statics_ros" / "config" / "experiment_12link.yaml").exists()
    code = ("import snake_statics_ros.node as n, snake_statics_core as c; "
            "print(n.__file__); print(c.__file__)")
    env = dict(os.environ, PYTHONPATH=str(site))
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                         check=False)
    assert out.returncode == 0, out.stderr
    assert all(str(site) in line for line in out.stdout.splitlines())
