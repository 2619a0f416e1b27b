"""The calibrated parameter file a diagnosis writes: the nominal file with the named causes applied."""

from __future__ import annotations

from pathlib import Path

from ..diagnosis.selection import Diagnosis
from ..io.config import (NODE_WILDCARD, parameter_file_text, parameter_text_values, read_parameter_file,
                         robot_params_from_mapping)
from ..model.params import PAIRED_KEYS, RobotParams

__all__ = ["calibrated_parameter_file", "calibrated_params"]


def calibrated_parameter_file(config: str | Path, data: str | Path, diagnosis: Diagnosis, *, what: str) -> str:
    """The text of ``config`` (a robot parameter file) with ``diagnosis``' causes applied, for every command
    and the node; validated like any parameter file (``what`` names it in the error). Keyed ``/**``, so that
    it serves the node under any namespace and name, as the shipped files do."""
    _, values = read_parameter_file(config)
    changes = diagnosis.calibration()
    for pair in PAIRED_KEYS:                 # a common value changed replaces the file's list, and a list its value
        for key in pair:
            if key in changes:
                values = {k: v for k, v in values.items() if k in changes or k not in pair}
    calibrated = {**values, **changes}
    robot_params_from_mapping(calibrated, what)                      # validates like any file
    causes = ", ".join(diagnosis.causes) or "none"
    return parameter_file_text(NODE_WILDCARD, calibrated, (f"{config} calibrated by snake-statics diagnose of {data}\n"
                                                  f"causes: {causes}; changed: {', '.join(changes) or 'nothing'}"))


def calibrated_params(text: str, what: str) -> RobotParams:
    """The robot of a calibrated parameter file's text (:func:`calibrated_parameter_file`), read back as the
    file will be read: what its URDF is made from."""
    return robot_params_from_mapping(parameter_text_values(text), what)
