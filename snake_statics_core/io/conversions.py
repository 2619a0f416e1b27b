"""Messages <-> arrays for the estimator, as pure functions (no ROS import).

Inputs are taken field by field (what a sensor_msgs/JointState or Imu holds),
so the same code serves the live node (rclpy messages) and the offline
replay (rosbags messages). Every rejection raises
:class:`~snake_statics_core.errors.InputError` with the reason.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..geometry import matrix_to_quaternion, normalize_quaternion
from ..kinematics import ChainFrames, chain_frames
from ..params import RobotParams

__all__ = [
    "QUATERNION_TOLERANCE",
    "cable_names",
    "joint_names",
    "stamp_to_ns",
    "ns_to_stamp",
    "check_stamp",
    "select_orientation",
    "tensions_from_message",
    "orientation_from_message",
    "rejection_reason",
    "measured_tip_from_message",
    "measured_joints_from_message",
    "tensions_from_joint_state",
    "orientation_from_imu",
    "Estimate",
    "make_estimate",
    "make_estimates",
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


def tensions_from_joint_state(names: Sequence[str], effort: Sequence[float], position: Sequence[float],
                              velocity: Sequence[float], n_cables: int) -> FloatArray:
    """Cable tensions [N] in cable order from a JointState's fields.

    ``effort`` holds the tensions; with ``name`` given they are ordered by the
    names ``cable_1..cable_N``, otherwise by index. ``position`` and
    ``velocity`` must be empty.
    """
    t = np.asarray(effort, dtype=float)
    if len(position) or len(velocity):
        raise InputError("cable_tensions: position and velocity must be empty (tensions go in effort)")
    if t.shape != (n_cables,):
        raise InputError(f"cable_tensions: effort must hold {n_cables} tensions, got {t.size}")
    if len(names):
        expected = cable_names(n_cables)
        if len(names) != n_cables:
            raise InputError(f"cable_tensions: {len(names)} names for {t.size} efforts")
        unknown = [n for n in names if n not in expected]
        if unknown:
            raise InputError(f"cable_tensions: unknown cable name(s) {unknown}; expected {expected}")
        if len(set(names)) != len(names):
            raise InputError(f"cable_tensions: duplicate cable names {list(names)}")
        t = t[[list(names).index(n) for n in expected]]
    if not np.all(np.isfinite(t)):
        raise InputError(f"cable_tensions: tensions must be finite, got {t.tolist()}")
    if np.any(t < 0.0):
        raise InputError(f"cable_tensions: tensions must be >= 0 N, got {t.tolist()}")
    return t


def orientation_from_imu(x: float, y: float, z: float, w: float,
                         covariance: Sequence[float]) -> tuple[FloatArray, FloatArray | None]:
    """q_wb (x, y, z, w) and its 3 x 3 covariance [rad^2] (or None if unknown) from an Imu.

    A covariance whose first element is -1 means "no orientation" (sensor_msgs/Imu):
    rejected. All zeros means unknown: None.
    """
    cov = np.asarray(covariance, dtype=float)
    if cov.size != 9:
        raise InputError(f"base_orientation: orientation_covariance must have 9 values, got {cov.size}")
    if cov[0] == -1.0:
        raise InputError("base_orientation: the IMU reports no orientation (orientation_covariance[0] = -1)")
    q = normalize_quaternion([x, y, z, w], name="base_orientation: orientation",
                             tolerance=QUATERNION_TOLERANCE)
    if not np.all(np.isfinite(cov)):
        raise InputError("base_orientation: orientation_covariance must be finite")
    return q, (None if not np.any(cov) else cov.reshape(3, 3))


def select_orientation(orientation_stamps: Sequence[int], stamp_ns: int, max_age: float) -> int | None:
    """Index of the orientation to pair with a tension stamp, or None for the default.

    The latest orientation stamped at or before ``stamp_ns`` (``orientation_stamps``
    sorted, in ns); None when there is none. Raises InputError when it is more
    than ``max_age`` [s] older than the tensions (``max_age`` 0 = no limit).
    The live node and the offline replay both pair through this function.
    """
    i = bisect.bisect_right(orientation_stamps, stamp_ns)
    if i == 0:
        return None
    age = (stamp_ns - orientation_stamps[i - 1]) * 1e-9
    if max_age > 0.0 and age > max_age:
        raise InputError(f"base_orientation is stale: {age:.3f} s older than the tensions "
                         f"(max_orientation_age {max_age:g} s)")
    return i - 1


def measured_tip_from_message(msg: Any) -> tuple[int, FloatArray]:
    """(stamp [ns], tip position [m]) of a ``measured_tip_pose`` PoseStamped (rclpy or rosbags)."""
    stamp = stamp_to_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
    if stamp <= 0:
        raise InputError("measured_tip_pose: header.stamp must be > 0")
    p = msg.pose.position
    tip = np.array([p.x, p.y, p.z], dtype=float)
    if not np.all(np.isfinite(tip)):
        raise InputError(f"measured_tip_pose: the position must be finite; got {tip.tolist()}")
    return stamp, tip


def measured_joints_from_message(msg: Any, n_joints: int) -> tuple[int, FloatArray]:
    """(stamp [ns], angles [rad], NaN = not measured) of a ``measured_joint_states`` JointState."""
    stamp = stamp_to_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
    if stamp <= 0:
        raise InputError("measured_joint_states: header.stamp must be > 0")
    names, values = list(msg.name), np.asarray(msg.position, dtype=float)
    if len(names) != values.size:
        raise InputError(f"measured_joint_states: one name per position is required; got {len(names)} names for "
                         f"{values.size} positions")
    expected = joint_names(n_joints)
    row = np.full(n_joints, np.nan)
    for name, value in zip(names, values):
        if name not in expected:
            raise InputError(f"measured_joint_states: unknown joint name; got {name!r}, expected joint_1..joint_{n_joints}")
        k = expected.index(name)
        if not np.isnan(row[k]):
            raise InputError(f"measured_joint_states: a joint is named twice; got {name}")
        if not np.isfinite(value):
            raise InputError(f"measured_joint_states: angles must be finite; got {name} = {value}")
        row[k] = value
    return stamp, row


def tensions_from_message(msg: Any, n_cables: int) -> tuple[int, FloatArray]:
    """(stamp [ns], tensions [N]) of a ``cable_tensions`` JointState (rclpy or rosbags)."""
    stamp = check_stamp(msg.header.stamp.sec, msg.header.stamp.nanosec)
    return stamp, tensions_from_joint_state(msg.name, msg.effort, msg.position, msg.velocity, n_cables)


def orientation_from_message(msg: Any) -> tuple[int, FloatArray, FloatArray | None]:
    """(stamp [ns], q_wb, covariance or None) of a ``base_orientation`` Imu (rclpy or rosbags)."""
    stamp = stamp_to_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
    if stamp <= 0:
        raise InputError("base_orientation: header.stamp is zero")
    o = msg.orientation
    q, cov = orientation_from_imu(o.x, o.y, o.z, o.w, msg.orientation_covariance)
    return stamp, q, cov


def rejection_reason(message: str) -> str:
    """The reason of a rejection without its numbers, to count rejections by kind."""
    return message.split(" got ")[0].split(";")[0]


@dataclass(frozen=True)
class Estimate:
    """Everything the estimator publishes for one tension message, as arrays.

    Attributes
    ----------
    stamp_ns : int  header stamp of the tension message [ns].
    joint_names : tuple of str
    theta : (n_joints,) [rad]
    tip_position : (3,) [m]; tip_orientation : (4,) (x, y, z, w); base_link.
    backbone : (n_links + 2, 3) [m] base origin, link centres, tip.
    link_positions : (n_links, 3) [m]; link_orientations : (n_links, 4).
    tip_covariance : (6, 6) or None.
    """

    stamp_ns: int
    joint_names: tuple[str, ...]
    theta: FloatArray
    tip_position: FloatArray
    tip_orientation: FloatArray
    backbone: FloatArray
    link_positions: FloatArray
    link_orientations: FloatArray
    tip_covariance: FloatArray | None


def make_estimate(params: RobotParams, theta: FloatArray, stamp_ns: int,
                  tip_covariance: FloatArray | None = None, frames: ChainFrames | None = None) -> Estimate:
    """Pack a solution into an :class:`Estimate` (``frames``: the chain at ``theta``, if known)."""
    theta = np.asarray(theta, dtype=float)
    frames = chain_frames(params, theta) if frames is None else frames
    batched = ChainFrames(frames.positions[None], frames.rotations[None], frames.contacts[None], frames.axes[None],
                          frames.tip[None])
    return make_estimates(params, theta[None, :], [stamp_ns],
                          None if tip_covariance is None else [tip_covariance], batched)[0]


def make_estimates(params: RobotParams, theta: FloatArray, stamps_ns: Sequence[int],
                   tip_covariances: Sequence[FloatArray] | None = None,
                   frames: ChainFrames | None = None) -> list[Estimate]:
    """Pack many solutions, ``theta`` (n, n_joints), into estimates (frames batched)."""
    theta = np.asarray(theta, dtype=float)
    frames = chain_frames(params, theta) if frames is None else frames
    quats = matrix_to_quaternion(frames.rotations)                     # (n, n_links, 4)
    n = theta.shape[0]
    backbone = np.concatenate([np.zeros((n, 1, 3)), frames.positions, frames.tip[:, None, :]], axis=1)
    names = tuple(joint_names(params.n_joints))
    return [Estimate(int(stamps_ns[i]), names, theta[i].copy(), frames.tip[i].copy(), quats[i, -1].copy(),
                     backbone[i], frames.positions[i], quats[i],
                     None if tip_covariances is None else tip_covariances[i])
            for i in range(n)]


def check_stamp(sec: int, nanosec: int) -> int:
    """Stamp in ns; a zero stamp is rejected (outputs carry the input's stamp)."""
    ns = stamp_to_ns(sec, nanosec)
    if ns <= 0:
        raise InputError("cable_tensions: header.stamp is zero; outputs carry the input stamp, so it must be set")
    return ns
