"""The estimator node, in-process, with real publishers and subscriptions (no launch)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from builtin_interfaces.msg import Time  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped  # noqa: E402
from nav_msgs.msg import Path as PathMsg  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import Imu, JointState  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from snake_statics_core import make_load, solve, tip_pose  # noqa: E402
from snake_statics_core.errors import Rejection, SnakeStaticsError  # noqa: E402
from snake_statics_core.io import load_robot_params  # noqa: E402
from snake_statics_ros.node import SnakeStaticsNode  # noqa: E402

from .conftest import CEILING, config  # noqa: E402
from .ros_harness import Harness, WaitingSubscription, next_domain_id, non_finite_fields, overrides_from_file  # noqa: E402

ROBOT = config("experiment_12link")
T1 = [0.98, 0.98, 0.98, 1.96]            # Table 3, experiment 1


def tensions_msg(tensions, sec=10, nanosec=500, names=True):
    msg = JointState()
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    msg.name = [f"cable_{j + 1}" for j in range(len(tensions))] if names else []
    msg.effort = [float(t) for t in tensions]
    return msg


def imu_msg(q, sec=10, nanosec=0, cov=None):
    msg = Imu()
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = (float(v) for v in q)
    if cov is not None:
        msg.orientation_covariance = [float(v) for v in np.asarray(cov).reshape(9)]
    return msg


@pytest.fixture()
def harness():
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT))
    h.outputs = {
        "joint_states": h.record(JointState, "joint_states"),
        "tip_pose": h.record(PoseStamped, "tip_pose"),
        "backbone": h.record(PathMsg, "backbone"),
        "cov": h.record(PoseWithCovarianceStamped, "tip_pose_with_covariance"),
        "markers": h.record(MarkerArray, "markers"),
    }
    h.diag = h.record(DiagnosticArray, "/diagnostics")
    h.pub_t = h.publisher(JointState, "cable_tensions")
    h.pub_q = h.publisher(Imu, "base_orientation")
    h.wait_for_subscribers("cable_tensions")
    h.wait_for_subscribers("base_orientation")
    assert h.spin_until(lambda: all(h.node.count_subscribers(t) for t in
                                    ("joint_states", "tip_pose", "backbone", "tip_pose_with_covariance")))
    yield h
    h.close()


def _send(h, msg, expect=1):
    n0 = len(h.outputs["tip_pose"])
    h.pub_t.publish(msg)
    if expect:
        h.spin_until(lambda: len(h.outputs["tip_pose"]) >= n0 + expect, timeout=3.0)
    else:
        h.spin_for(0.5)
    return len(h.outputs["tip_pose"]) - n0


def test_outputs_equal_the_core_solution_with_the_input_stamp(harness):
    h = harness
    assert _send(h, tensions_msg(T1, sec=7, nanosec=123)) == 1
    assert h.spin_until(lambda: all(len(v) for k, v in h.outputs.items()))
    params = load_robot_params(ROBOT)
    res = solve(params, make_load(params, T1))
    tip, quat = tip_pose(params, res.theta)
    js = h.outputs["joint_states"][-1]
    assert list(js.name) == [f"joint_{k}" for k in range(1, 12)]
    np.testing.assert_allclose(js.position, res.theta, atol=1e-10)
    p = h.outputs["tip_pose"][-1]
    got = [p.pose.position.x, p.pose.position.y, p.pose.position.z]
    np.testing.assert_allclose(got, tip, atol=1e-12)
    np.testing.assert_allclose(np.array(got) * 1000, [0.0, -106.23, 86.79], atol=0.006)  # Table 3, G-M Est.1
    o = p.pose.orientation
    np.testing.assert_allclose([o.x, o.y, o.z, o.w], quat, atol=1e-12)
    assert non_finite_fields(h.outputs["markers"][-1]) == []
    for msg in (js, p, h.outputs["backbone"][-1], h.outputs["cov"][-1]):
        assert non_finite_fields(msg) == []              # consumers (RViz) reject a message holding a NaN
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 123)
        assert msg.header.frame_id == "base_link"
    path = h.outputs["backbone"][-1]
    assert len(path.poses) == 14
    np.testing.assert_allclose([path.poses[-1].pose.position.y], [tip[1]], atol=1e-12)
    cov = np.array(h.outputs["cov"][-1].pose.covariance).reshape(6, 6)
    assert np.all(np.linalg.eigvalsh(cov) > -1e-15) and cov[1, 1] > 0
    assert len(h.outputs["markers"][-1].markers) == 12


def test_imu_orientation_is_used_and_names_order_the_tensions(harness):
    h = harness
    h.pub_q.publish(imu_msg(CEILING, sec=9, nanosec=800_000_000))
    h.spin_for(0.2)
    msg = tensions_msg([1.96, 0.98, 0.98, 0.98], sec=10)
    msg.name = ["cable_4", "cable_2", "cable_3", "cable_1"]    # effort follows the names
    assert _send(h, msg) == 1
    p = h.outputs["tip_pose"][-1].pose.position
    np.testing.assert_allclose(np.array([p.x, p.y, p.z]) * 1000, [0.0, -35.87, 155.18], atol=0.006)  # Table 3, C-M Est.1


def test_a_drivers_joint_state_with_its_own_names_is_read_by_cable_names():
    """ros2_control's joint_state_broadcaster fills position, velocity and effort and names every joint it has."""
    names = ["motor_d", "motor_b", "motor_c", "motor_a"]
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT, cable_names=["motor_a", "motor_b", "motor_c", "motor_d"]))
    try:
        tip = h.record(PoseStamped, "tip_pose")
        pub = h.publisher(JointState, "cable_tensions")
        h.wait_for_subscribers("cable_tensions")
        assert h.spin_until(lambda: h.node.count_subscribers("tip_pose") > 0)
        msg = tensions_msg([1.96, 0.98, 0.98, 0.98, 7.0], sec=10)
        msg.name = names + ["gripper"]                    # a joint that is not a cable: not read
        msg.position, msg.velocity = [0.1, 0.2, 0.3, 0.4, 0.5], [0.0, 0.01, 0.02, 0.03, 0.04]
        pub.publish(msg)
        assert h.spin_until(lambda: len(tip) >= 1, timeout=5.0)
        p = tip[-1].pose.position
        np.testing.assert_allclose(np.array([p.x, p.y, p.z]) * 1000, [0.0, -106.23, 86.79], atol=0.006)  # Table 3, G-M Est.1
        missing = tensions_msg([0.98, 0.98, 0.98], sec=11)
        missing.name = names[:3]                          # motor_a is configured, and absent
        pub.publish(missing)
        assert h.spin_until(lambda: h.node.rejected == {Rejection.TENSIONS_NAME_MISSING: 1}, timeout=5.0)
        assert h.node.get_parameter("cable_names").value == ["motor_a", "motor_b", "motor_c", "motor_d"]
    finally:
        h.close()


