"""The estimator node ``snake_statics``: cable tensions + base orientation -> shape, compliance, tip force.

Topics, types and stamping follow docs/CONVENTIONS.md ("ROS interface"). The
per-message pipeline is :class:`snake_statics_core.app.estimator.Estimator`, the
one the offline replay runs; the node only moves messages in and out of it
and publishes what it returns (:mod:`snake_statics_core.io.messages`, and
the replay's CDR bytes for joint_states, tip_pose and backbone). Tension
messages that queued up while one was solved are estimated together as one batch
(the replay's chunk path), each answered: a burst never builds a backlog, and the
diagnostics count them as ``queued`` (they are looked for only where some can be
waiting: :data:`BACKLOG_GAP`).

Parameters (SI): the robot's geometry and masses (read-only, from the same
parameter file as the command line) and the run-time settings of
:class:`RuntimeConfig`, validated on every change.
"""

from __future__ import annotations

import gc
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass, fields, replace
from pathlib import Path as FilePath
from typing import Any, Callable

import numpy as np
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, PoseStamped, PoseWithCovarianceStamped, WrenchStamped
from nav_msgs.msg import Path
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.qos_overriding_options import QoSOverridingOptions
from rclpy.service import Service
from rclpy.subscription import Subscription
from rclpy.timer import Timer
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from snake_statics_core.errors import CommandRejection, InputError, Rejection, SnakeStaticsError
from snake_statics_core.app.command import COMMAND_COUNTS, CommandSettings, TensionCommander
from snake_statics_core.app.estimates import Estimate, RowEstimate
from snake_statics_core.app.estimator import Estimator, EstimatorSettings, TensionOutcome, output_frame
from snake_statics_core.io import messages
from snake_statics_core.io.bag import jazzy_typestore
from snake_statics_core.io.cdr import CommandEncoder, OutputEncoder
from snake_statics_core.io.config import DEFAULT_NODE_NAME, read_parameter_document, robot_params_from_mapping
from snake_statics_core.io.conversions import cable_names
from snake_statics_core.io.parameters import (DERIVED, ESTIMATOR, LIST_KINDS, LIST_PARAMETERS, NODE, PARAMETERS, ROBOT,
                                               URDF, ParameterSpec, default, empty_list_message)
from snake_statics_core.io.urdf import joint_limits
from snake_statics_core.io.messages import MATRIX_LABELS
from snake_statics_core.model.params import RobotParams

from .node_main import interrupted, sigint_received

__all__ = ["SnakeStaticsNode", "ManagedSnakeStaticsNode", "RuntimeConfig", "main", "spin", "INPUT_TIMEOUT", "EXECUTORS",
           "INPUTS", "OUTPUTS"]

NODE_NAME = DEFAULT_NODE_NAME
#: [s] without a tension message for longer than this, the diagnostics turn WARN (and the age keeps growing).
INPUT_TIMEOUT = 1.0
#: [s] under use_sim_time, tension stamps this far from the simulation's clock, and nearer the wall clock, are
#: taken for wall-clock stamps (the diagnostics WARN and a warning says so: input_age would read -1.7e9 s).
CLOCK_MISMATCH = 60.0
#: [s] how often the node looks up which outputs have subscribers; it computes and publishes only those
#: (the covariance too), so a new subscriber gets its first message within this after discovery.
SUBSCRIBERS_PERIOD = 0.2
#: The executors ``main`` can spin the node with (the read-only parameter ``executor``): rclpy's
#: EventsExecutor (rclpy.experimental; C++ dispatch) or its SingleThreadedExecutor (Python dispatch).
EXECUTORS = ("events", "single_threaded")
#: [s] each reason of a rejection is logged at most once in this long (the counters count every one)
REJECTION_PERIOD = 2.0
#: [s] a tension message (or target) handed over within this of the previous one's end may have others queued
#: behind it (they arrived while that one was solved): every one waiting is then taken (tensions: estimated with
#: it as one batch; targets: the newest wins). One handed over after the node idled longer is solved at once:
#: looking for waiting messages costs an rmw take (measured 40 us of a 430 us message on a slow phase of a
#: 2-core machine), and only a burst can be waiting then, whose next message comes straight after (within this)
#: and takes the rest. So the newest is answered at most two solves (a single and a batch) after it arrived. The
#: executor hands over queued messages back to back (microseconds apart).
BACKLOG_GAP = 0.25e-3
#: At most this many estimated messages' stage times are kept one by one before they are summed (the
#: diagnostics sum them once a second; this bounds them where the diagnostics timer runs late)
STAGE_ROWS = 4096
#: the parameters rclpy declares on every node itself (known to the node beside its own)
_RCLPY_PARAMETERS = frozenset({"use_sim_time", "start_type_description_service"})
#: The rclpy type of a parameter declared without a default (a required robot parameter), by schema kind.
_TYPES = {"integer": Parameter.Type.INTEGER, "double": Parameter.Type.DOUBLE, "bool": Parameter.Type.BOOL,
          "string": Parameter.Type.STRING, "doubles": Parameter.Type.DOUBLE_ARRAY,
          "integers": Parameter.Type.INTEGER_ARRAY,
          "strings": Parameter.Type.STRING_ARRAY}
#: The topics the node subscribes and those it publishes (relative names, as remaps name them).
INPUTS = ("cable_tensions", "base_orientation", "measured_tip_pose", "measured_joint_states", "tip_target")
OUTPUTS = ("joint_states", "tip_pose", "backbone", "tip_pose_with_covariance", "markers", "/diagnostics",
           "tip_compliance", "estimated_tip_wrench", "tip_wrench_covariance", "tension_command", "tip_pose_command")
_STAGES = ("take", "validate_pair", "solve", "covariance_estimate", "encode", "publish")
_COUNTS = ("received", "tensions", "orientations", "measurements", "estimated", "wrenches", "time_jumps", "queued",
           "orientation_held")


