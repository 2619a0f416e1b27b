"""Imports point one way: folders are layers, and the model and solvers need only numpy and scipy."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import snake_statics_core

CORE = Path(snake_statics_core.__file__).parent
#: The core's layers, lowest first: a module may import its own layer and the ones below it, never above.
#: ``native`` is the compiled engine's Python mirror (numpy only), below the model that wraps it.
#: ``io`` (formats) stands beside the analysis: it may read the model (to build robot parameters) and
#: nothing of the solvers, the analysis, the diagnosis or the applications.
#: ``parallel`` (the Dask engine and a dataset's tasks) stands above the applications it runs, below the command line.
LAYERS = {"errors": 0, "records": 0, "native": 0, "model": 1, "io": 2, "solvers": 2, "analysis": 3, "diagnosis": 4,
          "app": 5, "parallel": 6, "cli": 7}
#: What each layer may import besides its own and lower layers (io may not import the solvers' layer).
NOT_FROM = {"io": {"solvers"}, "solvers": {"io"}}
# the per-message pipeline and the offline replay: the standard library too, never ROS, bags or plots
PIPELINE_ALLOWED = {"bisect", "re", "time", "pathlib", "heapq", "types"}
NEVER = {"rclpy", "rosbags", "matplotlib", "sensor_msgs", "geometry_msgs", "std_msgs", "snake_statics_ros"}
ALLOWED = {"numpy", "scipy", "__future__", "math", "dataclasses", "numbers", "typing", "collections",
           "functools", "itertools", "enum", "copy"}


def _layer(rel: Path) -> str:
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text())


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def _runtime_nodes(tree: ast.Module):
    """Every node but those under ``if TYPE_CHECKING:`` (imports for type hints only)."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            skip.update(id(n) for child in node.body for n in ast.walk(child))
    return [n for n in ast.walk(tree) if id(n) not in skip]


def _core_imports(path: Path) -> set[tuple[str, str]]:
    """(layer, name) of every run-time import of the core's own modules, relative or absolute, with the names
    taken (imports for type hints only, under ``if TYPE_CHECKING:``, create no dependency)."""
    rel = path.relative_to(CORE)
    here = list(rel.parent.parts)
    out = set()
    for node in _runtime_nodes(_tree(path)):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[:len(here) - (node.level - 1)]
                target = base + (node.module.split(".") if node.module else [])
            elif node.module and node.module.split(".")[0] == "snake_statics_core":
                target = node.module.split(".")[1:]
            else:
                continue
            for alias in node.names:
                full = target + [alias.name]
                out.add((full[0], alias.name))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "snake_statics_core" and len(parts) > 1:
                    out.add((parts[1], parts[-1]))
    return out


def test_model_and_solver_modules_import_only_numpy_and_scipy():
    for path in CORE.rglob("*.py"):
        rel = path.relative_to(CORE)
        layer = _layer(rel)
        if layer in ("io", "cli", "__main__"):
            assert not _imports(path) & NEVER - {"rosbags", "matplotlib"}, f"{rel} imports ROS client code"
            continue
        if layer == "parallel":                       # dask and the standard library; recordings through io
            assert not _imports(path) & NEVER, f"{rel} imports {_imports(path) & NEVER}"
            continue
        allowed = ALLOWED | PIPELINE_ALLOWED if layer == "app" else ALLOWED
        assert _imports(path) <= allowed, f"{rel} imports {_imports(path) - allowed}"


def test_layers_import_only_downward_and_no_private_name_crosses_a_module():
    # (a package's __init__ may import its own private module: native/__init__.py wraps native/_engine)
    for path in CORE.rglob("*.py"):
        rel = path.relative_to(CORE)
        layer = _layer(rel)
        if layer not in LAYERS:                       # the package's own __init__ and __main__: the top
            continue
        for target, name in _core_imports(path):
            target_layer = target if target in LAYERS else None
            if target_layer is not None:
                assert LAYERS[target_layer] <= LAYERS[layer], f"{rel} ({layer}) imports {target} from above"
                assert target_layer not in NOT_FROM.get(layer, set()), f"{rel} ({layer}) imports {target}"
            own = rel.name == "__init__.py" and target == rel.parent.parts[0] and len(rel.parts) == 2
            assert own or not (name.startswith("_") and not name.startswith("__")), f"{rel} imports private {name}"


def test_core_imports_with_ros_and_bags_blocked():
    code = ("import sys\n"
            "for m in ('rclpy', 'rosbags', 'matplotlib', 'sensor_msgs', 'geometry_msgs'):\n"
            "    sys.modules[m] = None\n"
            "import snake_statics_core, snake_statics_core.io, snake_statics_core.cli\n"
            "from snake_statics_core import solve, make_load\n"
            "from snake_statics_core.model import paper_data\n"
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
