"""Messages <-> arrays for the estimator, as pure functions (no ROS import).

Inputs are taken field by field (what a sensor_msgs/JointState or Imu holds),
so the same code serves the live node (rclpy messages) and the offline
replay (rosbags messages). Every rejection raises
:class:`~snake_statics_core.errors.InputError` with the reason.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

from ..errors import InputError, RejectedInput
from ..errors import Rejection as R
from ..model.geometry import normalize_quaternion
from ..model.limits import MAX_POSITION, MAX_TENSION

__all__ = [
    "QUATERNION_TOLERANCE",
    "cable_names",
    "joint_names",
    "stamp_to_ns",
    "ns_to_stamp",
    "check_stamp",
    "tensions_from_message",
    "orientation_from_message",
    "measured_tip_from_message",
    "measured_joints_from_message",
    "tensions_from_joint_state",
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


def tensions_from_joint_state(names: Sequence[str], effort: Sequence[float], cables: Sequence[str]) -> FloatArray:
    """Cable tensions [N] in cable order from a JointState's ``name`` and ``effort``.

    ``effort`` holds the tensions. With ``name`` given, each of ``cables`` (the
    configured names, in cable order) must be there once, and other names are
    left alone: a driver (ros2_control's joint_state_broadcaster) publishes its
    other joints in the same message. Without names the efforts are the
    cables' in order. ``position`` and ``velocity`` are not read (drivers fill
    them). Raises :class:`RejectedInput`.
    """
    t = np.asarray(effort, dtype=float)
    n_cables = len(cables)
    if len(names):
        if len(names) != t.size:
            raise RejectedInput(R.TENSIONS_FIELDS, f"cable_tensions: one name per effort is required; got "
                                                   f"{len(names)} names for {t.size} efforts")
        names = list(names)
        if names != cables and names != list(cables):       # (a list of the cables is equal at once)
            if len(set(names)) != len(names):
                raise RejectedInput(R.TENSIONS_NAMES, f"cable_tensions: a name is given twice; got {names}")
            missing = [c for c in cables if c not in names]
            if missing:
                raise RejectedInput(R.TENSIONS_NAME_MISSING, f"cable_tensions: no effort named {missing} "
                                                             f"(cable_names: {list(cables)}); got names {names}")
            t = t[[names.index(c) for c in cables]]
    elif t.shape != (n_cables,):
        raise RejectedInput(R.TENSIONS_COUNT, f"cable_tensions: effort must hold {n_cables} tensions (or name them); "
                                              f"got {t.size}")
    values = t.tolist()                               # a few values: Python's builtins beat numpy's reductions
    total = sum(values)
    if values and min(values) >= 0.0 and max(values) <= MAX_TENSION and total == total:   # (a NaN makes the sum NaN)
        return t
    if not np.all(np.isfinite(t)):
        raise RejectedInput(R.TENSIONS_NOT_FINITE, f"cable_tensions: tensions must be finite; got {t.tolist()}")
    if np.any(t < 0.0):
        raise RejectedInput(R.TENSIONS_NEGATIVE, f"cable_tensions: tensions must be >= 0 N; got {t.tolist()}")
    raise RejectedInput(R.TENSIONS_NOT_FINITE, f"cable_tensions: tensions must be finite and at most "
                                               f"{MAX_TENSION:g} N; got {t.tolist()}")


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
    if not np.all(np.isfinite(cov)):
        raise RejectedInput(R.ORIENTATION_COVARIANCE, "base_orientation: orientation_covariance must be finite")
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
    stamp = stamp_to_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
    if stamp <= 0:
        raise RejectedInput(R.MEASUREMENT_STAMP, "measured_tip_pose: header.stamp must be > 0")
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


def measured_joints_from_message(msg: Any, n_joints: int) -> tuple[int, FloatArray]:
    """(stamp [ns], angles [rad], NaN = not measured) of a ``measured_joint_states`` JointState."""
    stamp = stamp_to_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
    if stamp <= 0:
        raise RejectedInput(R.MEASUREMENT_STAMP, "measured_joint_states: header.stamp must be > 0")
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


def tensions_from_message(msg: Any, cables: Sequence[str]) -> tuple[int, FloatArray]:
    """(stamp [ns], tensions [N]) of a ``cable_tensions`` JointState (rclpy or rosbags); ``cables`` are the
    configured cable names in cable order (see :func:`tensions_from_joint_state`)."""
    stamp = check_stamp(msg.header.stamp.sec, msg.header.stamp.nanosec)
    return stamp, tensions_from_joint_state(msg.name, msg.effort, cables)


def orientation_from_message(msg: Any) -> tuple[int, FloatArray, FloatArray | None]:
    """(stamp [ns], q_wb, covariance or None) of a ``base_orientation`` Imu (rclpy or rosbags)."""
    stamp = stamp_to_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
    if stamp <= 0:
        raise RejectedInput(R.ORIENTATION_STAMP, f"base_orientation: header.stamp must be > 0; got {stamp} ns")
    o = msg.orientation
    q, cov = orientation_from_imu(o.x, o.y, o.z, o.w, msg.orientation_covariance)
    return stamp, q, cov


def check_stamp(sec: int, nanosec: int) -> int:
    """Stamp in ns; a stamp <= 0 is rejected (outputs carry the input's stamp)."""
    ns = stamp_to_ns(sec, nanosec)
    if ns <= 0:
        raise RejectedInput(R.TENSIONS_STAMP, f"cable_tensions: header.stamp must be > 0 (outputs carry it); "
                                              f"got {ns} ns")
    return ns
