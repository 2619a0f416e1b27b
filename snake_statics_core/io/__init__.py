"""File formats at the edge of the core: parameter YAML and measured-data CSV.

These modules read and write files; the model and solver modules never do.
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
