"""The live path (player + node in-process, sim time) equals the offline replay, message for message."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from snake_statics_core.app.replay import replay  # noqa: E402
from snake_statics_core.cli.plots import shapes_figure  # noqa: E402
from snake_statics_ros.demo import run_demo  # noqa: E402
from snake_statics_ros.node import SUBSCRIBERS_PERIOD, SnakeStaticsNode  # noqa: E402
from snake_statics_ros.player import Player, load_messages  # noqa: E402

from .conftest import ROOT, config  # noqa: E402
from .ros_harness import Harness, next_domain_id, overrides_from_file  # noqa: E402

RECORDING = ROOT / "msg_examples" / "recordings" / "turning_base"


def _live(recording, extra=()):
    """Play ``recording`` into the node under sim time, one message at a time over reliable QoS."""
    h = Harness(SnakeStaticsNode, overrides_from_file(config("experiment_12link"))
                + [Parameter("use_sim_time", value=True), *extra])
    try:
        tips = h.record(PoseStamped, "tip_pose")
        joints = h.record(JointState, "joint_states")
        covs = h.record(PoseWithCovarianceStamped, "tip_pose_with_covariance")
        player = Player(h.peer, load_messages(recording), rate=float("inf"), clock=True)
        for topic in ("/cable_tensions", "/base_orientation", "/clock"):
            h._pubs[topic] = player.publishers.get(topic, player.clock)
            h.wait_for_subscribers(topic)
        assert h.spin_until(lambda: all(h.node.count_subscribers(t) for t in
                                        ("tip_pose", "joint_states", "tip_pose_with_covariance")))
        h.spin_for(SUBSCRIBERS_PERIOD + 0.05)          # the node has looked its subscribers up

        def after(m):
            if m.topic == "/cable_tensions":
                n = h.node.counters["received"] + 1
                assert h.spin_until(lambda: h.node.counters["received"] >= n and h.node.idle, 10.0)
            elif m.topic == "/base_orientation":   # the node has it before the next tensions
                n = h.node.counters["orientations"] + 1
                assert h.spin_until(lambda: h.node.counters["orientations"] >= n, 10.0)

        player.run(wait=lambda dt: None, after=after)
        n_estimated = h.node.counters["estimated"]
        assert h.spin_until(lambda: min(len(tips), len(joints), len(covs)) >= n_estimated, 10.0)
        assert h.node.counters["tensions"] == h.node.counters["received"]      # every one taken was estimated
        assert h.node.get_clock().now().nanoseconds > 0                  # sim time came from /clock
        counters, rejected = h.node.counters, {r.value: n for r, n in h.node.rejected.items()}
    finally:
        h.close()
    return tips, joints, covs, counters, rejected


def _compare(offline, tips, joints, covs, counters, rejected):
    assert rejected == offline.rejected                                   # the same rejections, by reason
    assert counters["time_jumps"] == offline.counts.get("time_jumps", 0)
    assert counters["estimated"] == offline.counts["estimated"] == int(offline.converged.sum())
    done = np.flatnonzero(offline.converged)
    assert len(tips) == len(joints) == len(covs) == done.size
    for k, (tip, js) in enumerate(zip(tips, joints)):
        i = done[k]
        assert tip.header.stamp.sec * 10**9 + tip.header.stamp.nanosec == offline.stamps[i]
        p = tip.pose.position
        np.testing.assert_allclose([p.x, p.y, p.z], offline.tips[i], atol=1e-10)
        np.testing.assert_allclose(js.position, offline.theta[i], atol=1e-9)


def test_live_equals_offline(experiment_robot, tmp_path):
    offline = replay(RECORDING, experiment_robot, tmp_path / "out")
    tips, joints, covs, counters, rejected = _live(RECORDING)
    _compare(offline, tips, joints, covs, counters, rejected)
    from rosbags.highlevel import AnyReader                 # the replay's tip_pose_with_covariance: the node's
    from snake_statics_core.io.bag import jazzy_typestore
    with AnyReader([tmp_path / "out"], default_typestore=jazzy_typestore()) as reader:
        written = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()
                   if c.topic == "/tip_pose_with_covariance"]
    assert len(written) == len(covs)
    for live, off in zip(covs, written):
        assert (live.header.stamp.sec, live.header.stamp.nanosec) == (off.header.stamp.sec, off.header.stamp.nanosec)
        a, b = np.array(live.pose.covariance), np.array(off.pose.covariance)
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12 * np.abs(b).max())


def _troubled_recording(path):
    """Every case of the estimator's policies, in one recording (times in recording order)."""
    from snake_statics_core.io import messages as M
    from snake_statics_core.io.bag import jazzy_typestore, write_messages
    types = M.rosbags_types(jazzy_typestore())
    s = 1_700_000_000 * 10**9
    ms = 1_000_000
    ground, ceiling = np.array([0.0, 0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0, 0.0])
    t1 = np.array([0.98, 0.98, 0.98, 1.96])
    items = []

    def tens(t, stamp, values=t1):
        items.append(("cable_tensions", t, M.tensions(types, stamp, np.asarray(values, dtype=float))))

    def imu(t, stamp, q, cov=None):
        items.append(("base_orientation", t, M.orientation(types, stamp, q, covariance=cov)))

    imu(s, s, ground)
    tens(s + 10 * ms, s + 10 * ms)
    tens(s + 20 * ms, s + 10 * ms)                                  # duplicate stamp
    tens(s + 30 * ms, s + 30 * ms, [0.98, np.nan, 0.98, 1.96])      # not finite
    tens(s + 40 * ms, s + 40 * ms, [0.98, 0.98, 0.98, 1.0045])      # unstable: nearly slack
    tens(s + 50 * ms, s + 50 * ms, [0.01, 0.0, 0.0, 0.0])           # no equilibrium
    tens(s + 60 * ms, s + 60 * ms, [1.2, 0.9, 1.1, 2.0])            # after both: a good one again
    imu(s + 70 * ms, s + 70 * ms, ceiling, cov=np.diag([-2.0, 0.01, 0.01]))   # covariance not PSD
    tens(s + 2500 * ms, s + 2500 * ms)                              # the ground IMU is 2.5 s old: stale
    tens(s + 2600 * ms, s + 2590 * ms)                              # its IMU arrives after it: stale too
    imu(s + 2610 * ms, s + 2580 * ms, ceiling)
    tens(s + 2620 * ms, s + 2620 * ms)                              # pairs with the late ceiling IMU
    imu(s + 2630 * ms, s + 500_000 * ms, ground)                    # stamped 500 s ahead
    tens(s + 2640 * ms, s + 2640 * ms)                              # still the ceiling IMU
    tens(s + 2650 * ms, s - 1000 * ms)                              # time goes back: no IMU at or before
    imu(s + 2660 * ms, s - 995 * ms, ground)
    tens(s + 2670 * ms, s - 990 * ms, [2.0, 1.0, 3.0, 1.5])         # the new timeline goes on
    tens(s + 2680 * ms, s - 980 * ms, [2.0, 1.0, 3.0, 1.6])
    write_messages(path, items)