def test_cable_names_of_the_wrong_count_are_a_clear_error():
    with pytest.raises(SnakeStaticsError, match="cable_names must name the robot's 4 cables"):
        Harness(SnakeStaticsNode, overrides_from_file(ROBOT, cable_names=["a", "b", "c"])).close()


@pytest.mark.parametrize("mutate,reason", [
    (lambda m: setattr(m, "effort", [1.0, 1.0, 1.0]) or setattr(m, "name", []), Rejection.TENSIONS_COUNT),
    (lambda m: setattr(m, "effort", [1.0, 1.0, 1.0]) or setattr(m, "name", ["cable_1", "cable_2", "cable_3"]),
     Rejection.TENSIONS_NAME_MISSING),
    (lambda m: setattr(m, "name", ["cable_1", "cable_2", "cable_3", "rope"]), Rejection.TENSIONS_NAME_MISSING),
    (lambda m: setattr(m, "name", ["cable_1", "cable_2", "cable_3", "cable_3"]), Rejection.TENSIONS_NAMES),
    (lambda m: setattr(m, "name", ["cable_1", "cable_2", "cable_3"]), Rejection.TENSIONS_FIELDS),
    (lambda m: setattr(m, "effort", [1.0, math.nan, 1.0, 2.0]), Rejection.TENSIONS_NOT_FINITE),
    (lambda m: setattr(m, "effort", [1.0, math.inf, 1.0, 2.0]), Rejection.TENSIONS_NOT_FINITE),
    (lambda m: setattr(m, "effort", [1.0, -1.0, 1.0, 2.0]), Rejection.TENSIONS_NEGATIVE),
    (lambda m: setattr(m.header, "stamp", Time(sec=0, nanosec=0)), Rejection.TENSIONS_STAMP),
    (lambda m: setattr(m.header, "stamp", Time(sec=-3, nanosec=0)), Rejection.TENSIONS_STAMP),
])
def test_bad_tensions_are_rejected_and_the_node_keeps_running(harness, mutate, reason):
    h = harness
    assert _send(h, tensions_msg(T1, sec=9)) == 1
    good = h.outputs["tip_pose"][-1]
    bad = tensions_msg(T1)
    mutate(bad)
    assert _send(h, bad, expect=0) == 0
    assert h.node.rejected == {reason: 1}
    status = h.node.diagnostic_status()
    assert status.level == DiagnosticStatus.WARN
    assert _send(h, tensions_msg(T1, sec=11)) == 1           # still alive, and the bad input changed nothing
    again = h.outputs["tip_pose"][-1]
    xyz = lambda m: [m.pose.position.x, m.pose.position.y, m.pose.position.z]          # noqa: E731
    np.testing.assert_allclose(xyz(again), xyz(good), atol=1e-14)                     # to rounding (warm start)
    assert again.header.stamp.sec == 11


@pytest.mark.parametrize("imu,reason", [
    (imu_msg([0.0, 0.0, 0.0, 2.0]), Rejection.ORIENTATION_QUATERNION),
    (imu_msg([math.nan, 0.0, 0.0, 1.0]), Rejection.ORIENTATION_QUATERNION),
    (imu_msg([0.0, 0.0, 0.0, 1.0], cov=[-1.0] + [0.0] * 8), Rejection.ORIENTATION_ABSENT),
    (imu_msg([0.0, 0.0, 0.0, 1.0], cov=np.diag([-2.0, 0.01, 0.01])), Rejection.ORIENTATION_COVARIANCE),
    (imu_msg([0.0, 0.0, 0.0, 1.0], cov=[[0.01, 0.02, 0], [0, 0.01, 0], [0, 0, 0.01]]), Rejection.ORIENTATION_COVARIANCE),
    (imu_msg([0.0, 0.0, 0.0, 1.0], cov=np.diag([1e308, 1e308, 1e308])), Rejection.ORIENTATION_COVARIANCE),  # overflowed
    (imu_msg([0.0, 0.0, 0.0, 1.0], cov=np.diag([101.0, 0.01, 0.01])), Rejection.ORIENTATION_COVARIANCE),   # > 1e2 rad^2
    (imu_msg([0.0, 0.0, 0.0, 1.0], sec=0), Rejection.ORIENTATION_STAMP),
])
def test_bad_orientations_are_rejected(harness, imu, reason):
    h = harness
    h.pub_q.publish(imu)
    assert h.spin_until(lambda: reason in h.node.rejected, timeout=3.0), h.node.rejected
    assert _send(h, tensions_msg(T1)) == 1                   # none accepted yet: the parameter default
    p = h.outputs["tip_pose"][-1].pose.position
    assert p.z * 1000 == pytest.approx(86.79, abs=0.006)    # Table 3, G-M Est.1, z


