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
def test_colcon_build_and_run_the_installed_commands(tmp_path):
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
    assert (prefix / "lib" / "snake_statics_ros" / "snake_statics_managed_node").exists()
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
    # without symlinks the recordings and measured data are installed too: the installed replay and
    # demo run from the install space alone (the repository is not on the path)
    share = prefix / "share" / "snake_statics_ros"
    assert (share / "measured" / "paper_table3.csv").exists()
    assert (share / "recordings" / "sweep_ground" / "metadata.yaml").exists()
    assert (share / "urdf" / "experiment_12link.urdf").exists()            # robot descriptions, launch, RViz
    assert (share / "launch" / "snake_statics.launch.py").exists() and (share / "rviz" / "snake_statics.rviz").exists()
    env["AMENT_PREFIX_PATH"] = str(prefix)
    env["ROS_DOMAIN_ID"] = str(150 + os.getpid() % 50)
    cli = prefix / "lib" / "snake_statics_ros" / "snake-statics"
    run = subprocess.run([sys.executable, str(cli), "replay", str(share / "recordings" / "turning_base"),
                          "--config", str(share / "config" / "experiment_12link.yaml"), "--out",
                          str(tmp_path / "replayed")], cwd=tmp_path, env=env, capture_output=True, text=True,
                         check=False, timeout=120)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "replayed" / "metadata.yaml").exists()
    demo = subprocess.run([sys.executable, str(cli), "demo"], cwd=tmp_path, env=env, capture_output=True,
                          text=True, check=False, timeout=300)
    assert demo.returncode == 0, demo.stderr
    assert str(share / "recordings" / "sweep_ground") in demo.stdout
    assert (tmp_path / "out" / "demo_shapes.png").exists()
    # the installed node over DDS in a namespace, with the installed parameter file; the installed urdf command
    urdf = subprocess.run([sys.executable, str(cli), "urdf", "--config", str(share / "config" / "experiment_12link.yaml")],
                          cwd=tmp_path, env=env, capture_output=True, text=True, check=False, timeout=60)
    assert urdf.returncode == 0 and "<robot name=\"snake_statics\">" in urdf.stdout, urdf.stderr
    _installed_node_answers(prefix, share, env)


