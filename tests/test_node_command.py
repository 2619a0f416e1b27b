"""The node's tension command, in-process with real publishers and subscriptions (no launch): a ``tip_target`` in,
``tension_command`` and ``tip_pose_command`` out, checked against the core's inverse and forward solve."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from builtin_interfaces.msg import Time  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import PointStamped, PoseStamped  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import Imu, JointState  # noqa: E402

from snake_statics_core import solve_batch  # noqa: E402
from snake_statics_core.analysis.inverse import InverseOptions, inverse_problem, solve_inverse  # noqa: E402
from snake_statics_core.errors import CommandRejection  # noqa: E402
from snake_statics_core.io import load_robot_params  # noqa: E402
from snake_statics_core.model.loads import base_gravity  # noqa: E402
from snake_statics_ros.node import SnakeStaticsNode  # noqa: E402

from .conftest import CEILING, config  # noqa: E402
from .ros_harness import Harness, WaitingSubscription, non_finite_fields, overrides_from_file  # noqa: E402

ROBOT = config("experiment_12link")
TARGET = (-0.082, 0.0, 0.1292)           # held by 11.70 N in total, ground-mounted (tests/test_inverse.py)
FOLD_TARGET = (-0.06, 0.02, 0.13)        # the two-segment robot's answer there is next to a fold (test_inverse.py)


def target_msg(p, sec=10, nanosec=0, frame="base_link"):
    msg = PointStamped()
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in p)
    return msg


def _harness(**extra):
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT, **extra))
    h.command = h.record(JointState, "tension_command")
    h.command_tip = h.record(PoseStamped, "tip_pose_command")
    h.diag = h.record(DiagnosticArray, "/diagnostics")
    h.pub_target = h.publisher(PointStamped, "tip_target")
    h.pub_q = h.publisher(Imu, "base_orientation")
    h.wait_for_subscribers("tip_target")
    h.wait_for_subscribers("base_orientation")
    assert h.spin_until(lambda: h.node.count_subscribers("tension_command") and
                        h.node.count_subscribers("tip_pose_command"))
    return h


@pytest.fixture()
def harness():
    h = _harness()
    yield h
    h.close()


def _send(h, msg, expect=1):
    n0 = len(h.command)
    h.pub_target.publish(msg)
    if expect:
        assert h.spin_until(lambda: len(h.command) >= n0 + expect and len(h.command_tip) >= n0 + expect, timeout=10.0)
    return n0


def test_a_target_gives_the_inverses_tensions_and_tip_with_its_stamp(harness):
    h = harness
    _send(h, target_msg(TARGET, sec=7, nanosec=123))
    params = load_robot_params(ROBOT)
    want = solve_inverse(inverse_problem(params), TARGET)
    cmd, tip = h.command[-1], h.command_tip[-1]
    assert list(cmd.name) == ["cable_1", "cable_2", "cable_3", "cable_4"]
    np.testing.assert_allclose(cmd.effort, want.tensions, rtol=0, atol=1e-9)
    np.testing.assert_allclose([tip.pose.position.x, tip.pose.position.y, tip.pose.position.z], TARGET, atol=1e-9)
    for msg in (cmd, tip):
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 123)
        assert msg.header.frame_id == "base_link"
        assert non_finite_fields(msg) == []
    forward = solve_batch(params, np.array([cmd.effort]), base_gravity(params, np.array([[0.0, 0.0, 0.0, 1.0]])))
    np.testing.assert_allclose(forward.tips[0], TARGET, atol=1e-6)       # the command's own equilibrium
    status = h.node.command_status()
    values = {kv.key: kv.value for kv in status.values}
    assert status.level == DiagnosticStatus.OK and values["reachable"] == "true" and values["commanded"] == "1"
    assert values["ill_conditioned"] == "false" and values["kkt_satisfied"] == "true" and values["not_minimum"] == "0"


def test_waiting_targets_are_looked_for_only_where_some_can_wait(harness, monkeypatch):
    """As for the tensions (tests/test_node.py): after an idle moment a target is solved without a take for
    waiting ones; right after a callback every waiting one is taken and the newest is commanded."""
    from snake_statics_ros import node as node_module
    h = harness
    node = h.node
    sub = WaitingSubscription(node._target_sub, [target_msg(TARGET, sec=21), target_msg(TARGET, sec=22)])
    monkeypatch.setattr(node, "_target_sub", sub)
    node._target_done = time.perf_counter() - 1.0
    node._on_target(target_msg(TARGET, sec=20))
    assert sub.takes == 0 and node.commander.counts.totals.get("skipped", 0) == 0
    assert h.spin_until(lambda: any(m.header.stamp.sec == 20 for m in h.command))
    monkeypatch.setattr(node_module, "BACKLOG_GAP", math.inf)
    node._on_target(target_msg(TARGET, sec=20, nanosec=5))
    assert sub.takes == 3 and node.commander.counts.totals["skipped"] == 2
    assert h.spin_until(lambda: any(m.header.stamp.sec == 22 for m in h.command))
    assert not any(m.header.stamp.sec == 21 for m in h.command)


def test_the_latest_base_orientation_is_used(harness):
    h = harness
    h.pub_q.publish(Imu(header=target_msg(TARGET, sec=5).header, orientation=Imu().orientation.__class__(
        x=CEILING[0], y=CEILING[1], z=CEILING[2], w=CEILING[3])))
    assert h.spin_until(lambda: h.node.counters["orientations"] == 1)
    params = load_robot_params(ROBOT)
    prob = inverse_problem(params, CEILING)
    target = solve_batch(params, np.array([[1.0, 2.0, 0.5, 1.5]]), prob.gravity[None]).tips[0]   # reached by construction
    _send(h, target_msg(target, sec=9))
    want = solve_inverse(prob, target)
    np.testing.assert_allclose(h.command[-1].effort, want.tensions, rtol=0, atol=1e-8)
    forward = solve_batch(params, np.array([h.command[-1].effort]), prob.gravity[None])
    np.testing.assert_allclose(forward.tips[0], target, atol=1e-6)


def test_an_unreachable_target_commands_the_closest_tip_and_says_so(harness):
    h = harness
    _send(h, target_msg((0.3, 0.0, 0.1)))
    p = h.command_tip[-1].pose.position
    assert math.dist((p.x, p.y, p.z), (0.3, 0.0, 0.1)) > 0.1
    status = h.node.command_status()
    values = {kv.key: kv.value for kv in status.values}
    assert status.level == DiagnosticStatus.WARN and "unreachable" in status.message
    assert values["reachable"] == "false" and values["unreachable"] == "1"
    assert h.spin_until(lambda: any(len(d.status) == 2 and d.status[1].level == DiagnosticStatus.WARN for d in h.diag),
                        timeout=5.0)


def test_an_ill_conditioned_answer_is_commanded_and_the_status_warns():
    """The two-segment robot's target next to a fold (tests/test_inverse.py): commanded, WARN, saying why."""
    h = Harness(SnakeStaticsNode, overrides_from_file(config("two_segment_12link")))
    try:
        h.command = h.record(JointState, "tension_command")
        h.command_tip = h.record(PoseStamped, "tip_pose_command")
        h.pub_target = h.publisher(PointStamped, "tip_target")
        h.wait_for_subscribers("tip_target")
        assert h.spin_until(lambda: h.node.count_subscribers("tension_command") and
                            h.node.count_subscribers("tip_pose_command"))
        _send(h, target_msg(FOLD_TARGET))
        status = h.node.command_status()
        values = {kv.key: kv.value for kv in status.values}
        assert values["reachable"] == "true" and values["ill_conditioned"] == "true"
        assert status.level == DiagnosticStatus.WARN and "ill-conditioned" in status.message
        # its descent ends at the edge of a branch (tests/test_inverse_two_segment.py): no minimum, and said so
        assert values["kkt_satisfied"] == "false" and values["not_minimum"] == "1"
        assert "not a minimum (the KKT conditions do not hold" in status.message
    finally:
        h.close()