def _imu_then_tensions(h, imu_sec: int, reason: Rejection) -> None:
    """An IMU stamped at ``imu_sec``, then tensions at 10 s: rejected for ``reason``, nothing published."""
    h.pub_q.publish(imu_msg(CEILING, sec=imu_sec))
    assert h.spin_until(lambda: h.node.counters["orientations"] == 1)
    assert _send(h, tensions_msg(T1, sec=10), expect=0) == 0
    assert h.node.rejected == {reason: 1}


def test_stale_orientation_rejects_the_tensions(harness):
    _imu_then_tensions(harness, 1, Rejection.ORIENTATION_STALE)
    status = harness.node.diagnostic_status()
    values = {kv.key: kv.value for kv in status.values}
    assert status.level == DiagnosticStatus.WARN and status.message.startswith("base_orientation is stale")
    assert values["since_last_orientation"] != "" and values["since_last_measurement"] == ""


def test_a_stale_orientation_is_held_where_orientation_timeout_says_hold(harness):
    """An IMU dropout: with hold, the last orientation is used, counted and reported with its age."""
    h = harness
    assert h.node.set_parameters([Parameter("orientation_timeout", value="hold")])[0].successful
    h.pub_q.publish(imu_msg(CEILING, sec=1))
    assert h.spin_until(lambda: h.node.counters["orientations"] == 1)
    assert _send(h, tensions_msg(T1, sec=10)) == 1
    p = h.outputs["tip_pose"][-1].pose.position                                    # the ceiling IMU, 9 s old
    np.testing.assert_allclose(np.array([p.x, p.y, p.z]) * 1000, [0.0, -35.87, 155.18], atol=0.006)  # Table 3, C-M Est.1
    assert h.node.counters["orientation_held"] == 1 and h.node.rejected == {}
    status = h.node.diagnostic_status()
    assert status.level == DiagnosticStatus.WARN
    assert status.message.startswith("holding the last base_orientation: 9.000 s older")
    assert not h.node.set_parameters([Parameter("orientation_timeout", value="guess")])[0].successful


def test_once_an_imu_was_seen_the_parameter_is_never_used_again(harness):
    """An IMU stamped 500 s after the tensions does not pair with them, and the default does not stand in."""
    h = harness
    _imu_then_tensions(h, 510, Rejection.ORIENTATION_MISSING)
    assert h.node.diagnostic_status().level == DiagnosticStatus.WARN
    assert _send(h, tensions_msg(T1, sec=510, nanosec=1000)) == 1       # pairs with it: ceiling-mounted
    p = h.outputs["tip_pose"][-1].pose.position
    assert p.z * 1000 == pytest.approx(155.18, abs=0.006)   # Table 3, C-M Est.1, z


def test_no_equilibrium_publishes_nothing_and_reports_error(harness):
    h = harness
    assert _send(h, tensions_msg([0.01, 0.0, 0.0, 0.0]), expect=0) == 0
    status = h.node.diagnostic_status()
    assert status.level == DiagnosticStatus.ERROR and "no equilibrium" in status.message
    assert h.spin_until(lambda: any(d.status[0].level == DiagnosticStatus.ERROR for d in h.diag), timeout=3.0)
    assert _send(h, tensions_msg(T1, sec=12)) == 1


def test_a_solver_failure_reports_error_apart_from_no_equilibrium(monkeypatch):
    """With joint friction, a step that does not settle (cut to one iteration here) is an ERROR of its own,
    counted under solver_failed, not no_equilibrium."""
    from .test_joint_friction import failing
    failing(monkeypatch)
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT, joint_friction=2e-3))
    h.outputs = {"tip_pose": h.record(PoseStamped, "tip_pose")}
    h.pub_t = h.publisher(JointState, "cable_tensions")
    try:
        h.wait_for_subscribers("cable_tensions")
        assert h.spin_until(lambda: h.node.count_subscribers("tip_pose") > 0)
        assert _send(h, tensions_msg(T1, sec=11)) == 1                   # at rest: the frictionless solve
        h.pub_t.publish(tensions_msg([1.5, 0.5, 1.0, 2.6], sec=12))
        rejected = h.node.estimator.rejections.totals
        assert h.spin_until(lambda: rejected.get("solver_failed", 0) == 1, timeout=3.0)
        status = h.node.diagnostic_status()
        assert status.level == DiagnosticStatus.ERROR and "the solver failed" in status.message
        assert rejected.get("no_equilibrium", 0) == 0
    finally:
        h.close()


