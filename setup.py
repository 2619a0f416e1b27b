"""ament_python package snake_statics_ros: the pure core and the rclpy node.

Builds with `colcon build` in a ROS 2 workspace and installs with pip into a
virtual environment (`pip install -e .[ros,plot,test]`; the ROS client
library then comes from the ros-jazzy-* wheels).
"""

from glob import glob
from pathlib import Path

from setuptools import Extension, find_packages, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.develop import develop as _develop

PACKAGE = "snake_statics_ros"


class BuildExt(build_ext):
    """build_ext whose failure for want of a C compiler or Python's headers says so in one line."""

    def run(self) -> None:
        try:
            super().run()
        except Exception as err:                        # distutils' CompileError, CCompilerError, PlatformError
            raise SystemExit(f"error: snake_statics_ros needs a C99 compiler (gcc or clang) and Python's headers "
                             f"(Debian/Ubuntu: python3-dev; rosdep key python3-dev) to build its compiled engine: "
                             f"{err}") from None


class develop(_develop):
    """``setup.py develop`` (what ``colcon build --symlink-install`` runs) installing the project's own wrappers.

    setuptools' develop replaces each of ``scripts`` by a wrapper that calls
    ``pkg_resources.require`` on the whole dependency tree at every start,
    which fails where a dependency's metadata is not where pkg_resources looks
    (``DistributionNotFound: 'ruamel.yaml'``, required by rosbags): the
    executables did not start. Here each is written as a plain install writes
    it, the file itself under the interpreter's ``#!`` line; it imports the
    package from the source tree, so edits there still take effect.
    """

    def install_script(self, dist, script_name, script_text, dev_path=None):
        from setuptools.command.easy_install import ScriptWriter
        body = script_text.partition("\n")[2]
        self.write_script(script_name, (ScriptWriter.get_header(script_text) + body).encode(), "b")


def _tree(folder: str) -> list[tuple[str, list[str]]]:
    """data_files entries installing msg_examples/<folder> under share/<package>/<folder>, directory by directory."""
    out = []
    for directory in sorted({p.parent for p in Path("msg_examples", folder).rglob("*") if p.is_file()}):
        rel = directory.relative_to("msg_examples")
        out.append((f"share/{PACKAGE}/{rel.as_posix()}", sorted(str(p) for p in directory.iterdir() if p.is_file())))
    return out


setup(
    name=PACKAGE,
    version="0.1.0",
    description="Static shape estimation of rolling-joint snake robots with gravity compensation",
    license="BSD-3-Clause",
    packages=find_packages(include=["snake_statics_core", "snake_statics_core.*",
                                    "snake_statics_ros", "snake_statics_ros.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("msg_examples/config/*.yaml"))),
        (f"share/{PACKAGE}/urdf", sorted(glob("msg_examples/urdf/*.urdf"))),
        (f"share/{PACKAGE}/launch", sorted(glob("launch/*.launch.py"))),
        (f"share/{PACKAGE}/rviz", sorted(glob("rviz/*.rviz"))),
        *_tree("recordings"), *_tree("measured"), *_tree("messages"),
    ],
    python_requires=">=3.10",
    # dask and distributed: the engine of a dataset replay and of diagnose --jobs (snake_statics_core/parallel/),
    # imported only when a command runs on several processes or on a cluster
    install_requires=["numpy>=1.24", "scipy>=1.10", "PyYAML>=6", "rosbags>=0.11,<0.12", "tqdm>=4.60",
                      "dask>=2024.1", "distributed>=2024.1"],
    extras_require={
        "ros": ["ros-jazzy-rclpy[fastrtps]", "ros-jazzy-common-interfaces"],
        "plot": ["matplotlib>=3.7"],
        "test": ["pytest>=8", "hypothesis>=6", "colcon-common-extensions>=0.3", "mcap>=1.1", "mcap-ros2-support>=0.5",
                 "yourdfpy>=0.0.56"],
    },
    # the compiled engine (snake_statics_core/native: the model, Newton's method, the sensitivity; C99 and the
    # Python C API only, no numpy headers: arrays are taken through the buffer protocol); the CSV writers' number
    # formatting (snake_statics_core/io/csvtext.c: the bytes of Python's '%.17g'; 128-bit integers where the
    # compiler has them); the reading of the tension input, sensor_msgs/JointState, from its CDR bytes
    # (snake_statics_core/io/cdrread.c)
    ext_modules=[Extension("snake_statics_core.native._engine",
                           [f"snake_statics_core/native/{name}.c" for name in ("module", "model", "linalg", "newton",
                                                                               "sensitivity")],
                           depends=["snake_statics_core/native/engine.h"],
                           extra_compile_args=["-O3", "-std=c99", "-fno-math-errno"], libraries=["m"]),
                 Extension("snake_statics_core.io.csvtext", ["snake_statics_core/io/csvtext.c"],
                           extra_compile_args=["-O2", "-std=c99"], libraries=["m"]),
                 Extension("snake_statics_core.io.cdrread", ["snake_statics_core/io/cdrread.c"],
                           extra_compile_args=["-O2", "-std=c99"])],
    cmdclass={"build_ext": BuildExt, "develop": develop},
    zip_safe=False,
    # the executables are the project's own wrappers (bin/), not generated console scripts: those import the
    # package before any of its code runs, and a Ctrl-C there was a traceback; setuptools points their
    # "#!python" at the environment's interpreter, and colcon installs them where ros2 run looks (setup.cfg)
    scripts=["bin/snake-statics", "bin/snake_statics_node", "bin/snake_statics_managed_node"],
)