@dataclass(frozen=True)
class RuntimeConfig(EstimatorSettings):
    """Run-time settings of the node: the estimator's plus what only the node publishes.

    Attributes (beyond :class:`~snake_statics_core.app.estimator.EstimatorSettings`)
    ----------
    base_frame : str  frame of every output, after ``frame_prefix``.
    frame_prefix : str  robot_state_publisher's ``frame_prefix`` of the same robot ("left/"): the outputs are in
        ``output_frame`` = frame_prefix + base_frame.
    publish_markers : bool
    marker_rate : float [Hz]  markers at most this often (0 = with every estimate).
    compliance_rate : float [Hz]  tip_compliance at most this often (0 = with every estimate).
    command_tension_range : (2,) [N]  MIN, MAX of a tension_command's tensions.
    command_max_compliance : float [m/N]  the largest tip compliance a tension_command may leave (0 = no bound).
    """

    base_frame: str = default("base_frame")
    frame_prefix: str = default("frame_prefix")
    publish_markers: bool = default("publish_markers")
    marker_rate: float = default("marker_rate")
    compliance_rate: float = default("compliance_rate")
    command_tension_range: tuple[float, float] = default("command_tension_range")
    command_max_compliance: float = default("command_max_compliance")

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "command_tension_range", self.command_settings().tension_range)
        output_frame(self.base_frame, self.frame_prefix)     # the command line's rule too
        for name in ("marker_rate", "compliance_rate"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (math.isfinite(value) and value >= 0.0):
                raise InputError(f"{name} must be finite and >= 0 Hz, got {value!r}")

    @property
    def output_frame(self) -> str:
        """The frame_id of every output: frame_prefix + base_frame."""
        return self.frame_prefix + self.base_frame

    def command_settings(self) -> CommandSettings:
        """The tension command's settings (validated)."""
        return CommandSettings(tuple(self.command_tension_range), self.command_max_compliance)

    def estimator_settings(self) -> EstimatorSettings:
        return EstimatorSettings(**{f.name: getattr(self, f.name) for f in fields(EstimatorSettings)})


#: The run-time parameters: the estimator's settings and the node's own outputs (not read-only).
_RUNTIME = tuple(p for p in ESTIMATOR + NODE if not p.read_only)


class _EstimatorNode:
    """The estimator node's behaviour, on an rclpy Node or LifecycleNode (the two classes below).

    ``_set_up`` reads the parameters (declaring them the first time) and creates the estimator, the
    publishers, subscriptions and timers; ``_tear_down`` destroys what it created. Inputs are processed
    only while ``_active``.
    """

    _active = False
    _callback_added = False

    def _declare_executor(self) -> None:
        self.executor_kind = self._declare(PARAMETERS["executor"]).value
        if self.executor_kind not in EXECUTORS:
            raise SnakeStaticsError(f"executor must be one of {', '.join(EXECUTORS)}, got {self.executor_kind!r}")
        if self.executor_kind == "events" and _events_executor() is None:
            raise SnakeStaticsError("executor 'events' needs rclpy.experimental.EventsExecutor, which this rclpy "
                                    "lacks: set executor:=single_threaded")

    def _set_up(self) -> None:
        self._entities: list[Any] = []
        self._refuse_unknown_overrides()
        self.robot = self._declare_robot()
        try:                                   # the read-only settings: the cables' names (default by n_cables)
            names = self._declare(PARAMETERS["cable_names"], cable_names(self.robot.n_cables)).value
            mount = self._declare(PARAMETERS["imu_rotation"]).value        # and the IMU's mounting
        except rclpy.exceptions.InvalidParameterTypeException as err:
            raise SnakeStaticsError(f"a parameter of the wrong type: {err}") from err
        self._fixed = {"cable_names": tuple(names), "imu_rotation": tuple(mount)}
        try:                                   # the URDF's joint limits (the shared file's; not used here)
            joint_limits(self.robot, {spec.name: self._declare(spec, joint_limits(self.robot).effort
                                                               if spec.default is None else None).value
                                      for spec in URDF})
        except (InputError, rclpy.exceptions.InvalidParameterTypeException) as err:
            raise SnakeStaticsError(f"invalid parameter: {err}") from err
        self.config = self._declare_runtime()
        try:
            self.estimator = Estimator(self.robot, self.config.estimator_settings(), frame=self.config.output_frame)
        except InputError as err:
            raise SnakeStaticsError(f"invalid parameter: {err}") from err
        warm = self.estimator.warm_up()        # imports and first calls now, not on the first message
        self.commander = TensionCommander(self.robot, self.config.command_settings(), frame=self.config.output_frame)
        self.commander.prepare(self.estimator.latest_gravity())   # the cold start's seeds now, not on the first target
        if not self._callback_added:
            self.add_on_set_parameters_callback(self._on_set_parameters)
            self._callback_added = True
        depth = self._declare(PARAMETERS["input_qos_depth"]).value
        reliable = self._declare(PARAMETERS["input_qos_reliable"]).value
        self._check_qos_overrides()
        self._check_topics_apart()
        in_reliability = ReliabilityPolicy.RELIABLE if reliable else qos_profile_sensor_data.reliability
        # every topic takes the standard qos_overrides./<topic>.<publisher|subscription>.<history|depth|reliability>
        # parameters (rclpy's QoSOverridingOptions) on top of these profiles; rclpy writes the overrides into
        # the profile it is given, so each entity gets a profile of its own
        overridable = QoSOverridingOptions.with_default_policies()
        def pub(msg_type: Any, topic: str) -> Any:
            out = self.create_publisher(msg_type, topic, QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                                                                    reliability=ReliabilityPolicy.RELIABLE),
                                        qos_overriding_options=overridable)
            self._entities.append(out)
            return out

        def sub(msg_type: Any, topic: str, callback: Any, raw: bool = False) -> Any:
            out = self.create_subscription(msg_type, topic, callback,
                                           QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(depth),
                                                      reliability=in_reliability),
                                           qos_overriding_options=overridable, raw=raw)
            self._entities.append(out)
            return out

        self._types = messages.rclpy_types()
        self._pub_joints = pub(JointState, "joint_states")
        self._pub_tip = pub(PoseStamped, "tip_pose")
        self._pub_path = pub(Path, "backbone")
        self._pub_cov = pub(PoseWithCovarianceStamped, "tip_pose_with_covariance")
        self._pub_markers = pub(MarkerArray, "markers")
        self._pub_diag = pub(DiagnosticArray, "/diagnostics")
        self._pub_compliance = pub(Float64MultiArray, "tip_compliance")
        self._pub_wrench = pub(WrenchStamped, "estimated_tip_wrench")
        self._pub_wrench_cov = pub(Float64MultiArray, "tip_wrench_covariance")
        self._pub_command = pub(JointState, "tension_command")
        self._pub_command_tip = pub(PoseStamped, "tip_pose_command")
        # the tensions as CDR bytes, read and checked by the estimator in one compiled call (io/cdrread.c; rclpy's
        # message object took 39 us to build)
        self._tension_sub = sub(JointState, "cable_tensions", self._on_tensions, raw=True)
        sub(Imu, "base_orientation", self._on_orientation)
        sub(PoseStamped, "measured_tip_pose", lambda m: self._on_measurement(m, "tip"))
        sub(JointState, "measured_joint_states", lambda m: self._on_measurement(m, "joints"))
        self._target_sub = sub(PointStamped, "tip_target", self._on_target)
        self._entities.append(self.create_service(Trigger, "~/reset", self._on_reset))
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._entities += [self.create_timer(1.0, self._publish_diagnostics, clock=self._steady),
                           self.create_timer(5.0, self._warn_if_waiting, clock=self._steady)]
        self._outputs = {"joint_states": self._pub_joints, "tip_pose": self._pub_tip, "backbone": self._pub_path,
                         "tip_pose_with_covariance": self._pub_cov, "tip_compliance": self._pub_compliance,
                         "markers": self._pub_markers}
        self._wanted: frozenset[str] = frozenset()
        self._subscribers_checked = -math.inf
        self._waiting: list[bytes | JointState] = []  # tension messages taken, not yet estimated (oldest first)
        self._tensions_done = -math.inf                # perf_counter time the last tension callback ended
        self._target_done = -math.inf                  # and the last target callback
        self._encoder: OutputEncoder | None = None
        self._encoder_frame = ""
        self._encoder_config: RuntimeConfig | None = None   # the settings the encoder was last looked up for
        self._command_encoder: tuple[tuple[str, tuple[str, ...]], CommandEncoder] | None = None
        self._last_markers = -math.inf
        self._last_compliance = -math.inf
        self._received_since_check = False
        self._silence_told = False                     # the warning of the current silence was given
        self._last_arrival: float | None = None        # steady time of the last tension message
        self._said: dict[Any, float] = {}               # steady time each rejection reason was last logged
        self._last_seen: dict[str, float] = {}         # steady time of the last orientation and measurement
        self._last_diag_time = 0.0
        # [s] each estimated message's stage times (in _STAGES' order) since the last diagnostics, summed there
        # (or when STAGE_ROWS have gathered: into _stages, the total per stage and the messages they are of)
        self._stage_rows: list[tuple[float, ...]] = []
        self._stages: tuple[list[float], int] = ([0.0] * len(_STAGES), 0)
        if warm.estimates is not None:         # the CDR templates too (rosbags builds its serialisers on first use)
            self._encoder_for(lambda: warm.estimates.row(0))
        self._encode_command()
        self.get_logger().info(
            f"estimating a {self.robot.n_links}-link robot with the '{self.config.solver}' solver; "
            f"waiting for tensions on {self.resolve_topic_name('cable_tensions')}")

    def _tear_down(self) -> None:
        """Destroy the publishers, subscriptions and timers ``_set_up`` made (parameters stay declared)."""
        self._active = False
        for entity in getattr(self, "_entities", []):
            if isinstance(entity, Timer):
                self.destroy_timer(entity)
            elif isinstance(entity, Subscription):
                self.destroy_subscription(entity)
            elif isinstance(entity, Service):
                self.destroy_service(entity)
            else:
                self.destroy_publisher(entity)
        self._entities = []

    # ---- parameters ----------------------------------------------------------------------
    def _declare(self, spec: ParameterSpec, value: Any = None) -> Parameter:
        """Declare one parameter of the schema: its default (or ``value``, or only its type where it has
        none), description, range and read-only flag."""
        extra: dict[str, Any] = {}
        if spec.low is not None and spec.kind == "integer":
            extra["integer_range"] = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)]
        elif spec.low is not None:
            extra["floating_point_range"] = [FloatingPointRange(from_value=spec.low, to_value=spec.high)]
        if self.has_parameter(spec.name):          # declared by an earlier configure (a managed node)
            return self.get_parameter(spec.name)
        descriptor = ParameterDescriptor(description=spec.description, read_only=spec.read_only, **extra)
        initial = spec.default if value is None else value
        declared = self.declare_parameter(spec.name, _TYPES[spec.kind] if initial is None else initial, descriptor)
        if spec.kind in LIST_KINDS and initial is not None and declared.type_ == Parameter.Type.NOT_SET:
            raise SnakeStaticsError(f"invalid parameter: {empty_list_message(spec.name)}")   # given as []
        return declared

    def _declare_robot(self) -> RobotParams:
        """The robot of the node's parameters. The given ones are declared as given; a derived one (the paper's
        cable layout, the load cells' identity, the segments' keys, a common value of a list) not given is
        declared afterwards with the robot's own value, so that every declared parameter has one (a common
        value the robot does not have, such as orientation_angle of segments at different angles, is not
        declared)."""
        values: dict[str, Any] = {}
        try:
            for spec in ROBOT:
                if spec.name not in DERIVED:
                    self._declare(spec)
        except rclpy.exceptions.InvalidParameterTypeException as err:
            raise SnakeStaticsError(f"robot parameter of the wrong type: {err}") from err
        missing = []
        for spec in ROBOT:
            if spec.name in DERIVED:
                continue
            try:
                value = self.get_parameter(spec.name).value
            except rclpy.exceptions.ParameterUninitializedException:
                missing.append(spec.name)
                continue
            values[spec.name] = list(value) if spec.name in LIST_PARAMETERS else value
        if missing:
            raise SnakeStaticsError(
                f"missing robot parameter(s) {', '.join(missing)}: pass a parameter file "
                f"(--ros-args --params-file ROBOT.yaml)")
        # the derived ones given (rclpy keeps a node's overrides in Node._parameter_overrides: tests/test_node.py
        # fails if that attribute goes away)
        overrides = getattr(self, "_parameter_overrides", {})
        for name in DERIVED:
            if name in overrides:
                given = overrides[name].type_
                if given not in (_TYPES[PARAMETERS[name].kind], Parameter.Type.NOT_SET):   # as rclpy's declare would
                    raise SnakeStaticsError(f"robot parameter of the wrong type: {name} must be "
                                            f"{PARAMETERS[name].kind}, given {given.name.lower()}")
                value = overrides[name].value
                values[name] = list(value) if name in LIST_PARAMETERS and value is not None else value
        robot = robot_params_from_mapping(values, f"node '{self.get_name()}' parameters")
        try:                                   # every declared parameter has a value: the given, or the robot's
            for name in DERIVED:
                value = values[name] if name in values else getattr(robot, name)
                if value is not None:
                    self._declare(PARAMETERS[name], list(value) if isinstance(value, tuple) else value)
        except rclpy.exceptions.InvalidParameterTypeException as err:
            raise SnakeStaticsError(f"robot parameter of the wrong type: {err}") from err
        return robot

    def _declare_runtime(self) -> RuntimeConfig:
        for spec in _RUNTIME:
            try:
                self._declare(spec)
            except (rclpy.exceptions.InvalidParameterValueException,
                    rclpy.exceptions.InvalidParameterTypeException) as err:
                raise SnakeStaticsError(f"invalid parameter {spec.name}: {' '.join(str(err).split())}") from err
        try:
            return self._config_from({})
        except (InputError, TypeError) as err:
            raise SnakeStaticsError(f"invalid parameter: {err}") from err

    def _config_from(self, changes: dict[str, Any]) -> RuntimeConfig:
        values = {p.name: changes.get(p.name, self.get_parameter(p.name).value) for p in _RUNTIME}
        values["base_orientation"] = tuple(values["base_orientation"])
        values["command_tension_range"] = tuple(values["command_tension_range"])
        return RuntimeConfig(**values, **self._fixed)

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        runtime = {spec.name for spec in _RUNTIME}
        changes = {p.name: p.value for p in params if p.name in runtime}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            new = self._config_from(changes)
        except (InputError, TypeError) as err:
            return SetParametersResult(successful=False, reason=str(err))
        self.config = new
        self.estimator.settings = new.estimator_settings()
        self.estimator.frame = new.output_frame
        self.commander.settings = new.command_settings()
        self.commander.frame = new.output_frame
        return SetParametersResult(successful=True)

    def _check_topics_apart(self) -> None:
        """Refuse remaps that make an input one of the node's own outputs (``-r cable_tensions:=joint_states``,
        the obvious remap for ros2_control's joint_state_broadcaster, made the node read its own joint_states
        and reject every message): the outputs keep their names, so remap the output too (README, "A
        ros2_control driver"). Checked on the resolved names, before any topic is made."""
        outputs = {self.resolve_topic_name(name): name for name in OUTPUTS}
        for name in INPUTS:
            resolved = self.resolve_topic_name(name)
            if resolved in outputs:
                raise SnakeStaticsError(
                    f"the input {name} resolves to {resolved}, which the node publishes (its {outputs[resolved]} "
                    f"output): it would read its own output; remap that output elsewhere too (e.g. -r "
                    f"{outputs[resolved].lstrip('/')}:=estimated_{outputs[resolved].lstrip('/')})")

    def _check_qos_overrides(self) -> None:
        """Refuse a ``qos_overrides./<topic>.<publisher|subscription>.<policy>`` that rclpy would take with a
        warning (a depth of 0: "interpreted as SYSTEM_DEFAULT"), or end in an error that does not name it (a
        policy that does not exist, a depth the DDS type cannot hold): a depth must lie in the range of
        ``input_qos_depth``, a history or reliability must be one of rclpy's policies. Read before any topic
        is made, from the same overrides rclpy reads (``Node._parameter_overrides``)."""
        spec = PARAMETERS["input_qos_depth"]
        choices = {"history": ("keep_last", "keep_all", "system_default"),
                   "reliability": ("reliable", "best_effort", "best_available", "system_default")}
        for name, param in sorted(getattr(self, "_parameter_overrides", {}).items()):
            if not name.startswith("qos_overrides."):
                continue
            policy, value = name.rsplit(".", 1)[-1], param.value
            if policy == "depth" and not (type(value) is int and spec.low <= value <= spec.high):
                raise SnakeStaticsError(f"invalid parameter: {name} must be an integer from {spec.low:g} to "
                                        f"{spec.high:g} (as input_qos_depth), got {value!r}")
            if policy in choices and not (isinstance(value, str) and value.lower() in choices[policy]):
                raise SnakeStaticsError(f"invalid parameter: {name} must be one of {', '.join(choices[policy])}, "
                                        f"got {value!r}")

    def _refuse_unknown_overrides(self) -> None:
        """Parameters given to the node that it does not know (a misspelt key, in the file or as ``-p``) stop it,
        named, as every command refuses them in its ``--config`` (docs/CONVENTIONS.md: an unknown key is an
        error): a misspelt optional key would otherwise leave the model without it, and a misspelt required one
        be reported only as missing. rclpy's own (``use_sim_time``, ``start_type_description_service``, the
        ``qos_overrides.`` keys, checked by :meth:`_check_qos_overrides`) are known.

        rclpy keeps the overrides in ``Node._parameter_overrides``, which has no
        public getter; tests/test_node.py fails if that attribute goes away.
        """
        overrides = set(getattr(self, "_parameter_overrides", {}))
        unknown = sorted(name for name in overrides - set(PARAMETERS) - _RCLPY_PARAMETERS
                         if not name.startswith("qos_overrides."))
        if unknown:
            raise SnakeStaticsError(f"node '{self.get_name()}' parameters: unknown parameter(s) {', '.join(unknown)} "
                                    f"(the node's keys are docs/CONVENTIONS.md's)")

    @property
    def idle(self) -> bool:
        """No tension message is waiting to be processed."""
        return not self._waiting

    @property
    def counters(self) -> dict[str, int]:
        """Totals by key: received (tension messages taken), tensions (processed), orientations,
        measurements, estimated, wrenches, time_jumps, queued (taken behind another and estimated with it)."""
        return {k: self.estimator.counts.totals.get(k, 0) for k in _COUNTS}

    @property
    def rejected(self) -> dict[Rejection, int]:
        """Rejections so far, by reason."""
        return {r: self.estimator.rejections.totals[r.value] for r in Rejection
                if r.value in self.estimator.rejections.totals}

    @staticmethod
    def _now() -> float:
        """[s] steady time: CLOCK_MONOTONIC, the clock of rclpy's STEADY_TIME (read without making a Time)."""
        return time.monotonic()

    # ---- inputs --------------------------------------------------------------------------
    def _say(self, reason: Any, text: str, *, error: bool = False) -> None:
        """Log an input's rejection (WARN; ``error``: ERROR), each ``reason`` at most once every REJECTION_PERIOD:
        a throttle of its own, so that a burst of one kind does not hide another (rclpy's throttle is one per
        call site, and every reason is logged from one). The counters count them all."""
        now = self._now()
        if now - self._said.get(reason, -math.inf) < REJECTION_PERIOD:
            return
        self._said[reason] = now
        if error:
            self.get_logger().error(text)
        else:
            self.get_logger().warning(text)

    def _warn(self, reason: Any, text: str) -> None:
        self._say(reason, f"rejected: {text}")

    def _on_orientation(self, msg: Imu) -> None:
        if not self._active:
            return
        self._last_seen["orientation"] = self._now()
        err = self.estimator.orientation_message(msg, self._now())
        if err is not None:
            self._warn(err.reason, str(err))

    def _on_tensions(self, msg: bytes | JointState) -> None:
        """The subscription's callback: take whatever else is waiting (where some can be: BACKLOG_GAP), then
        estimate them all as one batch and publish each one's outputs, in order."""
        if not self._active:
            return
        t0 = time.perf_counter()
        self._take(msg)
        if t0 - self._tensions_done < BACKLOG_GAP:      # others may be waiting behind this one
            self._drain_tensions()
        msgs, self._waiting = self._waiting, []
        t1 = time.perf_counter()
        now = self._last_arrival                       # (the steady time the newest was taken)
        wanted = self._wanted if now - self._subscribers_checked < SUBSCRIBERS_PERIOD else self._subscribed(now)
        # the raw subscription's CDR bytes (a test may hand messages): read, checked and estimated in one call
        rows = self.estimator.estimate_messages(msgs, now, covariance="tip_pose_with_covariance" in wanted,
                                                compliance="tip_compliance" in wanted and self._compliance_due(now))
        take = (t1 - t0) / len(msgs)
        for row in rows:
            if isinstance(row, TensionOutcome):
                if row.rejection in (Rejection.NO_EQUILIBRIUM, Rejection.SOLVER_FAILED):
                    self._say(row.rejection, row.message, error=True)
                else:
                    self._warn(row.rejection, row.message)
            else:
                self._publish(row, wanted, take, row is rows[-1])
        self._tensions_done = time.perf_counter()

    def _take(self, msg: bytes | JointState) -> None:
        self._received_since_check = True
        self._last_arrival = now = time.monotonic()    # (the steady clock: see _now)
        counts = self.estimator.counts
        counts.add("received", now)
        if self._waiting:
            counts.add("queued", now)
        self._waiting.append(msg)

    def _drain_tensions(self) -> None:
        """Take every tension message already waiting, to be estimated with the one handed over.

        The executor hands over one message per wait; messages that queued up
        while the last one was solved are taken here (the take the executor
        itself uses: ``Subscription.handle.take_message``, not public API;
        tests/test_node.py fails if it changes) and counted as queued, so
        latency stays at most two solves deep (see BACKLOG_GAP).
        """
        sub = self._tension_sub
        with sub.handle:
            while (info := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                self._take(info[0])

    def _compliance_due(self, now: float) -> bool:
        """Whether compliance_rate lets the next estimate's tip_compliance be published (for a subscriber: the
        caller asks where tip_compliance has one)."""
        rate = self.config.compliance_rate
        return rate == 0.0 or now - self._last_compliance >= 1.0 / rate

    def _subscribed(self, now: float | None = None) -> frozenset[str]:
        """The outputs somebody subscribes to (the per-estimate ones, tip_compliance and markers), looked up at
        most every SUBSCRIBERS_PERIOD (``now``: the steady clock's time [s], if read already)."""
        now = time.monotonic() if now is None else now
        if now - self._subscribers_checked >= SUBSCRIBERS_PERIOD:
            self._subscribers_checked = now
            self._wanted = frozenset(key for key, pub in self._outputs.items() if pub.get_subscription_count())
        return self._wanted

    def _encoder_for(self, estimate: Callable[[], Estimate]) -> OutputEncoder:
        """The CDR encoder of joint_states, tip_pose and backbone (the bytes the offline replay writes)
        for the current output frame, made anew (from the ``estimate`` it then asks for) when the frame changes
        (looked at when the settings do)."""
        cfg = self.config
        if cfg is self._encoder_config:
            return self._encoder
        frame = cfg.output_frame
        if self._encoder is None or self._encoder_frame != frame:
            est = estimate()
            template = est if est.tip_covariance is not None else replace(est, tip_covariance=np.zeros((6, 6)))
            self._encoder, self._encoder_frame = OutputEncoder(jazzy_typestore(), template, frame), frame
        self._encoder_config = cfg
        return self._encoder

    def _last_estimate(self) -> Estimate:
        """The estimate of the message being published (the estimator's last outcome, formed when read)."""
        last = self.estimator.last
        assert last is not None and last.estimate is not None
        return last.estimate

    def _publish(self, row: RowEstimate, wanted: frozenset[str], take_time: float, newest: bool = True) -> None:
        """Publish the estimate of one tension message to the ``wanted`` outputs; ``take_time`` [s] and the row's
        times are its take, validate_pair, solve and covariance_estimate stages (the diagnostics' per-stage
        means, with encode and publish: _STAGES). The markers and tip_compliance are of the ``newest`` of a
        batch."""
        cfg = self.config
        encoder = self._encoder_for(row.estimate)
        t0 = time.perf_counter()
        data = encoder.encode_one(row.stamp, row.theta, row.backbone, row.path_orientations, row.tip_covariance,
                                  keys=wanted)
        t1 = time.perf_counter()
        outputs = self._outputs
        for key, payload in data.items():              # only the outputs with subscribers (see _subscribed)
            outputs[key].publish(payload[0])
        rows = self._stage_rows                         # (in _STAGES' order)
        rows.append((take_time, row.prepare_time, row.solve_time, row.rest_time, t1 - t0, time.perf_counter() - t1))
        if len(rows) >= STAGE_ROWS:
            self._sum_stages()
        if not newest:
            return
        if cfg.publish_markers and "markers" in wanted:
            now = time.monotonic()
            if cfg.marker_rate == 0.0 or now - self._last_markers >= 1.0 / cfg.marker_rate:
                self._last_markers = now
                self._pub_markers.publish(messages.markers(
                    self._types, self._last_estimate(), cfg.output_frame, link_length=self.robot.link_length,
                    diameter=2.0 * max(self.robot.cable_radii)))
        if row.compliance is not None:
            self._last_compliance = time.monotonic()
            self._pub_compliance.publish(messages.matrix3(self._types, row.compliance[0],
                                                          MATRIX_LABELS["tip_compliance"]))

    def _on_measurement(self, msg: Any, kind: str) -> None:
        if not self._active:
            return
        self._last_seen["measurement"] = self._now()
        out = self.estimator.measurement_message(msg, kind, self._now())
        if out.force is None:
            self._warn(out.rejection, out.message)
            return
        frame = self.config.output_frame
        self._pub_wrench.publish(messages.tip_wrench(self._types, out.stamp, frame, out.force))
        self._pub_wrench_cov.publish(messages.matrix3(self._types, out.covariance,
                                                      MATRIX_LABELS["tip_wrench_covariance"]))

    def _on_target(self, msg: PointStamped) -> None:
        """A ``tip_target``: the tensions that put the tip there (the latest base orientation's gravity) on
        ``tension_command`` and the tip they give on ``tip_pose_command``, with the target's stamp."""
        if not self._active:
            return
        self._command_for(msg)
        self._target_done = time.perf_counter()

    def _command_for(self, msg: PointStamped) -> None:
        sub = self._target_sub                  # latest-wins: of the targets waiting, the newest is solved
        if time.perf_counter() - self._target_done < BACKLOG_GAP:     # (where some can be waiting: BACKLOG_GAP)
            with sub.handle:                    # (the executor's own take; see _drain_tensions)
                while (info := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                    self.commander.counts.add("skipped", self._now())
                    msg = info[0]
        out = self.commander.target_message(msg, self.estimator.latest_gravity(), self._now())
        if out.result is None:
            self._say(out.rejection, f"no tension_command: {out.message}")
            return
        res = out.result
        command, tip = self._encode_command().encode(out.stamp, res.tensions, res.tip, res.tip_orientation)
        self._pub_command.publish(command)
        self._pub_command_tip.publish(tip)

    def _encode_command(self) -> CommandEncoder:
        """The CDR encoder of tension_command and tip_pose_command for the current output frame and cable names
        (made anew when either changes)."""
        key = (self.config.output_frame, tuple(self.config.cable_names or cable_names(self.robot.n_cables)))
        if self._command_encoder is None or self._command_encoder[0] != key:
            self._command_encoder = (key, CommandEncoder(jazzy_typestore(), *key))
        return self._command_encoder[1]

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """``~/reset`` (std_srvs/Trigger): the estimator starts again (:meth:`Estimator.reset`): the
        ``base_orientation`` parameter until the next IMU message, the history cleared; counters are kept."""
        self.estimator.reset()
        self.commander.reset()
        self._waiting = []
        q = ", ".join(f"{v:g}" for v in self.config.base_orientation)
        response.success = True
        response.message = (f"reset: base_orientation ({q}) until the next base_orientation message; the history "
                            f"of tension messages cleared")
        self.get_logger().info(response.message)
        return response

    # ---- diagnostics ---------------------------------------------------------------------
    def diagnostic_status(self) -> DiagnosticStatus:
        """The estimator's status now (what /diagnostics carries): a fixed set of keys.

        OK once the recent window (10 s) is clean; WARN while waiting, when no
        tension message came for more than INPUT_TIMEOUT of steady time
        (``since_last_tensions``; ``input_age``, the node's clock minus the last
        stamp, keeps growing too), on an unstable equilibrium or with recent
        rejections; ERROR when the last tension message had no equilibrium, or the solver failed on it.
        """
        est = self.estimator
        now = self._now()
        window = est.counts.window
        fqn = self.get_fully_qualified_name()      # two robots' estimators: two statuses an aggregator keeps apart
        status = DiagnosticStatus(name=f"{fqn}: estimator", hardware_id=fqn)
        recent = est.counts.recent(now)
        recent_rej = est.rejections.recent(now)
        values: dict[str, str] = {"solver": self.config.solver}
        for key in _COUNTS:
            values[key] = str(est.counts.totals.get(key, 0))
            values[f"{key} per s ({window:g} s)"] = f"{recent.get(key, 0) / window:.3g}"
        for reason in Rejection:
            values[f"rejected {reason.value}"] = str(est.rejections.totals.get(reason.value, 0))
        n_recent = sum(recent_rej.values())
        values[f"rejected ({window:g} s)"] = str(n_recent)
        last = est.last
        age = None
        if last is not None and last.stamp is not None:
            age = (self.get_clock().now().nanoseconds - last.stamp) * 1e-9
        values["input_age"] = "" if age is None else f"{age:.3f}"
        silent = None if self._last_arrival is None else now - self._last_arrival
        values["since_last_tensions"] = "" if silent is None else f"{silent:.3f}"
        for key in ("orientation", "measurement"):    # each input's age apart: a stale IMU shows as one
            seen = self._last_seen.get(key)
            values[f"since_last_{key}"] = "" if seen is None else f"{now - seen:.3f}"
        res = None if last is None else last.result
        for key, value in (("converged", None if res is None else res.converged),
                           ("unstable", None if res is None else res.unstable),
                           ("iterations", None if res is None else res.iterations),
                           ("residual", None if res is None else res.residual),
                           ("solve_time", None if last is None else last.solve_time),
                           ("orientation_age", None if last is None or last.prepared is None
                            else last.prepared.orientation_age)):
            values[key] = "" if value is None else str(value)
        mismatch = self._clock_mismatch()
        if last is None:
            status.level, status.message = DiagnosticStatus.WARN, "waiting for tensions"
        elif last.rejection is Rejection.NO_EQUILIBRIUM:
            status.level, status.message = DiagnosticStatus.ERROR, f"no equilibrium for the last tensions: {last.message}"
        elif last.rejection is Rejection.SOLVER_FAILED:
            status.level = DiagnosticStatus.ERROR
            status.message = f"the solver failed on the last tensions: {last.message}"
        elif mismatch is not None:
            status.level, status.message = DiagnosticStatus.WARN, mismatch
        elif silent is not None and silent > INPUT_TIMEOUT:
            status.level, status.message = DiagnosticStatus.WARN, f"no tensions for {silent:.1f} s" + (
                f"; {n_recent} input(s) rejected in the last {window:g} s ({_by_key(recent_rej)})" if n_recent else "")
        elif res is not None and res.unstable and last.rejection is None:
            status.level = DiagnosticStatus.WARN
            status.message = "converged to an unstable equilibrium: the real robot would not rest there"
        elif last.prepared is not None and last.prepared.orientation_held:
            status.level = DiagnosticStatus.WARN
            status.message = (f"holding the last base_orientation: {last.prepared.orientation_age:.3f} s older than "
                              f"the tensions (max_orientation_age {self.config.max_orientation_age:g} s)")
        elif recent_rej.get(Rejection.ORIENTATION_STALE.value):
            seen = self._last_seen.get("orientation")
            status.level = DiagnosticStatus.WARN
            status.message = (f"base_orientation is stale{'' if seen is None else f' (none for {now - seen:.1f} s)'}: "
                              f"{recent_rej[Rejection.ORIENTATION_STALE.value]} tension message(s) rejected in the "
                              f"last {window:g} s (orientation_timeout hold would keep the last one)")
        elif n_recent:
            status.level = DiagnosticStatus.WARN
            status.message = f"{n_recent} input(s) rejected in the last {window:g} s ({_by_key(recent_rej)})"
        else:
            status.level, status.message = DiagnosticStatus.OK, "converged"
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        return status

    def command_status(self) -> DiagnosticStatus:
        """The tension command's status (the second of /diagnostics): a fixed set of keys. OK until a target
        comes and while the last one is reached; WARN when the last one is unreachable (the closest tip was
        commanded), ill-conditioned or no minimum (its KKT conditions do not hold), or targets were rejected in the
        recent window; ERROR when the last one got no command."""
        cmd = self.commander
        now = self._now()
        window = cmd.counts.window
        fqn = self.get_fully_qualified_name()
        status = DiagnosticStatus(name=f"{fqn}: tension command", hardware_id=fqn)
        values: dict[str, str] = {}
        recent = cmd.counts.recent(now)
        for key in COMMAND_COUNTS:
            values[key] = str(cmd.counts.totals.get(key, 0))
            values[f"{key} per s ({window:g} s)"] = f"{recent.get(key, 0) / window:.3g}"
        for reason in CommandRejection:
            values[f"rejected {reason.value}"] = str(cmd.rejections.totals.get(reason.value, 0))
        recent_rej = cmd.rejections.recent(now)
        n_recent = sum(recent_rej.values())
        values[f"rejected ({window:g} s)"] = str(n_recent)
        last = cmd.last
        res = None if last is None else last.result
        values["reachable"] = "" if res is None else str(res.reachable).lower()
        values["distance"] = "" if res is None else f"{res.distance:.6g}"
        values["largest_compliance"] = "" if res is None else f"{res.largest_compliance:.6g}"
        values["ill_conditioned"] = "" if res is None else str(res.ill_conditioned).lower()
        values["kkt_satisfied"] = "" if res is None or res.kkt is None else str(res.kkt.satisfied).lower()
        values["solve_time"] = "" if res is None else f"{last.solve_time:.6f}"
        if last is None:
            status.level, status.message = DiagnosticStatus.OK, "no target yet"
        elif res is None:
            status.level, status.message = DiagnosticStatus.ERROR, f"the last target got no command: {last.message}"
        elif not res.reachable or res.ill_conditioned or (res.kkt is not None and not res.kkt.satisfied):
            status.level, status.message = DiagnosticStatus.WARN, last.message
        elif n_recent:
            status.level = DiagnosticStatus.WARN
            status.message = f"{n_recent} target(s) rejected in the last {window:g} s ({_by_key(recent_rej)})"
        else:
            status.level, status.message = DiagnosticStatus.OK, "reached"
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        return status

    def _clock_mismatch(self) -> str | None:
        """What to say when, under use_sim_time, the last tension stamp follows the wall clock instead (more
        than CLOCK_MISMATCH from the simulation's clock, and nearer the wall clock); None otherwise."""
        clock = self.get_clock()
        last = self.estimator.last
        if last is None or last.stamp is None or not getattr(clock, "ros_time_is_active", False):
            return None
        sim, wall = clock.now().nanoseconds, time.time_ns()
        off_sim, off_wall = abs(last.stamp - sim) * 1e-9, abs(last.stamp - wall) * 1e-9
        if off_sim <= CLOCK_MISMATCH or off_wall >= off_sim:
            return None
        return (f"cable_tensions are stamped by the wall clock ({last.stamp * 1e-9:.3f} s, {off_wall:.3g} s from it) "
                f"while the node follows /clock (use_sim_time; {sim * 1e-9:.3f} s): stamp them with the "
                f"simulation's clock, or run without use_sim_time")

    def _publish_diagnostics(self) -> None:
        if not self._active:
            return
        t0 = time.perf_counter()
        mismatch = self._clock_mismatch()
        if mismatch is not None:
            self.get_logger().warning(mismatch, throttle_duration_sec=10.0)
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        status = self.diagnostic_status()
        self._sum_stages()
        (totals, count), self._stages = self._stages, ([0.0] * len(_STAGES), 0)
        for name, total in zip(_STAGES, totals):   # mean time per message of each stage since the last diagnostics
            status.values.append(KeyValue(key=f"stage {name} [ms]", value=f"{1e3 * total / count:.4f}" if count else ""))
        status.values.append(KeyValue(key="stage diagnostics [ms]", value=f"{1e3 * self._last_diag_time:.4f}"))
        msg.status = [status, self.command_status()]
        self._pub_diag.publish(msg)
        self._last_diag_time = time.perf_counter() - t0

    def _sum_stages(self) -> None:
        """Add the stage times gathered one by one since into the totals per stage (_stages)."""
        totals, count = self._stages
        rows, self._stage_rows = self._stage_rows, []
        for i, column in enumerate(zip(*rows)):
            totals[i] += sum(column)
        self._stages = (totals, count + len(rows))

    def _warn_if_waiting(self) -> None:
        """Every 5 s of steady time: until the first tension message, "still waiting"; once they came and
        stopped, one warning for the whole silence (the diagnostics keep saying WARN), again after they resume."""
        topic = self.resolve_topic_name("cable_tensions")
        if self._received_since_check:
            self._silence_told = False
        elif self._last_arrival is None:
            self.get_logger().warning(f"still waiting for tensions on {topic}")
        elif not self._silence_told:
            self._silence_told = True
            self.get_logger().warning(f"no tensions on {topic} for {self._now() - self._last_arrival:.1f} s; "
                                      f"the estimates stop until they resume")
        self._received_since_check = False


class SnakeStaticsNode(_EstimatorNode, Node):
    """Live estimator: subscribes ``cable_tensions``, ``base_orientation`` and the ``measured_*`` topics.

    Keyword arguments go to :class:`rclpy.node.Node` (``context``,
    ``parameter_overrides``, ...), so tests can run it on their own context.
    """

    def __init__(self, **kwargs: Any) -> None:
        Node.__init__(self, NODE_NAME, **kwargs)
        self._declare_executor()
        self._set_up()
        self._active = True


class ManagedSnakeStaticsNode(_EstimatorNode, LifecycleNode):
    """The estimator as a managed (lifecycle) node: ``snake_statics_managed_node``.

    configure reads the parameters and creates the estimator and every topic (a bad parameter fails the
    transition, with the reason logged); activate starts processing inputs; deactivate stops (inputs are
    dropped, nothing is published); cleanup destroys the topics; shutdown does too and ends the process's
    spin. Parameters are declared at the first configure and kept.
    """

    def __init__(self, **kwargs: Any) -> None:
        LifecycleNode.__init__(self, NODE_NAME, **kwargs)
        self._declare_executor()
        self.finalized = False
        service = self._service_change_state           # (rclpy's, not public API: tests/test_node_edges.py)
        service.callback = self._checked_change_state(service.callback)

    def _checked_change_state(self, handle: Callable[[Any, Any], Any]) -> Callable[[Any, Any], Any]:
        """The ``change_state`` service's callback ``handle`` with the requested transition checked first.

        rclpy 7.1.6 lets "Transition is not registered" (a transition id the current state does not have:
        activate while unconfigured, configure twice) escape the service callback, and the spinning process
        dies; lifecycle managers send ids. Such a request is answered ``success=False`` with a warning, as
        rclpy answers a label it does not know, and the node stays in its state.
        """
        def callback(request: Any, response: Any) -> Any:
            state = self._state_machine.current_state[1]
            available = self._state_machine.available_transitions      # (id, label, start, ..., goal, ...)
            wanted = request.transition
            if not wanted.label and wanted.id not in {t[0] for t in available}:
                offered = ", ".join(f"{t[0]} ({t[1]})" for t in available) or "none"
                self.get_logger().warning(f"change_state: transition {wanted.id} is not available in state "
                                          f"'{state}' (available: {offered}); refused")
                response.success = False
                return response
            try:
                return handle(request, response)
            except RuntimeError as err:                 # rclpy's RCLError: refused by the state machine itself
                self.get_logger().warning(f"change_state: transition {wanted.id or wanted.label!r} refused in "
                                          f"state '{state}': {' '.join(str(err).split())}")
                response.success = False
                return response
        return callback

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            self._set_up()
        except (SnakeStaticsError, rclpy.exceptions.ParameterException) as err:
            self.get_logger().error(f"configure failed: {' '.join(str(err).split())}")
            self._tear_down()
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._active = True
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._active = False
        self._waiting = []
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._tear_down()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._tear_down()
        self.finalized = True
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._tear_down()
        return TransitionCallbackReturn.SUCCESS


def _by_key(counts: dict[str, int]) -> str:
    """Recent rejections by key, the most frequent first, for a status message: '3 x tensions_not_finite, ...'."""
    return ", ".join(f"{n} x {key}" for key, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])) if n)


