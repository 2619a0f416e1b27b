"""Messages <-> arrays for the estimator, as pure functions (no ROS import).

Inputs are taken field by field (what a sensor_msgs/JointState or Imu holds),
so the same code serves the live node (rclpy messages) and the offline
replay (rosbags messages). Every rejection raises
:class:`~snake_statics_core.errors.InputError` with the reason.
"""

from __future__ import annotations

from numbers import Integral
from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

from . import cdrread
from ..errors import CommandRejection, InputError, RejectedInput
from ..errors import Rejection as R
from ..model.geometry import normalize_quaternion
from ..model.limits import MAX_ORIENTATION_VARIANCE, MAX_POSITION, MAX_TENSION

__all__ = [
    "QUATERNION_TOLERANCE",
    "cable_names",
    "joint_names",
    "stamp_to_ns",
    "ns_to_stamp",
    "check_stamp",
    "TensionInput",
    "orientation_from_message",
    "measured_tip_from_message",
    "measured_joints_from_message",
    "tip_target_from_message",
    "orientation_from_imu",
]

FloatArray = npt.NDArray[np.float64]

#: |q| must be within this of 1 for an incoming orientation.
QUATERNION_TOLERANCE = 1e-3


def cable_names(n_cables: int) -> list[str]:
    """``cable_1`` .. ``cable_N``."""
    return [f"cable_{j + 1}" for j in range(n_cables)]


def joint_names(n_joints: int) -> list[str]:
    """``joint_1`` .. ``joint_{n-1}``."""
    return [f"joint_{k + 1}" for k in range(n_joints)]


def stamp_to_ns(sec: int, nanosec: int) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return int(sec) * 1_000_000_000 + int(nanosec)


def ns_to_stamp(ns: int) -> tuple[int, int]:
    """Integer nanoseconds -> (sec, nanosec)."""
    return int(ns) // 1_000_000_000, int(ns) % 1_000_000_000


def orientation_from_imu(x: float, y: float, z: float, w: float,
                         covariance: Sequence[float]) -> tuple[FloatArray, FloatArray | None]:
    """q_wb (x, y, z, w) and its 3 x 3 covariance [rad^2] (or None if unknown) from an Imu.

    sensor_msgs/Imu: a covariance whose first element is -1 means "no
    orientation": rejected. All zeros means unknown: None. Anything else must
    be 9 finite values of a symmetric positive semidefinite matrix. Raises
    :class:`RejectedInput`.
    """
    cov = np.asarray(covariance, dtype=float)
    if cov.size != 9:
        raise RejectedInput(R.ORIENTATION_COVARIANCE, f"base_orientation: orientation_covariance must have 9 "
                                                      f"values; got {cov.size}")
    if cov[0] == -1.0:
        raise RejectedInput(R.ORIENTATION_ABSENT, "base_orientation: the IMU reports no orientation "
                                                  "(orientation_covariance[0] = -1)")
    try:
        q = normalize_quaternion([x, y, z, w], name="base_orientation: orientation",
                                 tolerance=QUATERNION_TOLERANCE)
    except InputError as err:
        raise RejectedInput(R.ORIENTATION_QUATERNION, str(err)) from None
    if not np.all(np.isfinite(cov)) or np.any(np.abs(cov) > MAX_ORIENTATION_VARIANCE):
        raise RejectedInput(R.ORIENTATION_COVARIANCE, f"base_orientation: orientation_covariance must be finite and "
                                                      f"within +-{MAX_ORIENTATION_VARIANCE:g} rad^2 (a physical range); "
                                                      f"got {cov.tolist()}")
    if not np.any(cov):
        return q, None
    C = cov.reshape(3, 3)
    scale = float(np.max(np.abs(C)))
    if not np.allclose(C, C.T, rtol=0.0, atol=1e-9 * scale) or np.linalg.eigvalsh(0.5 * (C + C.T))[0] < -1e-9 * scale:
        raise RejectedInput(R.ORIENTATION_COVARIANCE, f"base_orientation: orientation_covariance must be symmetric "
                                                      f"positive semidefinite (or [0] = -1: no orientation); got "
                                                      f"{cov.tolist()}")
    return q, 0.5 * (C + C.T)


