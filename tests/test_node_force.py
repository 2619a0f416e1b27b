"""The node's tip-load outputs: tip_compliance and, from measurements, estimated_tip_wrench (no launch)."""

from __future__ import annotations

import math

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from builtin_interfaces.msg import Time  # noqa: E402
from geometry_msgs.msg import PoseStamped, WrenchStamped  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from snake_statics_core import chain_frames, make_load, solve  # noqa: E402
from snake_statics_core.analysis.compliance import tip_compliance  # noqa: E402
from snake_statics_core.errors import Rejection  # noqa: E402
from snake_statics_core.analysis.force_estimation import estimate_tip_forces  # noqa: E402
from snake_statics_ros.node import SnakeStaticsNode  # noqa: E402

from .conftest import config  # noqa: E402
from .ros_harness import Harness, non_finite_fields, overrides_from_file  # noqa: E402

ROBOT = config("experiment_12link")
T = [1.2, 0.9, 1.1, 2.0]
FORCE = np.array([0.03, -0.02, 0.01])
S_TIP, S_TH = 3e-4, math.radians(0.3)


def _stamp(msg, sec, nanosec):
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    return msg


@pytest.fixture()
def harness(request):
    extra = getattr(request, "param", {})
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT, compliance_rate=0.0, **extra))
    h.compliance = h.record(Float64MultiArray, "tip_compliance")
    h.wrench = h.record(WrenchStamped, "estimated_tip_wrench")
    h.wrench_cov = h.record(Float64MultiArray, "tip_wrench_covariance")
    h.pub_t = h.publisher(JointState, "cable_tensions")
    h.pub_tip = h.publisher(PoseStamped, "measured_tip_pose")
    h.pub_js = h.publisher(JointState, "measured_joint_states")
    for topic in ("cable_tensions", "measured_tip_pose", "measured_joint_states"):
        h.wait_for_subscribers(topic)
    assert h.spin_until(lambda: all(h.node.count_subscribers(t) for t in
                                    ("tip_compliance", "estimated_tip_wrench", "tip_wrench_covariance")))
    yield h
    h.close()


def _tensions(h, sec):
    msg = _stamp(JointState(), sec, 0)
    msg.name = [f"cable_{j + 1}" for j in range(4)]
    msg.effort = [float(t) for t in T]
    n0 = len(h.compliance)
    h.pub_t.publish(msg)
    assert h.spin_until(lambda: len(h.compliance) > n0)


def _measurement(params, rng):
    """A tip and angles of the robot under FORCE, with noise."""
    res = solve(params, make_load(params, T, tip_force=FORCE))
    tip = chain_frames(params, res.theta).tip + S_TIP * rng.normal(size=3)
    return tip, res.theta + S_TH * rng.normal(size=params.n_joints)


@pytest.mark.parametrize("harness", [{"measured_tip_sigma": S_TIP, "measured_theta_sigma": S_TH}], indirect=True)
def test_a_measured_tip_and_angles_give_the_estimated_wrench(harness, experiment_robot):
    h, p = harness, experiment_robot
    _tensions(h, 20)
    C = np.reshape(h.compliance[-1].data, (3, 3))
    load = make_load(p, T)
    np.testing.assert_allclose(C, tip_compliance(p, load, solve(p, load).theta), rtol=1e-10)
    assert [d.label for d in h.compliance[-1].layout.dim] == ["position", "force"]
    tip, theta = _measurement(p, np.random.default_rng(1))
    pose = _stamp(PoseStamped(), 20, 5_000_000)            # 5 ms after the tensions
    pose.header.frame_id = "base_link"
    pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in tip)
    h.pub_tip.publish(pose)
    js = _stamp(JointState(), 20, 6_000_000)
    js.name = [f"joint_{k + 1}" for k in range(p.n_joints)]
    js.position = [float(v) for v in theta]
    h.pub_js.publish(js)
    assert h.spin_until(lambda: len(h.wrench) >= 2 and len(h.wrench_cov) >= 2, timeout=10.0)
    g = load.gravity[None, :]
    nan3, nanj = np.full((1, 3), np.nan), np.full((1, p.n_joints), np.nan)
    expected = [estimate_tip_forces(p, [T], g, tip[None], nanj, sigma_tip=S_TIP, sigma_theta=S_TH),
                estimate_tip_forces(p, [T], g, nan3, theta[None], sigma_tip=S_TIP, sigma_theta=S_TH)]
    for w, cov, est, nsec in zip(h.wrench, h.wrench_cov, expected, (5_000_000, 6_000_000)):
        assert (w.header.stamp.sec, w.header.stamp.nanosec) == (20, nsec) and w.header.frame_id == "base_link"
        assert non_finite_fields(w) == [] and non_finite_fields(cov) == []      # RViz rejects a NaN anywhere
        assert (w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z) == (0.0, 0.0, 0.0)   # not estimated
        f = [w.wrench.force.x, w.wrench.force.y, w.wrench.force.z]
        np.testing.assert_allclose(f, est.force[0], rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(np.reshape(cov.data, (3, 3)), est.covariance[0], rtol=1e-5)
        err = np.asarray(f) - FORCE
        assert err @ np.linalg.solve(np.reshape(cov.data, (3, 3)), err) < 25.0     # chi^2_3 > 25: p < 2e-5


@pytest.mark.parametrize("harness", [{"measured_theta_sigma": S_TH}], indirect=True)
def test_measurements_without_noise_or_tensions_are_rejected_with_their_reason(harness, experiment_robot):
    h = harness
    angles = _stamp(JointState(), 5, 0)
    angles.name = [f"joint_{k + 1}" for k in range(3)]
    angles.position = [0.0, 0.1, 0.0]
    h.pub_js.publish(angles)                                # no tensions yet
    assert h.spin_until(lambda: h.node.counters["measurements"] >= 1)
    _tensions(h, 6)
    unset = _stamp(PoseStamped(), 6, 1000)
    unset.header.frame_id = "base_link"
    h.pub_tip.publish(unset)                                 # measured_tip_sigma is not set
    bad = _stamp(JointState(), 6, 2000)
    bad.name, bad.position = ["joint_99"], [0.1]
    h.pub_js.publish(bad)
    world = _stamp(PoseStamped(), 6, 3000)                  # a tip in the world frame: never used as base_link
    world.header.frame_id = "world"
    h.pub_tip.publish(world)
    assert h.spin_until(lambda: h.node.counters["measurements"] >= 3 and sum(h.node.rejected.values()) >= 4)
    assert h.node.rejected == {Rejection.WRENCH_NO_TENSIONS: 1, Rejection.WRENCH_NO_NOISE: 1,
                               Rejection.MEASUREMENT_NAMES: 1, Rejection.MEASUREMENT_FRAME: 1}
    assert not h.wrench
    _tensions(h, 7)                                         # the node keeps estimating