def _installed_node_answers(prefix: Path, share: Path, env: dict) -> None:
    pytest.importorskip("rclpy")
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState
    from tests.ros_harness import Harness, next_domain_id
    domain = next_domain_id()
    node = subprocess.Popen([sys.executable, str(prefix / "lib" / "snake_statics_ros" / "snake_statics_node"),
                             "--ros-args", "-r", "__ns:=/left", "--params-file",
                             str(share / "config" / "experiment_12link.yaml")],
                            env=dict(env, ROS_DOMAIN_ID=str(domain)), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    h = Harness(None, [], domain_id=domain)
    try:
        tips = h.record(PoseStamped, "/left/tip_pose")
        pub = h.publisher(JointState, "/left/cable_tensions")
        assert h.spin_until(lambda: pub.get_subscription_count() >= 1, timeout=30.0), "the installed node did not come up"
        msg = JointState()
        msg.effort = [0.98, 0.98, 0.98, 1.96]
        for i in range(100):
            if tips:
                break
            msg.header.stamp.sec, msg.header.stamp.nanosec = 5, 1000 + i
            pub.publish(msg)
            h.spin_for(0.1)
        assert tips and tips[-1].pose.position.y * 1000 == pytest.approx(-106.23, abs=0.006)   # Table 3, G-M Est.1
    finally:
        h.close()
        node.send_signal(2)
        try:
            node.wait(timeout=10)
        except subprocess.TimeoutExpired:
            node.kill()


@pytest.mark.skipif(not COLCON.exists(), reason="colcon is installed with the test extra")
def test_colcon_build_with_symlink_install_installs_executables_that_start(tmp_path):
    """`colcon build --symlink-install` (setup.py develop): setuptools' own wrappers called
    pkg_resources.require at start-up and stopped with DistributionNotFound ('ruamel.yaml', rosbags'); the
    executables are the project's wrappers in both build modes, and import the package from the source."""
    src = tmp_path / "ws" / "src" / "snake_statics"
    ignore = shutil.ignore_patterns(".venv", ".git", "build", "install", "log", "__pycache__", "*.egg-info", "*.so")
    shutil.copytree(ROOT, src, ignore=ignore)
    ws = tmp_path / "ws"
    res = subprocess.run([str(COLCON), "build", "--symlink-install", "--base-paths", "src"], cwd=ws,
                         capture_output=True, text=True, check=False, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    prefix = ws / "install" / "snake_statics_ros"
    lib = prefix / "lib" / "snake_statics_ros"
    env = dict(os.environ, ROS_DOMAIN_ID=str(150 + os.getpid() % 50))

    def in_workspace(*cmd: str) -> subprocess.CompletedProcess:     # as a user runs it: the setup sourced
        return subprocess.run(["bash", "-c", f'. "{ws}/install/local_setup.sh" && exec "$@"', "-", *cmd],
                              cwd=tmp_path, env=env, capture_output=True, text=True, check=False, timeout=120)

    for name in ("snake-statics", "snake_statics_node", "snake_statics_managed_node"):
        installed = (lib / name).read_text()
        assert installed.partition("\n")[2] == (ROOT / "bin" / name).read_text().partition("\n")[2], name
        assert "pkg_resources" not in installed and os.access(lib / name, os.X_OK)
    urdf = in_workspace(str(lib / "snake-statics"), "urdf", "--config",
                        str(prefix / "share" / "snake_statics_ros" / "config" / "experiment_12link.yaml"))
    assert urdf.returncode == 0 and "<robot name=\"snake_statics\">" in urdf.stdout, urdf.stderr
    node = in_workspace(str(lib / "snake_statics_node"), "--ros-args", "-p", "executor:=multi")
    assert node.returncode == 1 and node.stderr.startswith("error: executor must be one of"), node.stderr
    where = in_workspace(sys.executable, "-c", "import snake_statics_ros; print(snake_statics_ros.__file__)")
    assert Path(where.stdout.strip()).resolve().is_relative_to(src), where    # the source itself: edits count


#: The rosdep key of each Python distribution the code imports (its import name -> key).
ROSDEP_KEYS = {"numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
               "rosbags": "python3-rosbags-pip", "matplotlib": "python3-matplotlib", "tqdm": "python3-tqdm",
               "dask": "python3-dask", "distributed": "python3-distributed"}
#: setup.py's distribution names, by import name.
DISTRIBUTIONS = {"numpy": "numpy", "scipy": "scipy", "yaml": "PyYAML", "rosbags": "rosbags", "matplotlib": "matplotlib",
                 "tqdm": "tqdm", "dask": "dask", "distributed": "distributed"}


def _exec_depends() -> dict[str, dict[str, str]]:
    import xml.etree.ElementTree as ET
    root = ET.parse(ROOT / "package.xml").getroot()
    return {e.text.strip(): dict(e.attrib) for e in root.iter("exec_depend")}


def test_package_xml_declares_every_ros_package_and_python_distribution_the_code_imports():
    """lifecycle_msgs and rcl_interfaces were imported and not declared: every package imported by the node, the
    launch file, the executables and the core is an exec_depend (ROS packages by name, Python ones by key)."""
    import ast
    files = [*ROOT.glob("snake_statics_ros/*.py"), *ROOT.glob("launch/*.py"), *ROOT.glob("bin/*"),
             *ROOT.glob("snake_statics_core/**/*.py")]
    imported: set[str] = set()
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                imported |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                imported.add(node.module.split(".")[0])
    imported -= set(sys.stdlib_module_names) | {"snake_statics_core", "snake_statics_ros"}
    assert {"rclpy", "lifecycle_msgs", "rcl_interfaces", "std_srvs", "numpy"} <= imported
    declared = set(_exec_depends())
    missing = sorted(ROSDEP_KEYS.get(name, name) for name in imported if ROSDEP_KEYS.get(name, name) not in declared)
    assert missing == [], f"package.xml lacks exec_depend {missing}"


def test_package_xml_states_the_versions_setup_py_requires():
    """setup.py needs rosbags < 0.12 (0.12 changed the writer): the rosdep key carries the same bounds, and so
    does every other Python requirement."""
    import ast
    from packaging.requirements import Requirement
    call = next(n for n in ast.walk(ast.parse((ROOT / "setup.py").read_text())) if isinstance(n, ast.Call)
                and getattr(n.func, "id", "") == "setup")
    requires = ast.literal_eval(next(k.value for k in call.keywords if k.arg == "install_requires"))
    depends = _exec_depends()
    by_distribution = {dist.lower(): name for name, dist in DISTRIBUTIONS.items()}
    attributes = {">=": "version_gte", "<": "version_lt", ">": "version_gt", "<=": "version_lte", "==": "version_eq"}
    for text in requires:
        req = Requirement(text)
        key = ROSDEP_KEYS[by_distribution[req.name.lower()]]
        wanted = {attributes[s.operator]: s.version for s in req.specifier}
        assert depends[key] == wanted, (text, key, depends[key])
    assert depends["python3-rosbags-pip"] == {"version_gte": "0.11", "version_lt": "0.12"}


def test_the_set_up_says_in_one_line_that_a_c_compiler_is_missing(tmp_path):
    """Without a C compiler ``./run.sh`` stops before pip with one ``error:`` line naming what is missing."""
    for name in ("run.sh", "setup.py", "package.xml"):
        shutil.copy(ROOT / name, tmp_path / name)
    for name in ("bin", "snake_statics_core", "snake_statics_ros"):
        shutil.copytree(ROOT / name, tmp_path / name, ignore=shutil.ignore_patterns("*.so", "__pycache__"))
    env = dict(os.environ, CC="no-such-compiler")
    out = subprocess.run(["bash", str(tmp_path / "run.sh"), "setup"], cwd=tmp_path, env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 1
    errors = [line for line in out.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "no C compiler" in errors[0] and "no-such-compiler" in errors[0], out.stderr
    assert not list((tmp_path / ".venv").glob(".snake-statics-installed-*"))
