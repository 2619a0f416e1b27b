"""Build output messages from an :class:`~snake_statics_core.app.estimates.Estimate`.

One builder for both message libraries: ``types`` maps ROS type names
("sensor_msgs/msg/JointState", ...) to message classes, from rclpy's
generated modules (:func:`rclpy_types`) or from a rosbags typestore
(:func:`rosbags_types`). Every field is passed by keyword, which both accept,
so the live node and the offline replay publish identical messages.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, Mapping

import numpy as np

from .conversions import ns_to_stamp

if TYPE_CHECKING:                   # the estimator's record, read field by field (io imports no application)
    from ..app.estimates import Estimate

__all__ = ["OUTPUT_TYPES", "MATRIX_LABELS", "rclpy_types", "rosbags_types", "joint_state", "tip_pose", "backbone",
           "tip_pose_with_covariance", "markers", "tip_wrench", "matrix3", "tensions", "orientation",
           "measured_tip", "measured_joints", "tension_command", "pose_stamped"]

OUTPUT_TYPES = (
    "builtin_interfaces/msg/Time", "std_msgs/msg/Header", "sensor_msgs/msg/JointState",
    "geometry_msgs/msg/Point", "geometry_msgs/msg/Quaternion", "geometry_msgs/msg/Pose",
    "geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/PoseWithCovariance",
    "geometry_msgs/msg/PoseWithCovarianceStamped", "nav_msgs/msg/Path",
    "geometry_msgs/msg/Vector3", "std_msgs/msg/ColorRGBA",
    "visualization_msgs/msg/Marker", "visualization_msgs/msg/MarkerArray", "sensor_msgs/msg/Imu",
    "geometry_msgs/msg/Wrench", "geometry_msgs/msg/WrenchStamped", "std_msgs/msg/MultiArrayDimension",
    "std_msgs/msg/MultiArrayLayout", "std_msgs/msg/Float64MultiArray",
)

#: Labels of the two dimensions of a 3 x 3 matrix on Float64MultiArray topics, per topic.
MATRIX_LABELS = {"tip_compliance": ("position", "force"), "tip_wrench_covariance": ("force", "force")}

Types = Mapping[str, Callable[..., Any]]


def rclpy_types() -> dict[str, Any]:
    """The message classes of rclpy's generated Python modules."""
    import importlib
    out = {}
    for name in OUTPUT_TYPES:
        pkg, _, cls = name.split("/")
        out[name] = getattr(importlib.import_module(f"{pkg}.msg"), cls)
    return out


def rosbags_types(typestore: Any) -> dict[str, Any]:
    """The message classes of a rosbags typestore."""
    return {name: typestore.types[name] for name in OUTPUT_TYPES}


def _header(types: Types, stamp_ns: int, frame_id: str) -> Any:
    sec, nanosec = ns_to_stamp(stamp_ns)
    return types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                                        frame_id=frame_id)


def _pose(types: Types, position: Any, q: Any) -> Any:
    p = [float(v) for v in position]
    o = [float(v) for v in q]
    return types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]),
        orientation=types["geometry_msgs/msg/Quaternion"](x=o[0], y=o[1], z=o[2], w=o[3]))


def joint_state(types: Types, est: Estimate, frame_id: str) -> Any:
    """sensor_msgs/JointState: ``joint_1..`` and theta [rad]; velocity and effort empty."""
    return types["sensor_msgs/msg/JointState"](
        header=_header(types, est.stamp_ns, frame_id), name=list(est.joint_names),
        position=np.array(est.theta, dtype=np.float64), velocity=np.zeros(0), effort=np.zeros(0))


def tip_pose(types: Types, est: Estimate, frame_id: str) -> Any:
    """geometry_msgs/PoseStamped of the tip in ``frame_id`` (base_link)."""
    return types["geometry_msgs/msg/PoseStamped"](header=_header(types, est.stamp_ns, frame_id),
                                                   pose=_pose(types, est.tip_position, est.tip_orientation))


def backbone(types: Types, est: Estimate, frame_id: str) -> Any:
    """nav_msgs/Path: base origin, every link centre (with its orientation), the tip."""
    header = _header(types, est.stamp_ns, frame_id)
    quats = np.asarray(est.path_orientations).tolist()
    pose_stamped = types["geometry_msgs/msg/PoseStamped"]
    poses = [pose_stamped(header=header, pose=_pose(types, p, q)) for p, q in zip(est.backbone.tolist(), quats)]
    return types["nav_msgs/msg/Path"](header=header, poses=poses)


def tip_pose_with_covariance(types: Types, est: Estimate, frame_id: str) -> Any:
    """geometry_msgs/PoseWithCovarianceStamped; covariance row-major (x, y, z, rx, ry, rz)."""
    if est.tip_covariance is None:
        raise ValueError("the estimate has no covariance")
    cov = np.asarray(est.tip_covariance, dtype=np.float64).reshape(36)
    return types["geometry_msgs/msg/PoseWithCovarianceStamped"](
        header=_header(types, est.stamp_ns, frame_id),
        pose=types["geometry_msgs/msg/PoseWithCovariance"](
            pose=_pose(types, est.tip_position, est.tip_orientation), covariance=cov))