def test_parameter_updates_are_validated_and_take_effect(harness):
    h = harness
    node = h.node
    res = node.set_parameters([Parameter("solver", value="bogus")])
    assert not res[0].successful and "solver must be one of" in res[0].reason
    assert node.config.solver == "newton"
    res = node.set_parameters([Parameter("link_length", value=0.02)])
    assert not res[0].successful                                  # geometry is read-only
    res = node.set_parameters([Parameter("tension_stddev", value=-1.0)])
    assert not res[0].successful
    res = node.set_parameters([Parameter("solver", value="gauss_seidel"),
                               Parameter("base_orientation", value=list(CEILING)),
                               Parameter("base_frame", value="snake_base")])
    assert all(r.successful for r in res)
    assert _send(h, tensions_msg(T1)) == 1
    p = h.outputs["tip_pose"][-1]
    assert p.header.frame_id == "snake_base"
    assert p.pose.position.z * 1000 == pytest.approx(155.18, abs=0.006)  # Table 3, C-M Est.1, z
    res = node.set_parameters([Parameter("base_orientation", value=[0.0, 0.0, 0.0, 0.0])])
    assert not res[0].successful and "cannot be normalised" in res[0].reason


def test_burst_never_builds_a_backlog(harness):
    h = harness
    for i in range(300):
        h.pub_t.publish(tensions_msg([0.98, 0.98, 0.98, 1.96 + 0.001 * i], sec=20 + i))
        if i % 10 == 0:
            h.executor.spin_once(timeout_sec=0.0)
    h.spin_for(1.0)
    c = h.node.counters
    assert 0 < c["received"] <= 300
    assert c["tensions"] == c["received"] and c["queued"] <= c["received"]     # the queued ones estimated too
    assert c["estimated"] == c["tensions"]
    # the newest is published last: the last published estimate is of the last message
    assert h.outputs["tip_pose"][-1].header.stamp.sec == 20 + 299


def test_time_going_backwards_resets_the_warm_start(harness):
    h = harness
    assert _send(h, tensions_msg(T1, sec=50)) == 1
    assert _send(h, tensions_msg(T1, sec=5)) == 1
    assert h.node.counters["time_jumps"] == 1 and not h.node.rejected


def test_sim_time(harness):
    h = harness
    h.node.set_parameters([Parameter("use_sim_time", value=True)])
    clock = h.publisher(Clock, "/clock")
    h.wait_for_subscribers("/clock")
    clock.publish(Clock(clock=Time(sec=100, nanosec=0)))
    assert h.spin_until(lambda: h.node.get_clock().now().nanoseconds == 100 * 10**9, timeout=3.0)
    assert _send(h, tensions_msg(T1, sec=99, nanosec=500_000_000)) == 1
    values = {kv.key: kv.value for kv in h.node.diagnostic_status().values}
    assert float(values["input_age"]) == pytest.approx(0.5)
    assert h.outputs["tip_pose"][-1].header.stamp.sec == 99
    # the inputs stop: the age grows and the level turns WARN
    clock.publish(Clock(clock=Time(sec=105, nanosec=0)))
    assert h.spin_until(lambda: h.node.get_clock().now().nanoseconds == 105 * 10**9, timeout=3.0)
    values = {kv.key: kv.value for kv in h.node.diagnostic_status().values}
    assert float(values["input_age"]) == pytest.approx(5.5)
    later = h.node._now() + 3.0                                           # 3 s of steady time without tensions
    h.node._now = lambda: later
    status = h.node.diagnostic_status()
    assert status.level == DiagnosticStatus.WARN and "no tensions for" in status.message


def test_diagnostics_are_published(harness):
    h = harness
    assert _send(h, tensions_msg(T1)) == 1
    assert h.spin_until(lambda: any(d.status and d.status[0].level == DiagnosticStatus.OK for d in h.diag), 3.0)
    values = {kv.key: kv.value for kv in h.diag[-1].status[0].values}
    for key in ("converged", "iterations", "residual", "solve_time", "input_age", "queued", "rejected (10 s)",
                "rejected orientation_stale", "estimated per s (10 s)"):
        assert key in values


def test_diagnostics_keys_are_bounded_and_the_level_recovers(harness):
    """1000 stale tension messages add no key; once the 10 s window is clean the level is OK again."""
    h = harness
    keys = {kv.key for kv in h.node.diagnostic_status().values}
    h.pub_q.publish(imu_msg(CEILING, sec=1))
    assert h.spin_until(lambda: h.node.counters["orientations"] == 1)
    for i in range(1000):
        h.node.estimator.tension_message(tensions_msg(T1, sec=10 + i), now=h.node._now())
    assert h.node.rejected == {Rejection.ORIENTATION_STALE: 1000}
    assert {kv.key for kv in h.node.diagnostic_status().values} == keys
    h.pub_q.publish(imu_msg(CEILING, sec=2000))
    assert h.spin_until(lambda: h.node.counters["orientations"] == 2)
    assert _send(h, tensions_msg(T1, sec=2000, nanosec=1)) == 1
    assert h.node.diagnostic_status().level == DiagnosticStatus.WARN          # rejections in the window
    later = h.node._now() + 11.0
    h.node._now = lambda: later                                                # the window has passed
    h.node._last_arrival = later
    h.node.estimator.tension_message(tensions_msg(T1, sec=2000, nanosec=2), now=later)
    assert h.node.diagnostic_status().level == DiagnosticStatus.OK


def test_every_declared_parameter_has_a_value(harness):
    from rcl_interfaces.msg import ParameterType
    names = list(harness.node._parameters)
    values = harness.node.get_parameters(names)
    assert len(values) == len(names) and all(v.type_ != Parameter.Type.NOT_SET for v in values)
    assert harness.node.get_parameter("cable_angles").type_ == Parameter.Type.DOUBLE_ARRAY
    assert ParameterType.PARAMETER_NOT_SET not in [v.to_parameter_msg().value.type for v in values]


