"""The live path (player + node in-process, sim time) equals the offline replay, message for message."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")

from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from snake_statics_core.replay import replay  # noqa: E402
from snake_statics_ros.demo import run_demo, write_shapes_figure  # noqa: E402
from snake_statics_ros.node import SnakeStaticsNode  # noqa: E402
from snake_statics_ros.player import Player, load_messages  # noqa: E402

from .conftest import ROOT, config  # noqa: E402
from .ros_harness import Harness, next_domain_id, overrides_from_file  # noqa: E402

RECORDING = ROOT / "msg_examples" / "recordings" / "turning_base"


def test_live_equals_offline(experiment_robot):
    offline = replay(RECORDING, experiment_robot, None)
    h = Harness(SnakeStaticsNode, overrides_from_file(config("experiment_12link")) + [Parameter("use_sim_time", value=True)])
    try:
        tips = h.record(PoseStamped, "tip_pose")
        joints = h.record(JointState, "joint_states")
        player = Player(h.peer, load_messages(RECORDING), rate=float("inf"), clock=True)
        for topic in ("/cable_tensions", "/base_orientation", "/clock"):
            h._pubs[topic] = player.publishers.get(topic, player.clock)
            h.wait_for_subscribers(topic)
        assert h.spin_until(lambda: h.node.count_subscribers("tip_pose") and h.node.count_subscribers("joint_states"))

        def after(m):
            if m.topic == "/cable_tensions":
                n = h.node.counters["received"] + 1
                h.spin_until(lambda: h.node.counters["received"] >= n and h.node.idle, 5.0)
            elif m.topic == "/base_orientation":   # the node has it before the next tensions
                n = h.node.counters["orientations"] + 1
                h.spin_until(lambda: h.node.counters["orientations"] >= n, 5.0)

        player.run(wait=lambda dt: None, after=after)
        assert h.spin_until(lambda: len(tips) >= len(offline.stamps), 10.0)
        assert h.node.counters["skipped"] == 0
        assert h.node.get_clock().now().nanoseconds > 0                  # sim time came from /clock
    finally:
        h.close()
    assert len(tips) == len(offline.stamps) == len(joints)
    for i, (tip, js) in enumerate(zip(tips, joints)):
        stamp = tip.header.stamp.sec * 10**9 + tip.header.stamp.nanosec
        assert stamp == offline.stamps[i]
        p = tip.pose.position
        np.testing.assert_allclose([p.x, p.y, p.z], offline.tips[i], atol=1e-10)
        np.testing.assert_allclose(js.position, offline.theta[i], atol=1e-9)


def test_demo_runs_the_node_on_the_bundled_sweep(tmp_path):
    result = run_demo(config("experiment_12link"), ROOT / "msg_examples" / "recordings" / "sweep_ground",
                      domain_id=next_domain_id())
    assert result.tension_messages == 720
    assert len(result.tips) == 720                     # every tension message answered
    assert result.backbones.shape[1:] == (14, 3)
    fig = write_shapes_figure(result, tmp_path / "shapes.png")
    assert fig.stat().st_size > 10_000


def test_play_command_publishes_the_recording_with_clock():
    """`snake-statics play` as its own process: every tension message arrives, /clock runs on recording time."""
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
    # the player waited for a subscriber on every topic; the measured_* topics have none here,
    # so it started after its 2 s wait, with /cable_tensions and /clock matched
    assert len(got) == 720 and len(clock) == 1087
    stamps = [m.clock.sec * 10**9 + m.clock.nanosec for m in clock]
    assert stamps == sorted(stamps) and stamps[0] >= 1_700_000_000 * 10**9 - 10**7