def _events_executor() -> Any:
    """rclpy's EventsExecutor factory, or None where this rclpy has none."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        return None
    return EventsExecutor


def spin(node: _EstimatorNode) -> None:
    """Spin ``node`` until its context shuts down (or a managed node is shut down), with the executor its
    ``executor`` parameter names.

    Both executors are spun with ``spin_once``: with the EventsExecutor's ``spin`` (rclpy 7.1.6) the node
    took no message, and the process's other Python threads did not run; ``spin_once`` has neither
    problem (tests/test_node.py runs the node's process with both executors).
    """
    make = SingleThreadedExecutor if node.executor_kind == "single_threaded" else _events_executor()
    executor = make(context=node.context)
    executor.add_node(node)
    try:
        while node.context.ok() and not getattr(node, "finalized", False):
            executor.spin_once(timeout_sec=0.5)
    finally:
        executor.shutdown()


def _namespace_proof(argv: list[str], directory: str) -> list[str]:
    """``argv`` with every parameter file read by the validating reader, and those holding a section keyed by
    the node's plain name (``snake_statics`` or ``/snake_statics``) replaced by a copy in ``directory`` whose
    key is ``/**/snake_statics``: rcl matches a plain key to ``/snake_statics`` only, and the node under a
    namespace would start without its robot. Other sections are copied as they are."""
    out = list(argv)
    for i, arg in enumerate(argv):
        if arg == "--params-file" and i + 1 < len(argv):
            at, path, spelling = i + 1, argv[i + 1], "{}"
        elif arg.startswith("--params-file:="):
            at, path, spelling = i, arg.split(":=", 1)[1], "--params-file:={}"
        else:
            continue
        doc = read_parameter_document(path)    # the command line's validating reader: duplicate keys, bad YAML
        plain = [key for key in doc if str(key).strip("/") == DEFAULT_NODE_NAME]
        if not plain:
            continue
        moved = {(f"/**/{DEFAULT_NODE_NAME}" if key in plain else key): body for key, body in doc.items()}
        copy = FilePath(directory) / f"{len(os.listdir(directory))}_{FilePath(path).name}"
        copy.write_text(yaml.safe_dump(moved, sort_keys=False), encoding="utf-8")
        out[at] = spelling.format(copy)
    return out


def _init_quietly(argv: list[str]) -> None:
    """rclpy.init with rcl's own log lines held back: on a failure the error line says it all (rcl would print
    its own lines first); on success they are passed on as they were."""
    sys.stderr.flush()
    saved = os.dup(2)
    held = tempfile.TemporaryFile()
    os.dup2(held.fileno(), 2)
    ok = False
    try:
        rclpy.init(args=argv)
        ok = True
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        if ok:
            held.seek(0)
            sys.stderr.write(held.read().decode(errors="replace"))
            sys.stderr.flush()
        held.close()


def main(args: list[str] | None = None, *, managed: bool = False) -> int:
    """Entry point of ``snake_statics_node`` (``ros2 run snake_statics_ros snake_statics_node``).

    A failure at start-up (a missing or malformed parameter file, an invalid
    parameter) is one ``error:`` line and exit status 1. Every parameter file is read first by the
    command line's validating reader, which refuses what rcl would take silently (a key given twice:
    rcl keeps the last).
    """
    node = None
    try:
        with tempfile.TemporaryDirectory(prefix="snake_statics_params_") as directory:
            argv = _namespace_proof(sys.argv if args is None else args, directory)
            _init_quietly(argv)                # rcl reads the parameter files here: the copies may go after
        node = ManagedSnakeStaticsNode() if managed else SnakeStaticsNode()
        # What exists now (modules, the warmed-up pipeline) lives as long as the process: frozen, the
        # collector no longer walks it. On 5000 messages through the estimator: 42 ms of collections,
        # one of them a 19 ms full pass over ~8e4 objects, without; 3 ms and no full pass with.
        gc.freeze()
        if sigint_received():                  # a Ctrl-C before rclpy's handler was in place, whose
            raise KeyboardInterrupt            # KeyboardInterrupt Python discarded (raised in a finalizer)
        spin(node)
    except SnakeStaticsError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except rclpy.exceptions.ParameterException as err:
        print(f"error: parameter: {' '.join(str(err).split())}", file=sys.stderr)
        return 1
    except (RuntimeError, ValueError, TypeError, ImportError) as err:   # rcl's own errors (e.g. the params file)
        if interrupted(err):                           # a Ctrl-C that a C extension turned into another error
            return 0
        print(f"error: {' '.join(str(err).split()) or type(err).__name__}", file=sys.stderr)
        return 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