def test_the_rclpy_internals_the_node_relies_on_are_still_there(harness):
    """The drain takes waiting messages with Subscription.handle.take_message (the executor's own call),
    and unknown overrides are read from Node._parameter_overrides: neither is public API."""
    node = harness.node
    assert isinstance(getattr(node, "_parameter_overrides"), dict) and "n_links" in node._parameter_overrides
    h = harness
    for i in range(5):
        h.pub_t.publish(tensions_msg(T1, sec=30 + i))
    deadline = time.monotonic() + 10.0                    # no executor spins: only the drain takes messages
    import struct

    def pending_sec():                                    # the subscription is raw: CDR bytes wait (the stamp: after
        return None if not node._waiting else struct.unpack_from("<i", node._waiting[-1], 4)[0]   # the header)

    while pending_sec() != 34 and time.monotonic() < deadline:
        node._drain_tensions()
        time.sleep(0.01)
    assert pending_sec() == 34                                                     # the newest is last
    assert node.counters["received"] == 5 and node.counters["queued"] == 4 and len(node._waiting) == 5
    with node._tension_sub.handle:
        assert node._tension_sub.handle.take_message(node._tension_sub.msg_type, node._tension_sub.raw) is None


def test_waiting_tensions_are_looked_for_only_where_some_can_wait(harness, monkeypatch):
    """After the node idled (longer than BACKLOG_GAP since its last callback ended) a tension message is solved
    without a take for waiting ones; handed over right after a callback, it takes every one waiting and they are
    estimated together, each published, in order (counted as queued)."""
    from rclpy.serialization import serialize_message
    from snake_statics_ros import node as node_module
    h = harness
    node = h.node
    other = [1.2, 0.98, 0.98, 1.5]
    sub = WaitingSubscription(node._tension_sub, [serialize_message(tensions_msg(other, sec=61, nanosec=0)),
                                                  serialize_message(tensions_msg(T1, sec=62, nanosec=0))])
    monkeypatch.setattr(node, "_tension_sub", sub)
    queued, estimated = node.counters["queued"], node.counters["estimated"]
    node._tensions_done = time.perf_counter() - 1.0                  # idle for a second
    node._on_tensions(serialize_message(tensions_msg(T1, sec=60, nanosec=0)))
    assert sub.takes == 0 and node.estimator.last.stamp == 60 * 10**9
    monkeypatch.setattr(node_module, "BACKLOG_GAP", math.inf)        # (as if handed over straight after)
    node._on_tensions(serialize_message(tensions_msg(T1, sec=60, nanosec=7)))
    assert sub.takes == 3 and node.estimator.last.stamp == 62 * 10**9
    assert node.counters["queued"] == queued + 2 and node.counters["estimated"] == estimated + 4
    stamps = [(60, 0), (60, 7), (61, 0), (62, 0)]
    assert h.spin_until(lambda: [(m.header.stamp.sec, m.header.stamp.nanosec)
                                 for m in h.outputs["tip_pose"]][-4:] == stamps)
    params = load_robot_params(ROBOT)
    for msg, tensions in zip(h.outputs["tip_pose"][-4:], (T1, T1, other, T1)):   # each its own equilibrium
        want = tip_pose(params, solve(params, make_load(params, tensions)).theta)[0]
        p = msg.pose.position
        np.testing.assert_allclose([p.x, p.y, p.z], want, rtol=0, atol=1e-12)


def test_missing_robot_parameters_are_a_clear_error():
    from snake_statics_core.errors import SnakeStaticsError
    with pytest.raises(SnakeStaticsError, match="missing robot parameter"):
        Harness(SnakeStaticsNode, [Parameter("n_links", value=12)]).close()


@pytest.mark.parametrize("typo, known", [("tip_mas", "tip_mass"), ("link_lenght", "link_length")])
def test_an_unknown_parameter_stops_the_node_named_as_the_commands_name_it(typo, known):
    """A misspelt key (optional: the model would run without it; required: it would be named only as missing)
    is refused by name, as every command refuses it in its --config."""
    from snake_statics_core.errors import SnakeStaticsError
    overrides = [p for p in overrides_from_file(ROBOT) if p.name != known] + [Parameter(typo, value=0.01)]
    with pytest.raises(SnakeStaticsError, match=rf"unknown parameter\(s\) {typo}\b"):
        Harness(SnakeStaticsNode, overrides).close()


def test_without_an_events_executor_the_node_says_what_to_set(monkeypatch):
    from snake_statics_core.errors import SnakeStaticsError
    from snake_statics_ros import node as node_module
    monkeypatch.setattr(node_module, "_events_executor", lambda: None)       # an rclpy without one
    with pytest.raises(SnakeStaticsError, match="set executor:=single_threaded"):
        Harness(SnakeStaticsNode, overrides_from_file(ROBOT)).close()


