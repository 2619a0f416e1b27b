"""The estimator node ``snake_statics``: cable tensions + base orientation -> shape.

Topics, types and stamping follow docs/CONVENTIONS.md ("ROS interface"). Callbacks
only convert (:mod:`snake_statics_core.io.conversions`), call the core and
publish (:mod:`snake_statics_core.io.messages`). Tension messages are taken
latest-wins: a burst never builds a backlog, the skipped count is reported in
the diagnostics.

Parameters (SI): the robot's geometry and masses (read-only, from the same
parameter file as the command line) and the run-time settings of
:class:`RuntimeConfig`, validated on every change.
"""

from __future__ import annotations

import bisect
import math
import re
import sys
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, WrenchStamped
from nav_msgs.msg import Path
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy, qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray

from snake_statics_core.errors import InputError, SnakeStaticsError
from snake_statics_core.geometry import normalize_quaternion
from snake_statics_core.io.config import robot_params_from_mapping
from snake_statics_core.kinematics import chain_frames
from snake_statics_core.params import RobotParams
from snake_statics_core.solvers import DEFAULT_SOLVER, SOLVERS, solve
from snake_statics_core.statics import make_load
from snake_statics_core.uncertainty import tip_covariance
from snake_statics_core.compliance import tip_compliance
from snake_statics_core.force_estimation import ForceStatus, estimate_measured_forces

from snake_statics_core.io import messages
from snake_statics_core.io.bag import jazzy_typestore
from snake_statics_core.io.cdr import OutputEncoder
from snake_statics_core.io.conversions import (make_estimate, measured_joints_from_message,
                                               measured_tip_from_message, orientation_from_message,
                                               rejection_reason, select_orientation, tensions_from_message)
from snake_statics_core.io.messages import MATRIX_LABELS

__all__ = ["SnakeStaticsNode", "RuntimeConfig", "main"]

NODE_NAME = "snake_statics"
_ROBOT_DOUBLES = {
    "link_length": "L [m]: centre-to-centre distance of two adjacent straight links",
    "contact_radius": "R [m]: radius of both cylindrical contact surfaces",
    "cable_radius": "r [m]: distance of every cable from the centre line",
    "orientation_angle": "alpha [rad]: angle between the two bending planes",
}
_ROBOT_OPTIONAL = {
    "link_mass": (0.0, "[kg] mass of each of links 2..n"),
    "base_offset": (0.0, "[m] base frame origin to the base link's bottom face, along z"),
    "tip_offset": (0.0, "[m] tip point beyond the distal link's free end"),
    "gravity": (9.8, "[m/s^2] gravitational acceleration"),
    "tip_mass": (0.0, "[kg] point mass at the tip"),
    "tip_force": ([0.0, 0.0, 0.0], "[N] constant force on the tip point, base_link (x, y, z)"),
    "tip_moment": ([0.0, 0.0, 0.0], "[N m] constant moment on the distal link, base_link (x, y, z)"),
}
_HISTORY = 1024          # solved tension samples kept for pairing measurements


