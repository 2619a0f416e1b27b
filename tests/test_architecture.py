"""Imports point one way: the core's model and solvers need only numpy and scipy."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import snake_statics_core

CORE = Path(snake_statics_core.__file__).parent
# the command line, its printout, figures and its process setting (glibc's thresholds)
EDGE = {"cli.py", "__main__.py", "reproduce.py", "report.py", "plots.py", "allocator.py"}
# the per-message pipeline and the offline replay: the standard library too, never ROS, bags or plots
PIPELINE = {"estimator.py", "replay.py"}
PIPELINE_ALLOWED = {"bisect", "re", "time", "pathlib", "heapq", "types"}
NEVER = {"rclpy", "rosbags", "matplotlib", "sensor_msgs", "geometry_msgs", "std_msgs", "snake_statics_ros"}
ALLOWED = {"numpy", "scipy", "__future__", "math", "dataclasses", "numbers", "typing", "collections",
           "functools", "itertools", "enum"}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_model_and_solver_modules_import_only_numpy_and_scipy():
    for path in CORE.rglob("*.py"):
        rel = path.relative_to(CORE)
        if rel.parts[0] == "io" or rel.name in EDGE:
            assert not _imports(path) & NEVER - {"rosbags", "matplotlib"}, f"{rel} imports ROS client code"
            continue
        allowed = ALLOWED | PIPELINE_ALLOWED if rel.name in PIPELINE else ALLOWED
        assert _imports(path) <= allowed, f"{rel} imports {_imports(path) - allowed}"


def test_core_imports_with_ros_and_bags_blocked():
    code = ("import sys\n"
            "for m in ('rclpy', 'rosbags', 'matplotlib', 'sensor_msgs', 'geometry_msgs'):\n"
            "    sys.modules[m] = None\n"
            "import snake_statics_core, snake_statics_core.io, snake_statics_core.cli\n"
            "from snake_statics_core import solve, make_load, paper_data\n"
            "p = paper_data.experiment_robot()\n"
            "assert solve(p, make_load(p, [1, 1, 1, 2])).converged\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr


def test_every_package_declares_its_exports():
    for init in CORE.rglob("__init__.py"):
        tree = ast.parse(init.read_text())
        assert ast.get_docstring(tree), f"{init} has no docstring"
        assert any(isinstance(n, ast.Assign) and any(getattr(t, "id", "") == "__all__" for t in n.targets)
                   for n in tree.body), f"{init} has no __all__"