@pytest.mark.parametrize("executor", ["events", "single_threaded"])
def test_node_as_separate_process_over_dds(executor):
    """The node's own process answers over DDS with either executor, and SIGINT ends it with status 0."""
    exe = Path(sys.executable).parent / "snake_statics_node"
    domain = next_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    proc = subprocess.Popen([str(exe), "--ros-args", "--params-file", str(ROBOT), "-p", f"executor:={executor}"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    status = None
    h = Harness(None, [], domain_id=domain)
    try:
        tips = h.record(PoseStamped, "tip_pose")
        pub = h.publisher(JointState, "cable_tensions")
        assert h.spin_until(lambda: pub.get_subscription_count() >= 1, timeout=20.0), "node did not come up"
        assert h.spin_until(lambda: h.peer.count_publishers("tip_pose") >= 1, timeout=10.0)
        deadline = time.monotonic() + 10.0
        i = 0
        while not tips and time.monotonic() < deadline:
            i += 1                                     # a new stamp each time (the same one is a duplicate)
            pub.publish(tensions_msg(T1, sec=3, nanosec=i))
            h.spin_for(0.2)
        assert tips, "no tip pose from the node process"
        assert tips[-1].pose.position.z * 1000 == pytest.approx(86.79, abs=0.006)   # Table 3, G-M Est.1, z
        assert proc.poll() is None
    finally:
        h.close()
        proc.send_signal(2)
        try:
            status = proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
    assert status == 0, proc.stdout.read()


def test_an_unknown_executor_is_one_error_line():
    exe = Path(sys.executable).parent / "snake_statics_node"
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id()))
    done = subprocess.run([str(exe), "--ros-args", "--params-file", str(ROBOT), "-p", "executor:=multi"], env=env,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    assert done.stderr.strip().splitlines()[-1] == "error: executor must be one of events, single_threaded, got 'multi'"


def test_the_node_declares_the_parameters_the_parameter_file_may_hold(harness):
    from snake_statics_core.io.config import NODE_PARAMETER_NAMES, ROBOT_PARAMETER_NAMES
    declared = {name for name in harness.node._parameters if not name.startswith("qos_overrides.")}
    declared.discard("start_type_description_service")
    assert declared == set(NODE_PARAMETER_NAMES) - {"qos_overrides"} | set(ROBOT_PARAMETER_NAMES)
    qos = {name for name in harness.node._parameters if name.startswith("qos_overrides.")}   # rclpy's, per topic
    assert "qos_overrides./cable_tensions.subscription.reliability" in qos
    assert "qos_overrides./tip_pose.publisher.depth" in qos


def test_the_standard_qos_overrides_set_the_topics_qos():
    """qos_overrides./<topic>.<subscription|publisher>.<policy> (rclpy's QoSOverridingOptions), as in a
    parameter file; input_qos_* give the profile the overrides start from."""
    from rclpy.qos import ReliabilityPolicy
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT) + [
        Parameter("qos_overrides./cable_tensions.subscription.reliability", value="reliable"),
        Parameter("qos_overrides./cable_tensions.subscription.depth", value=50),
        Parameter("qos_overrides./tip_pose.publisher.reliability", value="best_effort")])
    try:
        sub = h.node._tension_sub.qos_profile
        assert sub.reliability == ReliabilityPolicy.RELIABLE and sub.depth == 50
        assert h.node._pub_tip.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
        assert h.node._pub_joints.qos_profile.reliability == ReliabilityPolicy.RELIABLE     # not overridden
        base = h.node.get_subscriptions_info_by_topic("/base_orientation")[0].qos_profile
        assert base.reliability == ReliabilityPolicy.BEST_EFFORT                              # sensor data
    finally:
        h.close()


def test_an_unstable_equilibrium_is_published_with_a_warning():
    """Nearly slack and ground-mounted, with a little cable friction (no potential: no search for a stable
    equilibrium), the 12-link robot's equilibrium is unstable."""
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT) + [Parameter("mu", value=0.01)])
    h.outputs = {"tip_pose": h.record(PoseStamped, "tip_pose")}
    h.pub_t = h.publisher(JointState, "cable_tensions")
    try:
        h.wait_for_subscribers("cable_tensions")
        assert h.spin_until(lambda: h.node.count_subscribers("tip_pose") > 0)
        assert _send(h, tensions_msg([0.98, 0.98, 0.98, 1.0045])) == 1
        status = h.node.diagnostic_status()
        assert status.level == DiagnosticStatus.WARN and "unstable" in status.message
    finally:
        h.close()


def test_outputs_without_subscribers_are_neither_computed_nor_published():
    """Only tip_pose subscribed: no covariance is computed; once tip_pose_with_covariance has a
    subscriber (and the node's look-up period has passed), it is computed and published."""
    from snake_statics_ros.node import SUBSCRIBERS_PERIOD
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT))
    try:
        tips = h.record(PoseStamped, "tip_pose")
        pub = h.publisher(JointState, "cable_tensions")
        h.wait_for_subscribers("cable_tensions")
        assert h.spin_until(lambda: h.node.count_subscribers("tip_pose") > 0)
        pub.publish(tensions_msg(T1, sec=7))
        assert h.spin_until(lambda: len(tips) == 1)
        assert h.node.estimator.last.estimate.tip_covariance is None
        covs = h.record(PoseWithCovarianceStamped, "tip_pose_with_covariance")
        assert h.spin_until(lambda: h.node.count_subscribers("tip_pose_with_covariance") > 0)
        h.spin_for(SUBSCRIBERS_PERIOD + 0.1)
        pub.publish(tensions_msg(T1, sec=8))
        assert h.spin_until(lambda: len(covs) == 1 and len(tips) == 2)
        assert h.node.estimator.last.estimate.tip_covariance is not None
        assert covs[0].header.stamp.sec == 8 and np.array(covs[0].pose.covariance).reshape(6, 6)[1, 1] > 0
    finally:
        h.close()


