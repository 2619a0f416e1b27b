"""Formats at the edge of the core: what is read and written, and nothing that computes.

================  ==========================================================================================
``config``        ROS 2 parameter files (YAML): the robot and the file's settings
``parameters``    the node's parameter schema, the one list of every key (the docs' table is made from it)
``measured``      measured-data and tip-target CSVs in (chunked), checked
``writers``       the CSVs the commands write (estimates, forces, tensions), chunk by chunk
``bag``           rosbag2 recordings (sqlite3, mcap) through rosbags, without ROS
``cdr``           the output messages serialised (CDR) once per estimate
``conversions``   input messages to checked values: the stamp rule, tensions (the compiled reader
                  ``cdrread.c``), orientations, measurements, targets
``messages``      message builders of every topic (rosbags and rclpy types)
``urdf``          the robot as a URDF
``numbers``       ASCII numbers as options, cells and files give them
``outputs``       output files: checked before, written atomically, never over an input
``summary``       a dataset replay's summary CSV
================  ==========================================================================================

The CSV numbers are formatted by ``csvtext.c`` (compiled: the bytes of ``'%.17g'`` and ``repr``). The model,
the solvers and the analysis never read or write a file.
"""

from .config import NODE_PARAMETER_NAMES, ROBOT_PARAMETER_NAMES, load_robot_params, robot_params_from_mapping
from .measured import MeasuredData, read_measured_csv

__all__ = [
    "ROBOT_PARAMETER_NAMES",
    "NODE_PARAMETER_NAMES",
    "load_robot_params",
    "robot_params_from_mapping",
    "MeasuredData",
    "read_measured_csv",
]