def measured_tip_from_message(msg: Any, frame: str = "base_link") -> tuple[int, FloatArray]:
    """(stamp [ns], tip position [m]) of a ``measured_tip_pose`` PoseStamped (rclpy or rosbags), which must be
    stamped in ``frame`` (the estimator's base frame: the model's base_link): a tip in another frame
    (a tracker's, the world) is rejected, never used as if it were in base_link."""
    stamp = check_stamp(msg.header.stamp.sec, msg.header.stamp.nanosec, R.MEASUREMENT_STAMP, "measured_tip_pose")
    if msg.header.frame_id != frame:
        raise RejectedInput(R.MEASUREMENT_FRAME, f"measured_tip_pose: header.frame_id must be {frame!r} (the base "
                                                 f"frame); got {msg.header.frame_id!r}")
    p = msg.pose.position
    tip = np.array([p.x, p.y, p.z], dtype=float)
    if not np.all(np.isfinite(tip)) or np.any(np.abs(tip) > MAX_POSITION):
        raise RejectedInput(R.MEASUREMENT_VALUES, f"measured_tip_pose: the position must be finite and within "
                                                  f"+-{MAX_POSITION:g} m; got "
                                                  f"{tip.tolist()}")
    return stamp, tip


def tip_target_from_message(msg: Any, frame: str = "base_link") -> tuple[int, FloatArray]:
    """(stamp [ns], target [m]) of a ``tip_target`` PointStamped (rclpy or rosbags), which must be stamped in
    ``frame`` (the outputs' frame, as a measured tip must): a target in another frame is rejected, never used as if
    it were in base_link."""
    stamp = check_stamp(msg.header.stamp.sec, msg.header.stamp.nanosec, CommandRejection.TARGET_STAMP, "tip_target")
    if msg.header.frame_id != frame:
        raise RejectedInput(CommandRejection.TARGET_FRAME, f"tip_target: header.frame_id must be {frame!r} (the base "
                                                           f"frame); got {msg.header.frame_id!r}")
    p = msg.point
    target = np.array([p.x, p.y, p.z], dtype=float)
    if not np.all(np.isfinite(target)) or np.any(np.abs(target) > MAX_POSITION):
        raise RejectedInput(CommandRejection.TARGET_VALUES, f"tip_target: the point must be finite and within "
                                                            f"+-{MAX_POSITION:g} m; got {target.tolist()}")
    return stamp, target


def measured_joints_from_message(msg: Any, n_joints: int) -> tuple[int, FloatArray]:
    """(stamp [ns], angles [rad], NaN = not measured) of a ``measured_joint_states`` JointState."""
    stamp = check_stamp(msg.header.stamp.sec, msg.header.stamp.nanosec, R.MEASUREMENT_STAMP, "measured_joint_states")
    names, values = list(msg.name), np.asarray(msg.position, dtype=float)
    if len(names) != values.size:
        raise RejectedInput(R.MEASUREMENT_VALUES, f"measured_joint_states: one name per position is required; "
                                                  f"got {len(names)} names for {values.size} positions")
    expected = joint_names(n_joints)
    row = np.full(n_joints, np.nan)
    for name, value in zip(names, values):
        if name not in expected:
            raise RejectedInput(R.MEASUREMENT_NAMES, f"measured_joint_states: unknown joint name; got {name!r}, "
                                                     f"expected joint_1..joint_{n_joints}")
        k = expected.index(name)
        if not np.isnan(row[k]):
            raise RejectedInput(R.MEASUREMENT_NAMES, f"measured_joint_states: a joint is named twice; got {name}")
        if not np.isfinite(value):
            raise RejectedInput(R.MEASUREMENT_VALUES, f"measured_joint_states: angles must be finite; got "
                                                      f"{name} = {value}")
        row[k] = value
    return stamp, row


def orientation_from_message(msg: Any) -> tuple[int, FloatArray, FloatArray | None]:
    """(stamp [ns], q_wb, covariance or None) of a ``base_orientation`` Imu (rclpy or rosbags)."""
    stamp = check_stamp(msg.header.stamp.sec, msg.header.stamp.nanosec, R.ORIENTATION_STAMP, "base_orientation")
    o = msg.orientation
    q, cov = orientation_from_imu(o.x, o.y, o.z, o.w, msg.orientation_covariance)
    return stamp, q, cov