@dataclass(frozen=True)
class RuntimeConfig:
    """Run-time settings of the node, validated as a whole.

    Attributes
    ----------
    solver : str  one of SOLVERS.
    tolerance : float  stopping tolerance (Newton step [rad] or tip step [m]); 0 = the solver's default.
    max_iterations : int  0 = the solver's default.
    base_frame : str  frame of every output.
    base_orientation : (4,) q_wb used until an Imu arrives.
    max_orientation_age : float [s]  older orientations are stale (0 = never).
    publish_markers : bool
    marker_rate : float [Hz]  markers at most this often (0 = with every estimate).
    tension_stddev : float [N]  per-cable tension noise for the covariance.
    gravity_compensation : bool  False = the model without gravity.
    compliance_rate : float [Hz]  tip_compliance at most this often (0 = with every estimate).
    measured_tip_sigma : float [m]  noise of a measured_tip_pose coordinate (0 = not set: no wrench).
    measured_theta_sigma : float [rad]  noise of a measured_joint_states angle (0 = not set).
    max_measurement_age : float [s]  a measurement pairs with solved tensions at most this much older (0 = any).
    """

    solver: str = DEFAULT_SOLVER
    tolerance: float = 0.0
    max_iterations: int = 0
    base_frame: str = "base_link"
    base_orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    max_orientation_age: float = 1.0
    publish_markers: bool = True
    marker_rate: float = 10.0
    tension_stddev: float = 0.01
    gravity_compensation: bool = True
    compliance_rate: float = 10.0
    measured_tip_sigma: float = 0.0
    measured_theta_sigma: float = 0.0
    max_measurement_age: float = 0.1

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise InputError(f"solver must be one of {', '.join(SOLVERS)}, got {self.solver!r}")
        if not (math.isfinite(self.tolerance) and 0.0 <= self.tolerance < 1e-3):
            raise InputError(f"tolerance must be in [0, 1e-3) (0 = the solver's default), got {self.tolerance}")
        if self.max_iterations < 0:
            raise InputError(f"max_iterations must be >= 0 (0 = the solver's default), got {self.max_iterations}")
        if not re.fullmatch(r"[A-Za-z_/][A-Za-z0-9_/]*", self.base_frame or ""):
            raise InputError(f"base_frame must be a frame name, got {self.base_frame!r}")
        q = normalize_quaternion(self.base_orientation, name="base_orientation", tolerance=1e-3)
        object.__setattr__(self, "base_orientation", tuple(float(v) for v in q))
        if not (math.isfinite(self.max_orientation_age) and self.max_orientation_age >= 0.0):
            raise InputError(f"max_orientation_age must be >= 0 s, got {self.max_orientation_age}")
        if not (math.isfinite(self.marker_rate) and self.marker_rate >= 0.0):
            raise InputError(f"marker_rate must be >= 0 Hz, got {self.marker_rate}")
        if not (math.isfinite(self.tension_stddev) and self.tension_stddev >= 0.0):
            raise InputError(f"tension_stddev must be >= 0 N, got {self.tension_stddev}")
        for name, unit in (("compliance_rate", "Hz"), ("measured_tip_sigma", "m"), ("measured_theta_sigma", "rad"),
                           ("max_measurement_age", "s")):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"{name} must be finite and >= 0 {unit}, got {value}")

    def solver_options(self) -> dict[str, Any]:
        """Keyword arguments of the chosen solver."""
        out: dict[str, Any] = {"max_iterations": self.max_iterations} if self.max_iterations else {}
        if self.tolerance:
            out["xtol" if self.solver == "newton" else "tol"] = self.tolerance
        return out


_RUNTIME_DESCRIPTIONS = {
    "solver": f"equilibrium solver: {', '.join(SOLVERS)}",
    "tolerance": "stopping tolerance: Newton step [rad] or, for gauss_seidel, tip step [m]; "
                 "0 = the solver's default (1e-10 rad, 1e-12 m)",
    "max_iterations": "iteration limit of the solver; 0 = its default (newton 100, gauss_seidel 10000)",
    "base_frame": "frame_id of every output",
    "base_orientation": "q_wb (x, y, z, w) used until a base_orientation message arrives",
    "max_orientation_age": "[s] an orientation older than this (vs the tensions' stamp) is stale; 0 = never",
    "publish_markers": "publish visualization markers",
    "marker_rate": "[Hz] markers at most this often (0 = with every estimate)",
    "tension_stddev": "[N] per-cable tension noise propagated into tip_pose_with_covariance",
    "gravity_compensation": "compensate the links' gravity (false = the model without gravity)",
    "compliance_rate": "[Hz] tip_compliance at most this often (0 = with every estimate)",
    "measured_tip_sigma": "[m] noise of a measured_tip_pose coordinate, for estimated_tip_wrench (0 = not set)",
    "measured_theta_sigma": "[rad] noise of a measured_joint_states angle, for estimated_tip_wrench (0 = not set)",
    "max_measurement_age": "[s] a measurement pairs with the latest solved tensions at most this much older "
                           "(0 = no limit)",
}