def tip_wrench(types: Types, stamp_ns: int, frame_id: str, force: Any) -> Any:
    """geometry_msgs/WrenchStamped: the estimated tip force [N]; the moment is not estimated: zero.

    Zero, not NaN: RViz's wrench display and most consumers reject a message holding a NaN.
    "Not estimated" is stated by the interface (docs/CONVENTIONS.md): the torque is always
    zero and ``tip_wrench_covariance`` covers the force alone.
    """
    f = [float(v) for v in force]
    vec = types["geometry_msgs/msg/Vector3"]
    return types["geometry_msgs/msg/WrenchStamped"](
        header=_header(types, stamp_ns, frame_id),
        wrench=types["geometry_msgs/msg/Wrench"](force=vec(x=f[0], y=f[1], z=f[2]),
                                                 torque=vec(x=0.0, y=0.0, z=0.0)))


def tension_command(types: Types, stamp_ns: int, frame_id: str, names: Any, tensions: Any) -> Any:
    """sensor_msgs/JointState of commanded tensions: ``name`` = the cables' names, ``effort`` = tensions [N]
    (position and velocity empty), as ``cable_tensions`` carries readings."""
    return types["sensor_msgs/msg/JointState"](
        header=_header(types, stamp_ns, frame_id), name=list(names), position=np.zeros(0), velocity=np.zeros(0),
        effort=np.asarray(tensions, dtype=np.float64).copy())


def pose_stamped(types: Types, stamp_ns: int, frame_id: str, position: Any, q: Any) -> Any:
    """geometry_msgs/PoseStamped of a position [m] and a quaternion (x, y, z, w) in ``frame_id``."""
    return types["geometry_msgs/msg/PoseStamped"](header=_header(types, stamp_ns, frame_id),
                                                   pose=_pose(types, position, q))


def matrix3(types: Types, matrix: Any, labels: tuple[str, str]) -> Any:
    """std_msgs/Float64MultiArray of a 3 x 3 matrix, row-major, dimensions labelled (rows, columns)."""
    dim = types["std_msgs/msg/MultiArrayDimension"]
    layout = types["std_msgs/msg/MultiArrayLayout"](
        dim=[dim(label=labels[0], size=3, stride=9), dim(label=labels[1], size=3, stride=3)], data_offset=0)
    return types["std_msgs/msg/Float64MultiArray"](layout=layout,
                                                    data=np.asarray(matrix, dtype=np.float64).reshape(9).copy())


def markers(types: Types, est: Estimate, frame_id: str, *, link_length: float, diameter: float,
            namespace: str = "snake_statics") -> Any:
    """visualization_msgs/MarkerArray: one cylinder per link (length L, given diameter).

    Built field by field on default-constructed messages (rclpy types only;
    recordings do not carry markers).
    """
    out = []
    for i, (p, q) in enumerate(zip(est.link_positions, est.link_orientations)):
        m = types["visualization_msgs/msg/Marker"]()
        m.header = _header(types, est.stamp_ns, frame_id)
        m.ns, m.id, m.type, m.action = namespace, i, 3, 0          # CYLINDER, ADD
        m.pose = _pose(types, p, q)
        m.scale = types["geometry_msgs/msg/Vector3"](x=float(diameter), y=float(diameter), z=float(link_length))
        m.color = types["std_msgs/msg/ColorRGBA"](r=0.2, g=0.5 if i else 0.2, b=0.9 if i else 0.2, a=1.0)
        out.append(m)
    return types["visualization_msgs/msg/MarkerArray"](markers=out)


# ---- inputs and measurements (for recordings made by the project and for tests) ----------


def tensions(types: Types, stamp_ns: int, values: np.ndarray, frame_id: str = "") -> Any:
    """sensor_msgs/JointState on ``cable_tensions``: names cable_1.., effort = tensions [N]."""
    vals = np.asarray(values, dtype=np.float64)
    return types["sensor_msgs/msg/JointState"](
        header=_header(types, stamp_ns, frame_id), name=[f"cable_{j + 1}" for j in range(vals.size)],
        position=np.zeros(0), velocity=np.zeros(0), effort=vals)


def orientation(types: Types, stamp_ns: int, q: np.ndarray, frame_id: str = "base_link",
                covariance: np.ndarray | None = None) -> Any:
    """sensor_msgs/Imu carrying only an orientation q_wb (rates and accelerations marked absent)."""
    vec = types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    absent = np.zeros(9)
    absent[0] = -1.0
    cov = np.zeros(9) if covariance is None else np.asarray(covariance, dtype=np.float64).reshape(9)
    o = [float(v) for v in q]
    return types["sensor_msgs/msg/Imu"](
        header=_header(types, stamp_ns, frame_id),
        orientation=types["geometry_msgs/msg/Quaternion"](x=o[0], y=o[1], z=o[2], w=o[3]),
        orientation_covariance=cov, angular_velocity=vec, angular_velocity_covariance=absent.copy(),
        linear_acceleration=types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
        linear_acceleration_covariance=absent.copy())


def measured_tip(types: Types, stamp_ns: int, position: np.ndarray, frame_id: str = "base_link") -> Any:
    """geometry_msgs/PoseStamped of a measured tip position (orientation not measured: identity)."""
    return types["geometry_msgs/msg/PoseStamped"](header=_header(types, stamp_ns, frame_id),
                                                   pose=_pose(types, position, np.array([0.0, 0.0, 0.0, 1.0])))


def measured_joints(types: Types, stamp_ns: int, theta: np.ndarray) -> Any:
    """sensor_msgs/JointState of the measured angles [rad]: only the measured joints are named."""
    theta = np.asarray(theta, dtype=float)
    idx = np.flatnonzero(np.isfinite(theta))
    return types["sensor_msgs/msg/JointState"](
        header=_header(types, stamp_ns, ""), name=[f"joint_{k + 1}" for k in idx],
        position=theta[idx].astype(np.float64), velocity=np.zeros(0), effort=np.zeros(0))