def check_stamp(sec: int, nanosec: int, reason: R | CommandRejection = R.TENSIONS_STAMP,
                topic: str = "cable_tensions") -> int:
    """The stamp [ns] of a message's header (sec, nanosec): the one rule of every input (tensions, orientations,
    measurements). A stamp is a builtin_interfaces/Time the outputs can carry unchanged: sec a non-negative
    int32, nanosec in [0, 1e9) (never folded into the seconds), and after the epoch (outputs carry it, and 0
    is an unset stamp). Anything else is rejected under ``reason``."""
    if not ((type(sec) is int and type(nanosec) is int or _integer(sec) and _integer(nanosec))   # (ints: at once)
            and 0 <= sec <= _INT32_MAX and 0 <= nanosec < 1_000_000_000 and (sec or nanosec)):
        raise RejectedInput(reason, f"{topic}: header.stamp must be after the epoch with sec an int32 and nanosec in "
                                    f"[0, 1e9) (outputs carry it); got sec {sec!r}, nanosec {nanosec!r}")
    return int(sec) * 1_000_000_000 + int(nanosec)


def _integer(value: Any) -> bool:
    return type(value) is int or (isinstance(value, Integral) and not isinstance(value, bool))


#: the largest seconds of a builtin_interfaces/Time
_INT32_MAX = 2_147_483_647


class TensionInput:
    """Reads ``cable_tensions`` messages (sensor_msgs/JointState) into tensions in cable order, for the estimator.

    ``cables`` are the configured cable names (``cable_names``), in cable order. :meth:`read` takes a message's
    CDR bytes (the live node's raw subscription, a recording) or a message object (rclpy, rosbags, or any with
    ``header.stamp``, ``name`` and ``effort``); either way the content is checked by the one compiled check
    (``io/cdrread.c``, ``pick``): with names given, each cable must be named once among them and a driver's
    other joints are left alone (``position`` and ``velocity`` are not read: drivers fill them); without names
    the efforts are the cables' in order; every tension finite, >= 0 and at most ``MAX_TENSION``. The stamp
    follows :func:`check_stamp`. A message that fails raises :class:`RejectedInput` with its reason.
    """

    __slots__ = ("cables", "_wire")

    def __init__(self, cables: Sequence[str]) -> None:
        self.cables = tuple(cables)
        self._wire = tuple(name.encode() for name in self.cables)

    def read(self, msg: Any, out: FloatArray) -> int:
        """The message's stamp [ns], its tensions [N] written into ``out`` (n_cables,) float64."""
        try:
            if isinstance(msg, (bytes, bytearray, memoryview)):
                sec, nanosec = cdrread.tensions(msg, self._wire, MAX_TENSION, out)
            else:
                cdrread.tensions_of(msg.name, msg.effort, self._wire, MAX_TENSION, out)
                sec, nanosec = msg.header.stamp.sec, msg.header.stamp.nanosec
        except cdrread.Rejected as err:
            raise self._rejected(*err.args) from None
        return check_stamp(sec, nanosec)

    def _rejected(self, key: str, detail: Any) -> RejectedInput:
        """The rejection of a message the compiled check refused, with its message for people."""
        reason = R(key)
        if isinstance(detail, str):
            return RejectedInput(reason, detail if detail.startswith("cable_tensions") else f"cable_tensions: {detail}")
        if reason is R.TENSIONS_FIELDS:
            text = f"one name per effort is required; got {detail[0]} names for {detail[1]} efforts"
        elif reason is R.TENSIONS_NAMES:
            text = f"a name is given twice; got {detail}"
        elif reason is R.TENSIONS_NAME_MISSING:
            text = f"no effort named {detail[0]} (cable_names: {list(self.cables)}); got names {detail[1]}"
        elif reason is R.TENSIONS_COUNT:
            text = f"effort must hold {len(self.cables)} tensions (or name them); got {detail[0]}"
        elif reason is R.TENSIONS_NOT_FINITE:
            text = f"tensions must be finite; got {detail[0]}"
        elif reason is R.TENSIONS_NEGATIVE:
            text = f"tensions must be >= 0 N; got {detail[0]}"
        else:
            text = f"tensions must be at most {MAX_TENSION:g} N (a physical range); got {detail[0]}"
        return RejectedInput(reason, f"cable_tensions: {text}")