class SnakeStaticsNode(Node):
    """Live estimator: subscribes ``cable_tensions`` and ``base_orientation``.

    Keyword arguments go to :class:`rclpy.node.Node` (``context``,
    ``parameter_overrides``, ...), so tests can run it on their own context.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self.robot = self._declare_robot()
        self.config = self._declare_runtime()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        depth = self.declare_parameter(
            "input_qos_depth", 5, ParameterDescriptor(description="history depth of the input subscriptions",
                                                      read_only=True, integer_range=[IntegerRange(
                                                          from_value=1, to_value=1000, step=1)])).value
        reliable = self.declare_parameter(
            "input_qos_reliable", False,
            ParameterDescriptor(description="reliable inputs instead of sensor-data (best effort) QoS",
                                read_only=True)).value
        qos_in = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(depth),
                            reliability=ReliabilityPolicy.RELIABLE if reliable else qos_profile_sensor_data.reliability)
        qos_out = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._types = messages.rclpy_types()
        self._pub_joints = self.create_publisher(JointState, "joint_states", qos_out)
        self._pub_tip = self.create_publisher(PoseStamped, "tip_pose", qos_out)
        self._pub_path = self.create_publisher(Path, "backbone", qos_out)
        self._pub_cov = self.create_publisher(PoseWithCovarianceStamped, "tip_pose_with_covariance", qos_out)
        self._pub_markers = self.create_publisher(MarkerArray, "markers", qos_out)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos_out)
        self._pub_compliance = self.create_publisher(Float64MultiArray, "tip_compliance", qos_out)
        self._pub_wrench = self.create_publisher(WrenchStamped, "estimated_tip_wrench", qos_out)
        self._pub_wrench_cov = self.create_publisher(Float64MultiArray, "tip_wrench_covariance", qos_out)
        self._guard = self.create_guard_condition(self._process_latest)
        self._tension_sub = self.create_subscription(JointState, "cable_tensions", self._on_tensions, qos_in)
        self.create_subscription(Imu, "base_orientation", self._on_orientation, qos_in)
        self.create_subscription(PoseStamped, "measured_tip_pose", self._on_measured_tip, qos_in)
        self.create_subscription(JointState, "measured_joint_states", self._on_measured_joints, qos_in)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        self.create_timer(5.0, self._warn_if_waiting, clock=steady)
        # state
        self._pending: JointState | None = None
        self._encoder: OutputEncoder | None = None
        self._encoder_frame = ""
        self._last_markers = -math.inf
        self._last_compliance = -math.inf
        self._history_stamps: list[int] = []                       # solved samples, for the measurements
        self._history_loads: list[tuple[np.ndarray, np.ndarray]] = []
        self._theta: np.ndarray | None = None
        self._last_stamp_ns = -1
        self._orient_stamps: list[int] = []
        self._orient_values: list[tuple[np.ndarray, np.ndarray | None]] = []
        self.counters = {"received": 0, "processed": 0, "published": 0, "skipped": 0, "no_equilibrium": 0,
                         "warm_start_resets": 0, "orientations": 0, "measurements": 0, "wrenches": 0}
        self.rejected: dict[str, int] = {}
        self.last: dict[str, Any] = {}
        self._received_since_check = False
        overrides = set(getattr(self, "_parameter_overrides", {}))
        unknown = sorted(overrides - set(self._parameters) - {"start_type_description_service"})
        if unknown:
            self.get_logger().warning(f"parameters not known to this node, ignored: {', '.join(unknown)}")
        self.get_logger().info(
            f"estimating a {self.robot.n_links}-link robot with the '{self.config.solver}' solver; "
            f"waiting for tensions on {self.resolve_topic_name('cable_tensions')}")

    # ---- parameters ----------------------------------------------------------------------
    def _declare_robot(self) -> RobotParams:
        ro = dict(read_only=True)
        values: dict[str, Any] = {}
        try:
            self.declare_parameter("n_links", Parameter.Type.INTEGER, ParameterDescriptor(
                description="number of links n (link 1 is the base link)", **ro))
            for name, desc in _ROBOT_DOUBLES.items():
                self.declare_parameter(name, Parameter.Type.DOUBLE, ParameterDescriptor(description=desc, **ro))
            for name, (default, desc) in _ROBOT_OPTIONAL.items():
                self.declare_parameter(name, default, ParameterDescriptor(description=desc, **ro))
            self.declare_parameter("cable_angles", Parameter.Type.DOUBLE_ARRAY, ParameterDescriptor(
                description="[rad] cable angles psi_j (default: the paper's layout)", **ro))
        except rclpy.exceptions.InvalidParameterTypeException as err:
            raise SnakeStaticsError(f"robot parameter of the wrong type: {err}") from err
        missing = []
        for name in ["n_links", *_ROBOT_DOUBLES, *_ROBOT_OPTIONAL, "cable_angles"]:
            try:
                value = self.get_parameter(name).value
            except rclpy.exceptions.ParameterUninitializedException:
                if name != "cable_angles":
                    missing.append(name)
                continue
            values[name] = list(value) if name in ("cable_angles", "tip_force", "tip_moment") else value
        if missing:
            raise SnakeStaticsError(
                f"missing robot parameter(s) {', '.join(missing)}: pass a parameter file "
                f"(--ros-args --params-file ROBOT.yaml)")
        return robot_params_from_mapping(values, f"node '{self.get_name()}' parameters")

    def _declare_runtime(self) -> RuntimeConfig:
        defaults = RuntimeConfig()
        ranges = {"tolerance": FloatingPointRange(from_value=0.0, to_value=1e-3),
                  "max_orientation_age": FloatingPointRange(from_value=0.0, to_value=3600.0),
                  "marker_rate": FloatingPointRange(from_value=0.0, to_value=1000.0),
                  "tension_stddev": FloatingPointRange(from_value=0.0, to_value=100.0),
                  "compliance_rate": FloatingPointRange(from_value=0.0, to_value=1000.0),
                  "max_measurement_age": FloatingPointRange(from_value=0.0, to_value=3600.0)}
        for name, desc in _RUNTIME_DESCRIPTIONS.items():
            default = getattr(defaults, name)
            if isinstance(default, tuple):
                default = list(default)
            extra = {"floating_point_range": [ranges[name]]} if name in ranges else {}
            self.declare_parameter(name, default, ParameterDescriptor(description=desc, **extra))
        try:
            return self._config_from({})
        except InputError as err:
            raise SnakeStaticsError(f"invalid parameter: {err}") from err

    def _config_from(self, changes: dict[str, Any]) -> RuntimeConfig:
        values = {name: changes.get(name, self.get_parameter(name).value) for name in _RUNTIME_DESCRIPTIONS}
        values["base_orientation"] = tuple(values["base_orientation"])
        return RuntimeConfig(**values)

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        changes = {p.name: p.value for p in params if p.name in _RUNTIME_DESCRIPTIONS}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            new = self._config_from(changes)
        except (InputError, TypeError) as err:
            return SetParametersResult(successful=False, reason=str(err))
        if new.solver != self.config.solver or new.gravity_compensation != self.config.gravity_compensation:
            self._theta = None
        self.config = new
        return SetParametersResult(successful=True)

    @property
    def idle(self) -> bool:
        """No tension message is waiting to be processed."""
        return self._pending is None

    # ---- inputs --------------------------------------------------------------------------
    def _reject(self, reason: str) -> None:
        key = rejection_reason(reason)
        self.rejected[key] = self.rejected.get(key, 0) + 1
        self.get_logger().warning(f"rejected: {reason}", throttle_duration_sec=2.0)

    def _on_orientation(self, msg: Imu) -> None:
        self.counters["orientations"] += 1
        try:
            stamp, q, cov = orientation_from_message(msg)
        except InputError as err:
            self._reject(str(err))
            return
        i = bisect.bisect_right(self._orient_stamps, stamp)
        self._orient_stamps.insert(i, stamp)
        self._orient_values.insert(i, (q, cov))
        if len(self._orient_stamps) > 256:                 # bounded: keep the newest
            del self._orient_stamps[:-256], self._orient_values[:-256]

    def orientation_for(self, stamp_ns: int) -> tuple[np.ndarray, np.ndarray | None, float | None]:
        """q_wb, its covariance and its age [s] for a tension stamp.

        The latest orientation at or before the stamp; the ``base_orientation``
        parameter if there is none. Raises InputError when it is stale.
        """
        i = select_orientation(self._orient_stamps, stamp_ns, self.config.max_orientation_age)
        if i is None:
            return np.asarray(self.config.base_orientation), None, None
        age = (stamp_ns - self._orient_stamps[i]) * 1e-9
        q, cov = self._orient_values[i]
        return q, cov, age

    def _on_tensions(self, msg: JointState) -> None:
        self.counters["received"] += 1
        self._received_since_check = True
        if self._pending is not None:
            self.counters["skipped"] += 1
        self._pending = msg
        self._guard.trigger()

    def _drain_tensions(self) -> None:
        """Take every tension message already waiting, so the newest one wins.

        The executor hands over one message per wait; messages that queued up
        while the last one was solved are taken here (the take the executor
        itself uses) and counted as skipped, so latency stays one solve deep.
        """
        sub = self._tension_sub
        try:
            with sub.handle:
                while (info := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                    self._on_tensions(info[0])
        except AttributeError:              # an rclpy without this call: the executor order applies
            pass

    def _process_latest(self) -> None:
        self._drain_tensions()
        msg, self._pending = self._pending, None
        if msg is None:
            return
        self.counters["processed"] += 1
        try:
            stamp, tensions = tensions_from_message(msg, self.robot.n_cables)
            if stamp == self._last_stamp_ns:
                raise InputError("cable_tensions: duplicate stamp (the same as the previous tension message)")
            q, q_cov, age = self.orientation_for(stamp)
        except InputError as err:
            self._reject(str(err))
            return
        if stamp < self._last_stamp_ns:                     # time jumped back (replay restarted)
            self._theta = None
            self._orient_stamps.clear()
            self._orient_values.clear()
            self._history_stamps.clear()
            self._history_loads.clear()
            self.counters["warm_start_resets"] += 1
            q, q_cov, age = np.asarray(self.config.base_orientation), None, None
        self._last_stamp_ns = stamp
        cfg = self.config
        load = make_load(self.robot, tensions, q, gravity=cfg.gravity_compensation)
        t0 = time.perf_counter()
        res = solve(self.robot, load, solver=cfg.solver, theta0=self._theta, **cfg.solver_options())
        if not res.converged and self._theta is not None:       # a warm start can mislead: retry cold
            res = solve(self.robot, load, solver=cfg.solver, **cfg.solver_options())
        solve_time = time.perf_counter() - t0
        now_ns = self.get_clock().now().nanoseconds
        self.last = {"converged": res.converged, "unstable": res.unstable, "iterations": res.iterations,
                     "residual": res.residual,
                     "solve_time": solve_time, "input_age": (now_ns - stamp) * 1e-9, "stamp_ns": stamp,
                     "orientation_age": age, "message": res.message, "tensions": tensions.tolist()}
        if not res.converged:
            self.counters["no_equilibrium"] += 1
            self._theta = None
            self.get_logger().error(f"no equilibrium for tensions {tensions.tolist()} N: {res.message}",
                                    throttle_duration_sec=2.0)
            return
        self._theta = res.theta
        self._history_stamps.append(stamp)
        self._history_loads.append((tensions, load.gravity))
        if len(self._history_stamps) > _HISTORY:
            del self._history_stamps[:-_HISTORY], self._history_loads[:-_HISTORY]
        frames = chain_frames(self.robot, res.theta)
        cov = tip_covariance(self.robot, load, res.theta, q, tension_stddev=cfg.tension_stddev,
                             orientation_covariance=q_cov, frames=frames, jacobian=res.jacobian)
        est = make_estimate(self.robot, res.theta, stamp, cov, frames)
        frame = cfg.base_frame
        # joint_states, tip_pose and backbone go out as the CDR bytes the offline
        # replay writes (the shared builders' messages, serialised once as templates)
        if self._encoder is None or self._encoder_frame != frame:
            self._encoder, self._encoder_frame = OutputEncoder(jazzy_typestore(), est, frame), frame
        path_q = np.vstack([[0.0, 0.0, 0.0, 1.0], est.link_orientations, est.tip_orientation])
        data = self._encoder.encode(np.array([stamp]), est.theta[None, :], est.backbone[None], path_q[None])
        self._pub_joints.publish(data["joint_states"][0])
        self._pub_tip.publish(data["tip_pose"][0])
        self._pub_path.publish(data["backbone"][0])
        self._pub_cov.publish(messages.tip_pose_with_covariance(self._types, est, frame))
        if cfg.publish_markers and (cfg.marker_rate == 0.0 or
                                    time.monotonic() - self._last_markers >= 1.0 / cfg.marker_rate):
            self._last_markers = time.monotonic()
            self._pub_markers.publish(messages.markers(
                self._types, est, frame, link_length=self.robot.link_length,
                diameter=2.0 * self.robot.cable_radius))
        if cfg.compliance_rate == 0.0 or time.monotonic() - self._last_compliance >= 1.0 / cfg.compliance_rate:
            self._last_compliance = time.monotonic()
            C = tip_compliance(self.robot, load, res.theta, frames=frames)
            self._pub_compliance.publish(messages.matrix3(self._types, C, MATRIX_LABELS["tip_compliance"]))
        self.counters["published"] += 1

    # ---- measurements: the tip force that explains them ----------------------------------
    def _on_measured_tip(self, msg: PoseStamped) -> None:
        try:
            stamp, tip = measured_tip_from_message(msg)
        except InputError as err:
            self._reject(str(err))
            return
        self._estimate_force(stamp, tip, None)

    def _on_measured_joints(self, msg: JointState) -> None:
        try:
            stamp, theta = measured_joints_from_message(msg, self.robot.n_joints)
        except InputError as err:
            self._reject(str(err))
            return
        self._estimate_force(stamp, None, theta)

    def _estimate_force(self, stamp: int, tip: np.ndarray | None, theta: np.ndarray | None) -> None:
        """estimated_tip_wrench and tip_wrench_covariance of one measurement (the replay's function)."""
        self.counters["measurements"] += 1
        cfg = self.config
        if self._history_stamps:
            T = np.array([t for t, _ in self._history_loads])
            g = np.array([gv for _, gv in self._history_loads])
        else:
            T, g = np.zeros((0, self.robot.n_cables)), np.zeros((0, 3))
        result = estimate_measured_forces(self.robot, np.array(self._history_stamps, dtype=np.int64), T, g,
                                          [(stamp, tip, theta)], sigma_tip=cfg.measured_tip_sigma,
                                          sigma_theta=cfg.measured_theta_sigma, max_age=cfg.max_measurement_age,
                                          solver=cfg.solver)[0]
        if result.status is not ForceStatus.ESTIMATED:
            self._reject(f"estimated_tip_wrench: {result.status.value}")
            return
        self._pub_wrench.publish(messages.tip_wrench(self._types, stamp, cfg.base_frame, result.force))
        self._pub_wrench_cov.publish(messages.matrix3(self._types, result.covariance,
                                                      MATRIX_LABELS["tip_wrench_covariance"]))
        self.counters["wrenches"] += 1

    # ---- diagnostics ---------------------------------------------------------------------
    def diagnostic_status(self) -> DiagnosticStatus:
        """The estimator's status now (what /diagnostics carries)."""
        status = DiagnosticStatus(name=f"{self.get_name()}: estimator", hardware_id=self.get_fully_qualified_name())
        values = {k: str(v) for k, v in self.counters.items()}
        values["rejected"] = str(sum(self.rejected.values()))
        for reason, count in sorted(self.rejected.items()):
            values[f"rejected: {reason}"] = str(count)
        for key in ("converged", "unstable", "iterations", "residual", "solve_time", "input_age", "orientation_age"):
            if key in self.last:
                values[key] = str(self.last[key])
        values["solver"] = self.config.solver
        if not self.last:
            status.level, status.message = DiagnosticStatus.WARN, "waiting for tensions"
        elif not self.last["converged"]:
            status.level = DiagnosticStatus.ERROR
            status.message = f"no equilibrium for the last tensions: {self.last['message']}"
        elif self.last["unstable"]:
            status.level = DiagnosticStatus.WARN
            status.message = "converged to an unstable equilibrium: the real robot would not rest there"
        elif self.rejected:
            status.level, status.message = DiagnosticStatus.WARN, "converged; some inputs were rejected"
        else:
            status.level, status.message = DiagnosticStatus.OK, "converged"
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        return status

    def _publish_diagnostics(self) -> None:
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [self.diagnostic_status()]
        self._pub_diag.publish(msg)

    def _warn_if_waiting(self) -> None:
        if not self._received_since_check:
            self.get_logger().warning(
                f"still waiting for tensions on {self.resolve_topic_name('cable_tensions')}")
        self._received_since_check = False


def main(args: list[str] | None = None) -> int:
    """Entry point of ``snake_statics_node`` (``ros2 run snake_statics_ros snake_statics_node``)."""
    rclpy.init(args=args)
    node = None
    try:
        node = SnakeStaticsNode()
        rclpy.spin(node)
    except SnakeStaticsError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