@pytest.mark.parametrize("msg,reason", [
    (target_msg(TARGET, frame="world"), CommandRejection.TARGET_FRAME),
    (target_msg(TARGET, sec=0), CommandRejection.TARGET_STAMP),
    (target_msg((math.nan, 0.0, 0.1)), CommandRejection.TARGET_VALUES),
    (target_msg((5000.0, 0.0, 0.1)), CommandRejection.TARGET_VALUES),
])
def test_bad_targets_are_refused_like_a_measured_pose(harness, msg, reason):
    h = harness
    h.pub_target.publish(msg)
    assert h.spin_until(lambda: h.node.commander.rejections.totals.get(reason.value) == 1, timeout=5.0)
    assert h.command == []
    assert h.node.command_status().level == DiagnosticStatus.ERROR
    _send(h, target_msg(TARGET, sec=11))                       # still alive
    assert h.node.command_status().level == DiagnosticStatus.WARN     # the rejection is recent


def test_the_command_parameters_apply_at_run_time(harness):
    h = harness
    assert h.node.set_parameters([Parameter("command_tension_range", value=[0.5, 50.0])])[0].successful
    _send(h, target_msg(TARGET, sec=12))
    assert min(h.command[-1].effort) >= 0.5 - 1e-12
    params = load_robot_params(ROBOT)
    want = solve_inverse(inverse_problem(params, None, InverseOptions(tension_range=(0.5, 50.0))), TARGET)
    np.testing.assert_allclose(h.command[-1].effort, want.tensions, rtol=0, atol=1e-8)
    assert h.node.set_parameters([Parameter("command_max_compliance", value=0.3)])[0].successful
    _send(h, target_msg(TARGET, sec=13))
    assert h.node.commander.last.result.largest_compliance <= 0.3 * 1.01
    assert not h.node.set_parameters([Parameter("command_tension_range", value=[2.0, 1.0])])[0].successful
    assert not h.node.set_parameters([Parameter("command_max_compliance", value=-1.0)])[0].successful


def test_with_joint_friction_every_target_is_refused_saying_why():
    h = _harness(joint_friction=2e-3)
    try:
        h.pub_target.publish(target_msg(TARGET))
        key = CommandRejection.TARGET_UNDEFINED.value
        assert h.spin_until(lambda: h.node.commander.rejections.totals.get(key) == 1, timeout=5.0)
        assert "joint_friction" in h.node.commander.last.message and h.command == []
    finally:
        h.close()
