"""Errors raised by snake-statics.

Every error the project raises on purpose derives from :class:`SnakeStaticsError`,
so a caller (the command line, the node) can catch the project's own errors and
let programming errors through.
"""

import enum

__all__ = [
    "Rejection",
    "CommandRejection",
    "RejectedInput",
    "SnakeStaticsError",
    "ParameterError",
    "InputError",
    "NoEquilibriumError",
    "DataFormatError",
    "OutputError",
    "ClusterError",
]


class SnakeStaticsError(Exception):
    """Base class of every error snake-statics raises on purpose."""


class ParameterError(SnakeStaticsError, ValueError):
    """A robot parameter is missing, of the wrong type or physically impossible."""


class InputError(SnakeStaticsError, ValueError):
    """A solver input (tensions, orientation, initial guess) is invalid."""


class NoEquilibriumError(SnakeStaticsError):
    """No static equilibrium with every joint angle in (-pi/2, pi/2) was found."""


class IncompleteResult(NoEquilibriumError):
    """Some rows had no result, and the outputs say so row by row: they are complete and kept (exit status 1)."""


class FailedRecordings(IncompleteResult):
    """Some recordings of a dataset replay failed, each reported with its error; the others' outputs and the
    summary are complete and kept (exit status 1)."""


class DataFormatError(SnakeStaticsError, ValueError):
    """A data file (parameter YAML, measured-data CSV) is malformed.

    The message names the file and, where it applies, the line and the column.
    """


class OutputError(SnakeStaticsError):
    """An output cannot be written: it is an input, exists without ``--force``, or the OS refused it."""


class ClusterError(SnakeStaticsError):
    """The Dask cluster a command runs on cannot start, cannot be reached, or has no worker."""


class Rejection(enum.Enum):
    """Why an input message was not used: a fixed key (the value) for counters and diagnostics.

    The node, the replay and the demo count rejections by these members; the
    message of a :class:`RejectedInput` is for people and may hold numbers.
    """

    TENSIONS_CDR = "tensions_cdr"                        #: the bytes received are not a sensor_msgs/JointState
    TENSIONS_FIELDS = "tensions_fields"                  #: names and efforts of different lengths
    TENSIONS_COUNT = "tensions_count"                    #: no names, and not one effort per cable
    TENSIONS_NAMES = "tensions_names"                    #: a name given twice
    TENSIONS_NAME_MISSING = "tensions_name_missing"      #: a configured cable name (cable_names) is not in the message
    TENSIONS_NOT_FINITE = "tensions_not_finite"
    TENSIONS_NEGATIVE = "tensions_negative"
    TENSIONS_OUT_OF_RANGE = "tensions_out_of_range"      #: a finite tension above the physical range (MAX_TENSION)
    TENSIONS_STAMP = "tensions_stamp"                    #: header.stamp not after the epoch, or not a valid Time
    DUPLICATE_STAMP = "duplicate_stamp"                  #: the same stamp as the previous tension message
    ORIENTATION_STAMP = "orientation_stamp"              #: header.stamp not after the epoch, or not a valid Time
    ORIENTATION_QUATERNION = "orientation_quaternion"    #: not finite, or not a unit quaternion
    ORIENTATION_ABSENT = "orientation_absent"            #: orientation_covariance[0] = -1: the IMU has none
    ORIENTATION_COVARIANCE = "orientation_covariance"    #: not 9 finite values of a symmetric PSD matrix
    ORIENTATION_STALE = "orientation_stale"              #: the latest orientation before the tensions is too old
    ORIENTATION_MISSING = "orientation_missing"          #: orientations were seen, none at or before the stamp
    NO_EQUILIBRIUM = "no_equilibrium"                    #: the tensions have no equilibrium in (-pi/2, pi/2)
    SOLVER_FAILED = "solver_failed"                      #: the solver did not settle where an equilibrium may exist
    MEASUREMENT_STAMP = "measurement_stamp"              #: a measured_* header.stamp not after the epoch, or invalid
    MEASUREMENT_VALUES = "measurement_values"            #: not finite, or names and positions mismatched
    MEASUREMENT_NAMES = "measurement_names"              #: unknown or repeated joint names
    MEASUREMENT_FRAME = "measurement_frame_id"           #: measured_tip_pose not in the outputs' frame (base_frame)
    WRENCH_NO_TENSIONS = "wrench_no_tensions"            #: no solved tensions at or before the measurement
    WRENCH_NO_NOISE = "wrench_no_noise"                  #: the measurement's noise is not set
    WRENCH_TOO_FEW = "wrench_too_few_values"             #: fewer than 3 measured values
    WRENCH_NO_FIT = "wrench_no_fit"                      #: the force estimate did not converge
    WRENCH_JOINT_FRICTION = "wrench_joint_friction"      #: the force estimate does not model joint friction


class CommandRejection(enum.Enum):
    """Why a ``tip_target`` message got no ``tension_command``: a fixed key, as :class:`Rejection` is for the
    estimator's inputs (the node's diagnostics count them under these keys)."""

    TARGET_STAMP = "target_stamp"                        #: header.stamp not after the epoch, or not a valid Time
    TARGET_VALUES = "target_values"                      #: not finite, or beyond the physical range
    TARGET_FRAME = "target_frame_id"                     #: not in the outputs' frame (base_frame)
    TARGET_UNDEFINED = "target_undefined"                #: the inverse is not defined (joint friction; no floor)
    TARGET_NO_STIFFNESS = "target_no_stiffness"          #: no tensions in range are as stiff as asked


class RejectedInput(InputError):
    """An input message that cannot be used; ``reason`` is its :class:`Rejection` (a ``tip_target``'s: its
    :class:`CommandRejection`)."""

    def __init__(self, reason: Rejection | CommandRejection, message: str) -> None:
        super().__init__(message)
        self.reason = reason