def test_live_equals_offline_through_every_policy(experiment_robot, tmp_path):
    """Duplicates, bad values, unstable and missing equilibria, stale, late, future and invalid
    orientations, a time jump: the node and the replay give the same outputs and the same
    rejections by reason, message for message."""
    _troubled_recording(tmp_path / "troubled")
    offline = replay(tmp_path / "troubled", experiment_robot, None)
    assert offline.rejected == {"duplicate_stamp": 1, "tensions_not_finite": 1, "no_equilibrium": 1,
                                "orientation_covariance": 1, "orientation_stale": 2, "orientation_missing": 1}
    assert offline.counts["time_jumps"] == 1 and int(offline.converged.sum()) == 7
    assert offline.unstable.sum() == 0         # the nearly slack sample: the stable equilibrium beside the unstable
    _compare(offline, *_live(tmp_path / "troubled"))   # one (every path searches for it), live and offline alike


def test_demo_runs_the_node_on_the_bundled_sweep(tmp_path):
    result = run_demo(config("experiment_12link"), ROOT / "msg_examples" / "recordings" / "sweep_ground",
                      domain_id=next_domain_id())
    assert result.tension_messages == 720
    assert len(result.tips) == 720                     # every tension message answered
    assert result.backbones.shape[1:] == (14, 3)
    fig = shapes_figure(result.tips, result.backbones, tmp_path / "shapes.png")
    assert fig.stat().st_size > 10_000


def test_play_command_publishes_the_recording_with_clock():
    """`snake-statics play` as its own process: what arrives is the recording, in order, with /clock."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    from rosgraph_msgs.msg import Clock

    domain = next_domain_id()
    h = Harness(None, [], domain_id=domain)
    try:
        got = h.record(JointState, "/cable_tensions")
        clock = h.record(Clock, "/clock")
        exe = Path(sys.executable).parent / "snake-statics"
        proc = subprocess.Popen([str(exe), "play", str(ROOT / "msg_examples" / "recordings" / "sweep_ground"),
                                 "--rate", "8", "--clock"], env=dict(os.environ, ROS_DOMAIN_ID=str(domain)),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        h.spin_until(lambda: proc.poll() is not None, timeout=60.0)
        h.spin_for(0.5)
        out, err = proc.communicate(timeout=10)
        assert proc.returncode == 0, err
        assert "published 1087 messages" in out
    finally:
        h.close()
    # What arrives depends on the machine's load (history depths of both sides), so the test holds
    # what must be true of every message that did: it is a recorded one, unchanged, in order, and
    # /clock runs on recording time. The player's own count says it published everything.
    assert got and clock
    recorded = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: list(m.effort)
                for m in (_deserialize(r) for r in load_messages(ROOT / "msg_examples" / "recordings" /
                                                                 "sweep_ground", ["/cable_tensions"]))}
    got_stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in got]
    assert got_stamps == sorted(got_stamps) and len(set(got_stamps)) == len(got_stamps)
    assert all(list(m.effort) == recorded[s] for m, s in zip(got, got_stamps))
    stamps = [m.clock.sec * 10**9 + m.clock.nanosec for m in clock]
    assert stamps == sorted(stamps) and stamps[0] >= 1_700_000_000 * 10**9 - 10**7


def _deserialize(recorded):
    from snake_statics_core.io.bag import jazzy_typestore
    return jazzy_typestore().deserialize_cdr(recorded.data, recorded.msgtype)
