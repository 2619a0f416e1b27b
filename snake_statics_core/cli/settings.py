"""What a command runs with: its parameter file's robot and the node's keys in it, under the command's flags.

One rule for every command that reads ``--config`` (docs/CONVENTIONS.md, "Command line"):

1. the file is checked as the node checks it: every key of the node of its kind and in its range
   (:func:`~snake_statics_core.io.config.check_node_values`), the estimator's settings as a whole
   (:class:`~snake_statics_core.app.estimator.EstimatorSettings`, the solver's options with them) and the
   output frame; a file the node refuses is refused by every command, in one line naming the key;
2. a key the command has a setting for is that setting, and the command's flag, where given, overrides it
   (:data:`FLAGS`);
3. the keys the command has no use for are named in one ``note:`` line on stderr, once.

Which keys a command uses is the command's ``uses`` (groups below); the settings are built here and
nowhere else.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, fields, replace
from typing import Iterable

import numpy as np

from ..app.settings import EstimatorSettings, check_frame_name, output_frame
from ..errors import InputError
from ..io.config import ParameterFile, load_parameter_file
from ..io.measured import MeasuredData
from ..io.parameters import default
from ..model.geometry import normalize_quaternion
from ..model.limits import NOISE_TENSION, check_range
from ..model.params import RobotParams
from ..solvers import SolverOptions
from .args import check_noise_options, floats

__all__ = ["CommandSettings", "command_settings", "oriented", "FLAGS", "SOLVER", "MODEL", "NOISE", "RECORDING",
           "URDF_LIMITS"]

#: The solver's options (every command that solves).
SOLVER = ("solver", "tolerance", "max_iterations")
#: The model the inputs are solved with: gravity, and the base orientation where an input gives none (the node's
#: before any base_orientation message; ``solve --tensions`` and ``stiffness`` without ``--orientation``; a CSV
#: without orientation columns).
MODEL = ("gravity_compensation", "base_orientation")
#: The measurement noise of a force estimate or a diagnosis (0 = not set).
NOISE = ("measured_tip_sigma", "measured_theta_sigma")
#: How a recording's messages are read and paired: the cables' names, the IMU's mounting, the orientation's age
#: and what a stale one gets, and the frame a measured tip must be in (frame_prefix + base_frame).
RECORDING = ("cable_names", "imu_rotation", "max_orientation_age", "orientation_timeout", "base_frame",
             "frame_prefix")
#: The URDF's joint limits.
URDF_LIMITS = ("joint_effort_limit", "joint_velocity_limit")

#: The flag of each setting a flag can set: its argparse dest and its name (the flag wins over the file).
FLAGS = {"solver": ("solver", "--solver"), "gravity_compensation": ("gravity", "--gravity/--no-gravity"),
         "base_orientation": ("orientation", "--orientation"), "measured_tip_sigma": ("tip_sigma", "--tip-sigma"),
         "measured_theta_sigma": ("theta_sigma", "--theta-sigma"),
         "tension_stddev": ("tension_stddev", "--tension-stddev"),
         "max_orientation_age": ("max_orientation_age", "--max-orientation-age"),
         "orientation_timeout": ("orientation_timeout", "--orientation-timeout"),
         "held_orientation_rate": ("held_orientation_rate", "--held-orientation-rate"),
         "max_measurement_age": ("max_measurement_age", "--max-measurement-age")}

_ESTIMATOR = {f.name for f in fields(EstimatorSettings)}


@dataclass(frozen=True)
class CommandSettings:
    """A command's robot and settings: the parameter file's, its flags over them.

    Attributes
    ----------
    robot : the file's robot.
    estimator : the estimator's settings (the file's run-time keys, the flags over them).
    frame : frame_prefix + base_frame (``--base-frame`` over the file's base_frame): the outputs' frame, and the
        frame a recording's measured tips must be in.
    file : the file as read (its node keys as given: the URDF's joint limits).
    base_orientation : (4,) q_wb where an input gives none, ``--orientation``'s or the file's; None where neither
        gives one (ground-mounted, as before any setting).
    """

    robot: RobotParams
    estimator: EstimatorSettings
    frame: str
    file: ParameterFile
    base_orientation: tuple[float, float, float, float] | None = None

    @property
    def options(self) -> SolverOptions:
        """The solver's options (solver, tolerance, max_iterations)."""
        return self.estimator.solver_options()

    @property
    def gravity(self) -> bool:
        """Whether the links' gravity is compensated."""
        return self.estimator.gravity_compensation

    @property
    def sigma_tip(self) -> float | None:
        """[m] the noise of a measured tip coordinate; None = not set."""
        return self.estimator.measured_tip_sigma or None

    @property
    def sigma_theta(self) -> float | None:
        """[rad] the noise of a measured joint angle; None = not set."""
        return self.estimator.measured_theta_sigma or None


def _flag_value(setting: str, value: object) -> object:
    if setting == "base_orientation":
        q = normalize_quaternion(floats(str(value), "--orientation", 4), name="--orientation")
        return tuple(float(v) for v in q)
    return value


def command_settings(args: argparse.Namespace, command: str, uses: Iterable[str]) -> CommandSettings:
    """The robot and settings of a command (see the module's rule): ``args.config`` read and checked as the node
    checks it, the flags of ``args`` (:data:`FLAGS`, where given) over it, and one ``note:`` line on stderr
    naming the keys of the file that ``command`` has no use for (those not in ``uses``).

    Raises
    ------
    DataFormatError, InputError
        A key of the file the node would refuse (naming the file and the key), or a bad flag (naming it).
    """
    if hasattr(args, "tip_sigma"):
        check_noise_options(args)                          # (their own ranges, named as flags)
    if getattr(args, "tension_stddev", None) is not None:
        check_range("--tension-stddev", args.tension_stddev, NOISE_TENSION, "N")
    file = load_parameter_file(args.config)
    values = file.node_values
    try:
        from_file = EstimatorSettings(**{k: v for k, v in values.items() if k in _ESTIMATOR})
        base_frame = values.get("base_frame", default("base_frame"))
        prefix = values.get("frame_prefix", default("frame_prefix"))
        output_frame(base_frame, prefix)
    except InputError as err:
        raise InputError(f"{file.source}: {err}") from err
    changes = {}
    for setting, (dest, flag) in FLAGS.items():
        value = getattr(args, dest, None)
        if value is None:
            continue
        value = _flag_value(setting, value)
        try:
            EstimatorSettings(**{setting: value})
        except InputError as err:
            raise InputError(f"{flag}: {err}") from err
        changes[setting] = value
    if getattr(args, "base_frame", None) is not None:
        base_frame = check_frame_name(args.base_frame, "--base-frame")
    try:
        frame = output_frame(base_frame, prefix)
    except InputError as err:
        raise InputError(f"--base-frame with {file.source}'s frame_prefix: {err}") from err
    used = set(uses)
    unused = [k for k in values if k not in used]
    if unused:
        print(f"note: {file.path}: not used by {command}, ignored: {', '.join(unused)}", file=sys.stderr)
    estimator = replace(from_file, **changes)
    given = "base_orientation" in values or "base_orientation" in changes
    return CommandSettings(file.robot, estimator, frame, file, estimator.base_orientation if given else None)


def oriented(data: MeasuredData, settings: CommandSettings) -> MeasuredData:
    """The rows of a measured-data CSV without orientation columns (ground-mounted by default) at the settings'
    base orientation, where the file or ``--orientation`` gives one; other data unchanged."""
    q = settings.base_orientation
    if q is None or "qx" in data.header:
        return data
    return replace(data, orientations=np.tile(np.asarray(q, dtype=float), (len(data), 1)))
