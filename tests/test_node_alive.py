"""No input kills the node: every rejection case of docs/CONVENTIONS.md at its edges, on every input topic,
and run-time parameters at the edges of their types, sent to the node in its own process over DDS.

Stamps at the int32 and uint32 limits (and nanosec at 1e9), every float field at +-1e308, NaN and infinity,
empty and huge arrays, names missing, repeated or unknown, frames not the node's, covariances that overflow,
measured angles by the joint limits (the force fit's trial equilibria), targets beyond reach. The node must
stay up, keep answering a good message, print no traceback and end with status 0 on SIGINT. Delivery over
DDS is not counted: the test asserts that the node lives and answers, not how many messages it saw.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")

from builtin_interfaces.msg import Time  # noqa: E402
from geometry_msgs.msg import PointStamped, PoseStamped  # noqa: E402
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from sensor_msgs.msg import Imu, JointState  # noqa: E402

from .conftest import config  # noqa: E402
from .ros_harness import Harness, next_domain_id  # noqa: E402

ROBOT = config("experiment_12link")
BIG = 1e308
INT32_MAX, INT32_MIN, UINT32_MAX = 2**31 - 1, -2**31, 2**32 - 1
EDGE_STAMPS = [(INT32_MAX, UINT32_MAX), (INT32_MAX, 999_999_999), (INT32_MIN, 0), (0, 0), (-1, UINT32_MAX),
               (1, 1_000_000_000), (1, UINT32_MAX)]
EDGE_FLOATS = [BIG, -BIG, math.nan, math.inf, -math.inf, 5e-324, -0.0]


def _stamp(sec: int, nanosec: int) -> Time:
    return Time(sec=sec, nanosec=nanosec)


def tensions(effort, sec=10, nanosec=0, names=None) -> JointState:
    msg = JointState()
    msg.header.stamp = _stamp(sec, nanosec)
    msg.name = [f"cable_{j + 1}" for j in range(len(effort))] if names is None else names
    msg.effort = [float(v) for v in effort]
    return msg


def imu(q, cov=None, sec=10, nanosec=0) -> Imu:
    msg = Imu()
    msg.header.stamp = _stamp(sec, nanosec)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = (float(v) for v in q)
    if cov is not None:
        msg.orientation_covariance = [float(v) for v in cov]
    return msg


def tip(p, frame="base_link", sec=10, nanosec=0) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp = _stamp(sec, nanosec)
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in p)
    msg.pose.orientation.w = 1.0
    return msg


def angles(values, names=None, sec=10, nanosec=0) -> JointState:
    msg = JointState()
    msg.header.stamp = _stamp(sec, nanosec)
    msg.name = [f"joint_{k + 1}" for k in range(len(values))] if names is None else names
    msg.position = [float(v) for v in values]
    return msg


def target(p, frame="base_link", sec=10, nanosec=0) -> PointStamped:
    msg = PointStamped()
    msg.header.stamp = _stamp(sec, nanosec)
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in p)
    return msg


def hostile_messages():
    """(topic, message) of every rejection case at its edges (the good ones around them keep the node busy)."""
    good = [0.98, 0.98, 0.98, 1.96]
    out = []
    for sec, ns in EDGE_STAMPS:                                        # tensions_stamp / duplicate_stamp
        out += [("cable_tensions", tensions(good, sec, ns)), ("base_orientation", imu([0, 0, 0, 1], sec=sec, nanosec=ns)),
                ("measured_tip_pose", tip([0.0, -0.1, 0.08], sec=sec, nanosec=ns)),
                ("measured_joint_states", angles([0.3] * 11, sec=sec, nanosec=ns)),
                ("tip_target", target([-0.08, 0.0, 0.13], sec=sec, nanosec=ns))]
    for v in EDGE_FLOATS:                                               # every float field at its edges
        out += [("cable_tensions", tensions([v] * 4, sec=11)), ("cable_tensions", tensions([1.0, v, 1.0, 1.0], sec=12)),
                ("base_orientation", imu([v, 0, 0, 1])), ("base_orientation", imu([v, v, v, v])),
                ("base_orientation", imu([0, 0, 0, 1], cov=[v, 0, 0, 0, v, 0, 0, 0, v])),
                ("base_orientation", imu([0, 0, 0, 1], cov=[1e-4, v, 0, 0, 1e-4, 0, 0, 0, 1e-4])),
                ("measured_tip_pose", tip([v, 0.0, 0.1])), ("measured_tip_pose", tip([v, v, v])),
                ("measured_joint_states", angles([v] * 11)), ("measured_joint_states", angles([0.1] * 10 + [v])),
                ("tip_target", target([v, 0.0, 0.1])), ("tip_target", target([v, v, v]))]
    out += [
        ("cable_tensions", tensions([])), ("cable_tensions", tensions([1.0] * 3)), ("cable_tensions", tensions([1.0] * 5)),
        ("cable_tensions", tensions([1.0] * 100_000)), ("cable_tensions", tensions([1.0] * 4, names=[])),
        ("cable_tensions", tensions([1.0] * 4, names=["cable_1"] * 4)),
        ("cable_tensions", tensions([1.0] * 4, names=["a", "b", "c", "d"])),
        ("cable_tensions", tensions([1.0] * 4, names=["cable_1", "cable_2"])),
        ("cable_tensions", tensions([-1.0, 1.0, 1.0, 1.0])), ("cable_tensions", tensions([1e6, 1.0, 1.0, 1.0])),
        ("cable_tensions", tensions([0.0] * 4, sec=13)),                 # no tension: the shape is gravity's
        ("cable_tensions", tensions([1e5] * 4, sec=14)),                 # the physical range's edge
        ("base_orientation", imu([0, 0, 0, 0])), ("base_orientation", imu([0, 0, 0, 1], cov=[-1.0] + [0.0] * 8)),
        ("base_orientation", imu([0, 0, 0, 1], cov=[-1.0] * 9)), ("base_orientation", imu([0, 0, 0, 2.0])),
        ("measured_tip_pose", tip([0.0, -0.1, 0.08], frame="tracker")), ("measured_tip_pose", tip([0.0, -0.1, 0.08], frame="")),
        ("measured_tip_pose", tip([1e4, 0.0, 0.0])),
        ("measured_joint_states", angles([])), ("measured_joint_states", angles([1.0] * 100_000)),
        ("measured_joint_states", angles([1.45, 1.5] * 5 + [1.5])),     # by the limits: the fit's trial equilibria
        ("measured_joint_states", angles([0.1] * 11, names=["joint_1"] * 11)),
        ("measured_joint_states", angles([0.1] * 3, names=["joint_99", "x", ""])),
        ("measured_joint_states", angles([0.1] * 11, names=[])),
        ("tip_target", target([0.0, 0.0, 0.0])), ("tip_target", target([10.0, 10.0, 10.0])),
        ("tip_target", target([-0.08, 0.0, 0.13], frame="world")),
    ]
    return out


def _set(h, client, name: str, kind: int, value) -> None:
    v = ParameterValue(type=kind)
    field = {ParameterType.PARAMETER_DOUBLE: "double_value", ParameterType.PARAMETER_INTEGER: "integer_value",
             ParameterType.PARAMETER_STRING: "string_value", ParameterType.PARAMETER_BOOL: "bool_value",
             ParameterType.PARAMETER_DOUBLE_ARRAY: "double_array_value"}[kind]
    setattr(v, field, value)
    future = client.call_async(SetParameters.Request(parameters=[ParameterMsg(name=name, value=v)]))
    h.spin_until(future.done, timeout=5.0)


def test_no_input_and_no_parameter_at_its_edge_kills_the_node():
    exe = Path(sys.executable).parent / "snake_statics_node"
    domain = next_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    proc = subprocess.Popen([str(exe), "--ros-args", "--params-file", str(ROBOT), "-p", "measured_tip_sigma:=0.001",
                             "-p", "measured_theta_sigma:=0.01"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    h = Harness(None, [], domain_id=domain)
    status = None
    try:
        poses = h.record(PoseStamped, "tip_pose")
        pubs = {topic: h.publisher(kind, topic) for topic, kind in (
            ("cable_tensions", JointState), ("base_orientation", Imu), ("measured_tip_pose", PoseStamped),
            ("measured_joint_states", JointState), ("tip_target", PointStamped))}
        assert h.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()), timeout=30.0), \
            "the node did not come up"
        client = h.peer.create_client(SetParameters, "/snake_statics/set_parameters")
        assert client.wait_for_service(timeout_sec=10.0)
        for round_ in range(2):                          # twice: one lost over best-effort DDS is sent again
            for i, (topic, msg) in enumerate(hostile_messages()):
                pubs[topic].publish(msg)
                if i % 8 == 0:
                    h.spin_for(0.02)
                    assert proc.poll() is None, f"the node exited after {topic}: {proc.stdout.read()[-3000:]}"
        doubles = ("tolerance", "max_orientation_age", "tension_stddev", "measured_tip_sigma", "measured_theta_sigma",
                   "max_measurement_age", "marker_rate", "compliance_rate", "command_max_compliance")
        for name in doubles:
            for value in (BIG, -BIG, math.nan, math.inf, 5e-324):
                _set(h, client, name, ParameterType.PARAMETER_DOUBLE, value)
        for value in (2**63 - 1, -2**63, 0):
            _set(h, client, "max_iterations", ParameterType.PARAMETER_INTEGER, value)
        for value in ([BIG, 0.0, 0.0, 1.0], [math.nan] * 4, [], [0.0] * 4, [1.0] * 100):
            _set(h, client, "base_orientation", ParameterType.PARAMETER_DOUBLE_ARRAY, value)
            _set(h, client, "command_tension_range", ParameterType.PARAMETER_DOUBLE_ARRAY, value)
        _set(h, client, "solver", ParameterType.PARAMETER_STRING, "x" * 100_000)
        _set(h, client, "base_frame", ParameterType.PARAMETER_STRING, "\x01")
        assert proc.poll() is None, proc.stdout.read()[-3000:]
        # alive and still answering: a good message at a new stamp gets its tip pose
        deadline, i = time.monotonic() + 30.0, 0
        while time.monotonic() < deadline:
            i += 1
            pubs["base_orientation"].publish(imu([0, 0, 0, 1], sec=3000, nanosec=i))   # (age 0: any max age)
            pubs["cable_tensions"].publish(tensions([0.98, 0.98, 0.98, 1.96], sec=3000, nanosec=i))
            if h.spin_until(lambda: any(p.header.stamp.sec == 3000 for p in poses), timeout=0.3):
                break
        assert any(p.header.stamp.sec == 3000 for p in poses), "the node no longer answers a good message"
        assert proc.poll() is None
    finally:
        h.close()
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                status = proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()
        else:
            status = proc.returncode
    out = proc.stdout.read()
    assert status == 0, out[-3000:]
    assert "Traceback" not in out, out[-3000:]
