"""ament_python package snake_statics_ros: the pure core and the rclpy node.

Builds with `colcon build` in a ROS 2 workspace and installs with pip into a
virtual environment (`pip install -e .[ros,plot,test]`; the ROS client
library then comes from the ros-jazzy-* wheels).
"""

from glob import glob
from pathlib import Path

from setuptools import Extension, find_packages, setup

PACKAGE = "snake_statics_ros"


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
    # the model's compiled loops (snake_statics_core/model/kernel.c: the chain, the joint residuals and their
    # Jacobian); C99 and the Python C API only, no numpy headers (arrays are taken through the buffer protocol);
    # and the CSV writers' number formatting (snake_statics_core/io/csvtext.c: the bytes of Python's '%.17g', per row;
    # 128-bit integers where the C compiler has them); and the reading of the tension input, sensor_msgs/JointState,
    # from its CDR bytes (snake_statics_core/io/cdrread.c)
    ext_modules=[Extension("snake_statics_core.model.kernel", ["snake_statics_core/model/kernel.c"],
                           extra_compile_args=["-O3", "-std=c99", "-fno-math-errno"], libraries=["m"]),
                 Extension("snake_statics_core.io.csvtext", ["snake_statics_core/io/csvtext.c"],
                           extra_compile_args=["-O2", "-std=c99"], libraries=["m"]),
                 Extension("snake_statics_core.io.cdrread", ["snake_statics_core/io/cdrread.c"],
                           extra_compile_args=["-O2", "-std=c99"])],
    zip_safe=False,
    # the executables are the project's own wrappers (bin/), not generated console scripts: those import the
    # package before any of its code runs, and a Ctrl-C there was a traceback; setuptools points their
    # "#!python" at the environment's interpreter, and colcon installs them where ros2 run looks (setup.cfg)
    scripts=["bin/snake-statics", "bin/snake_statics_node", "bin/snake_statics_managed_node"],
)