def _node_process(domain: int, *ros_args: str) -> subprocess.Popen:
    exe = Path(sys.executable).parent / "snake_statics_node"
    return subprocess.Popen([str(exe), "--ros-args", *ros_args], env=dict(os.environ, ROS_DOMAIN_ID=str(domain)),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _stop(procs) -> list[int | None]:
    out = []
    for proc in procs:
        proc.send_signal(2)
        try:
            out.append(proc.wait(timeout=10))
        except subprocess.TimeoutExpired:
            proc.kill()
            out.append(None)
    return out


def test_two_robots_side_by_side_in_namespaces_with_the_shipped_file(tmp_path):
    """/left with the shipped file (keyed /**), /right with a file keyed by the node's plain name; each answers
    on its own topics, and their diagnostics carry their fully qualified names."""
    plain = tmp_path / "plain.yaml"
    plain.write_text(ROBOT.read_text().replace("/**:", "snake_statics:"))
    domain = next_domain_id()
    procs = [_node_process(domain, "-r", "__ns:=/left", "--params-file", str(ROBOT)),
             _node_process(domain, "-r", "__ns:=/right", "--params-file", str(plain))]
    h = Harness(None, [], domain_id=domain)
    try:
        tips = {ns: h.record(PoseStamped, f"/{ns}/tip_pose") for ns in ("left", "right")}
        diag = h.record(DiagnosticArray, "/diagnostics")
        pubs = {ns: h.publisher(JointState, f"/{ns}/cable_tensions") for ns in ("left", "right")}
        for ns, pub in pubs.items():
            assert h.spin_until(lambda: pub.get_subscription_count() >= 1, timeout=20.0), f"/{ns} did not come up"
        deadline = time.monotonic() + 10.0
        i = 0
        while not all(tips.values()) and time.monotonic() < deadline:
            # a new stamp each time: a node answers only once it has seen the tip_pose subscriber, and the
            # same stamp again would be a duplicate
            i += 1
            pubs["left"].publish(tensions_msg(T1, sec=3, nanosec=i))
            pubs["right"].publish(tensions_msg([1.96, 0.98, 0.98, 0.98], sec=3, nanosec=i))
            h.spin_for(0.2)
        assert all(tips.values()), {ns: len(v) for ns, v in tips.items()}
        assert tips["left"][-1].pose.position.y * 1000 == pytest.approx(-106.23, abs=0.006)   # Table 3, G-M Est.1
        assert tips["left"][-1].pose.position.y != pytest.approx(tips["right"][-1].pose.position.y, abs=1e-3)
        names = lambda: {st.name for d in diag for st in d.status}                 # noqa: E731
        assert h.spin_until(lambda: {"/left/snake_statics: estimator", "/right/snake_statics: estimator"} <= names(),
                            timeout=10.0), names()
        assert all(p.poll() is None for p in procs)
    finally:
        h.close()
        status = _stop(procs)
    assert status == [0, 0], [p.stdout.read() for p in procs]


def test_the_managed_node_follows_the_lifecycle_over_dds():
    """snake_statics_managed_node in its own process, driven by the standard lifecycle services."""
    from lifecycle_msgs.msg import State, Transition
    from lifecycle_msgs.srv import ChangeState, GetState
    exe = Path(sys.executable).parent / "snake_statics_managed_node"
    domain = next_domain_id()
    proc = subprocess.Popen([str(exe), "--ros-args", "--params-file", str(ROBOT)],
                            env=dict(os.environ, ROS_DOMAIN_ID=str(domain)), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    h = Harness(None, [], domain_id=domain)
    status = None
    try:
        tips = h.record(PoseStamped, "tip_pose")
        pub = h.publisher(JointState, "cable_tensions")
        change = h.peer.create_client(ChangeState, "/snake_statics/change_state")
        get = h.peer.create_client(GetState, "/snake_statics/get_state")
        assert h.spin_until(lambda: change.service_is_ready() and get.service_is_ready(), timeout=20.0)

        def call(client, request):
            future = client.call_async(request)
            assert h.spin_until(future.done, timeout=20.0)
            return future.result()

        def state() -> int:
            return call(get, GetState.Request()).current_state.id

        def transition(tid: int) -> bool:
            return call(change, ChangeState.Request(transition=Transition(id=tid))).success

        def answered(sec: int, seconds: float) -> bool:
            deadline = time.monotonic() + seconds
            while time.monotonic() < deadline:
                pub.publish(tensions_msg(T1, sec=sec, nanosec=int(1e9 * (deadline - time.monotonic())) % 10**9))
                h.spin_for(0.1)
                if any(t.header.stamp.sec == sec for t in tips):
                    return True
            return False

        assert state() == State.PRIMARY_STATE_UNCONFIGURED and h.peer.count_publishers("tip_pose") == 0
        assert transition(Transition.TRANSITION_CONFIGURE) and state() == State.PRIMARY_STATE_INACTIVE
        assert h.spin_until(lambda: pub.get_subscription_count() >= 1, timeout=10.0)
        assert not answered(3, 1.0)                                   # inactive: nothing estimated
        assert transition(Transition.TRANSITION_ACTIVATE) and state() == State.PRIMARY_STATE_ACTIVE
        assert answered(4, 10.0)
        assert tips[-1].pose.position.z * 1000 == pytest.approx(86.79, abs=0.006)   # Table 3, G-M Est.1, z
        assert transition(Transition.TRANSITION_DEACTIVATE) and state() == State.PRIMARY_STATE_INACTIVE
        assert not answered(5, 1.0)
        assert transition(Transition.TRANSITION_CLEANUP) and state() == State.PRIMARY_STATE_UNCONFIGURED
        assert h.spin_until(lambda: h.peer.count_publishers("tip_pose") == 0, timeout=10.0)
        assert transition(Transition.TRANSITION_CONFIGURE) and transition(Transition.TRANSITION_ACTIVATE)
        assert answered(6, 10.0)                                      # configured again: the same parameters
        assert transition(Transition.TRANSITION_ACTIVE_SHUTDOWN)
        status = proc.wait(timeout=20)                                # finalized: the process ends
    finally:
        h.close()
        if proc.poll() is None:
            proc.send_signal(2)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
    assert status == 0, proc.stdout.read()


def test_a_managed_node_without_its_robot_fails_to_configure_and_says_why():
    from rclpy.lifecycle import TransitionCallbackReturn
    from snake_statics_ros.node import ManagedSnakeStaticsNode
    h = Harness(ManagedSnakeStaticsNode, [Parameter("n_links", value=12)])
    try:
        assert h.node.trigger_configure() == TransitionCallbackReturn.FAILURE
        assert h.node.count_publishers("tip_pose") == 0
    finally:
        h.close()


def test_the_tension_reader_reads_what_rclpy_deserialises():
    """The node reads cable_tensions from the CDR bytes (io.conversions.TensionInput, compiled); for random
    JointStates (any frame, names in any order among a driver's other joints, positions and velocities) the
    bytes give what the fields of rclpy's own deserialisation give: the same stamp and tensions, or the same
    rejection; a big-endian message built by hand is read too."""
    from rclpy.serialization import deserialize_message, serialize_message
    from snake_statics_core.errors import RejectedInput
    from snake_statics_core.io.conversions import TensionInput
    rng = np.random.default_rng(5)
    reader = TensionInput(("cable_1", "cable_2", "cable_3", "cable_4"))
    frames = ["", "a", "base_link", "ü_frame"]
    names = [[], ["cable_1", "cable_2", "cable_3", "cable_4"], ["j", "cable_2", "cable_4", "cable_1", "cable_3"],
             ["cable_4", "cable_3", "cable_2", "cable_1"], ["cable_1", "cable_1", "cable_2", "cable_3"]]
    for i in range(300):
        msg = JointState()
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(rng.integers(-5, 2**31 - 1)), int(rng.integers(0, 10**9))
        msg.header.frame_id = frames[int(rng.integers(len(frames)))] if i % 7 else frames[i % 4]
        msg.name = list(names[int(rng.integers(len(names)))])
        n = len(msg.name) or int(rng.integers(3, 6))
        msg.position = rng.normal(size=int(rng.integers(0, 2)) * n).tolist()
        msg.velocity = rng.normal(size=int(rng.integers(0, 2)) * n).tolist()
        msg.effort = rng.uniform(-1, 10, n).tolist()
        data = serialize_message(msg)
        outcome = []
        for given in (data, deserialize_message(data, JointState)):
            out = np.full(4, np.nan)
            try:
                outcome.append((reader.read(given, out), out.tolist()))
            except RejectedInput as err:
                outcome.append((err.reason, str(err)))
        assert outcome[0] == outcome[1], (i, outcome)
    # the same message big-endian (CDR_BE), built by hand: stamp, frame "ab", one name, no position or
    # velocity, one effort
    import struct
    payload = struct.pack(">iI", 7, 9) + struct.pack(">I", 3) + b"ab\0" + b"\0" + struct.pack(">I", 1) + \
        struct.pack(">I", 2) + b"x\0" + b"\0\0" + struct.pack(">III", 0, 0, 1) + struct.pack(">d", 1.5)
    out = np.empty(1)
    assert TensionInput(("x",)).read(b"\0\0\0\0" + payload, out) == 7 * 10**9 + 9 and out.tolist() == [1.5]


def test_tension_bytes_that_are_no_joint_state_are_counted_not_a_traceback(harness):
    """What the raw subscription hands over is read by the node; bytes it cannot read are a rejection
    (tensions_cdr), counted, and the node goes on."""
    node = harness.node
    node._on_tensions(b"\0\1\0\0\5\0")
    assert node.estimator.rejections.totals.get("tensions_cdr") == 1
    from rclpy.serialization import serialize_message
    node._on_tensions(serialize_message(tensions_msg(T1, sec=40)))
    assert node.counters.get("estimated", 0) >= 1


def test_a_robot_of_two_segments_runs_with_its_lists_declared_and_equals_the_core():
    """The two-segment example: the common values the robot has (cable_radius, orientation_angle) and every
    list are declared; link_mass, which its links do not share, is not; eight cables by default names."""
    path = config("two_segment_12link")
    h = Harness(SnakeStaticsNode, overrides_from_file(path))
    try:
        poses = h.record(PoseStamped, "tip_pose")
        pub = h.publisher(JointState, "cable_tensions")
        h.wait_for_subscribers("cable_tensions")
        assert h.spin_until(lambda: h.node.count_subscribers("tip_pose") > 0)
        node = h.node
        assert list(node.get_parameter("segment_links").value) == [6, 6]
        assert list(node.get_parameter("cable_segment").value) == [1, 1, 1, 1, 2, 2, 2, 2]
        assert node.get_parameter("orientation_angle").value == math.pi / 2
        assert node.get_parameter("cable_radius").value == 0.0075
        assert len(node.get_parameter("link_masses").value) == 11
        assert not node.has_parameter("link_mass")
        assert list(node.get_parameter("cable_names").value) == [f"cable_{j}" for j in range(1, 9)]
        T = [0.5, 0.5, 0.5, 3.0, 0.5, 2.5, 0.5, 0.5]
        pub.publish(tensions_msg(T))
        assert h.spin_until(lambda: len(poses) > 0, timeout=5.0)
        params = load_robot_params(path)
        tip, _ = tip_pose(params, solve(params, make_load(params, T)).theta)
        p = poses[-1].pose.position
        np.testing.assert_allclose([p.x, p.y, p.z], tip, rtol=0, atol=1e-12)
    finally:
        h.close()
