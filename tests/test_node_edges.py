"""The node at the edges of its ROS interface: lifecycle requests, parameters, remaps, clocks and services.

The node runs in its own process wherever the case is about the node dying, and must stay alive there.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")

from builtin_interfaces.msg import Time  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from .conftest import config  # noqa: E402
from .ros_harness import Harness, next_domain_id  # noqa: E402

ROBOT = config("experiment_12link")
T1 = [0.98, 0.98, 0.98, 1.96]            # Table 3, experiment 1
EXE = Path(sys.executable).parent


def tensions_msg(tensions, sec=10, nanosec=500):
    msg = JointState()
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    msg.name = [f"cable_{j + 1}" for j in range(len(tensions))]
    msg.effort = [float(t) for t in tensions]
    return msg


def _process(executable: str, domain: int, *ros_args: str) -> subprocess.Popen:
    return subprocess.Popen([str(EXE / executable), "--ros-args", *ros_args],
                            env=dict(os.environ, ROS_DOMAIN_ID=str(domain)), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def _stop(proc: subprocess.Popen) -> str:
    if proc.poll() is None:
        proc.send_signal(2)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.stdout.read()


def test_an_out_of_order_transition_by_id_is_refused_and_the_managed_node_keeps_running():
    """Lifecycle managers send transitions by id: activate while unconfigured, and configure twice, are
    answered success=False (rclpy 7.1.6 let "Transition is not registered" end the process); the node stays
    in its state and goes on through the lifecycle."""
    from lifecycle_msgs.msg import State, Transition
    from lifecycle_msgs.srv import ChangeState, GetState
    domain = next_domain_id()
    proc = _process("snake_statics_managed_node", domain, "--params-file", str(ROBOT))
    h = Harness(None, [], domain_id=domain)
    try:
        change = h.peer.create_client(ChangeState, "/snake_statics/change_state")
        get = h.peer.create_client(GetState, "/snake_statics/get_state")
        assert h.spin_until(lambda: change.service_is_ready() and get.service_is_ready(), timeout=20.0)

        def call(client, request):
            future = client.call_async(request)
            assert h.spin_until(future.done, timeout=20.0), "no answer: the node died"
            return future.result()

        def state() -> int:
            return call(get, GetState.Request()).current_state.id

        def transition(tid: int) -> bool:
            return call(change, ChangeState.Request(transition=Transition(id=tid))).success

        assert not transition(Transition.TRANSITION_ACTIVATE)                 # while unconfigured
        assert state() == State.PRIMARY_STATE_UNCONFIGURED and proc.poll() is None
        assert not transition(Transition.TRANSITION_DEACTIVATE)
        assert not transition(250)                                            # no such transition at all
        assert transition(Transition.TRANSITION_CONFIGURE)
        assert not transition(Transition.TRANSITION_CONFIGURE)                # configure twice
        assert state() == State.PRIMARY_STATE_INACTIVE and proc.poll() is None
        assert transition(Transition.TRANSITION_ACTIVATE) and state() == State.PRIMARY_STATE_ACTIVE
        assert not transition(Transition.TRANSITION_ACTIVATE)                 # activate twice
        assert state() == State.PRIMARY_STATE_ACTIVE and proc.poll() is None
    finally:
        h.close()
        output = _stop(proc)
    assert "is not available in state 'unconfigured'" in output, output
    assert "Traceback" not in output, output


def _with(tmp_path: Path, line: str) -> Path:
    """The 12-link robot's parameter file with one more line among its ros__parameters."""
    path = tmp_path / "robot.yaml"
    path.write_text(ROBOT.read_text().replace("  ros__parameters:\n", f"  ros__parameters:\n    {line}\n", 1))
    return path


@pytest.mark.parametrize("key", ["cable_names", "base_orientation", "tip_force"])
def test_an_empty_list_is_one_rule_for_the_node_and_the_command_line(key, tmp_path, capsys):
    """`cable_names: []` stopped the node with "'NoneType' object is not iterable" and the command line took
    it for the default; every list key given empty is one error line naming it, in both."""
    from snake_statics_core.cli.parser import main
    params = _with(tmp_path, f"{key}: []")
    words = f"{key} is an empty list: give its "
    node = subprocess.run([str(EXE / "snake_statics_node"), "--ros-args", "--params-file", str(params)],
                          env=dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id())), capture_output=True, text=True,
                          timeout=60)
    assert node.returncode == 1 and node.stderr.count("\n") == 1 and node.stderr.startswith("error: "), node.stderr
    assert words in node.stderr and node.stdout == ""
    recording = ROBOT.parent.parent / "recordings" / "turning_base"
    for argv in (["solve", "--config", str(params), "--tensions", "1,1,1,2"],
                 ["replay", str(recording), "--config", str(params), "--out", str(tmp_path / "out")]):
        code = main(argv)
        err = capsys.readouterr().err
        assert code == 1 and err.startswith("error: ") and err.count("\n") == 1 and words in err, err
    assert not (tmp_path / "out").exists()



def _node_exits(params: Path, *extra: str, timeout: float = 40.0) -> subprocess.CompletedProcess:
    """The node's process with ``params``: it must end by itself (killed after ``timeout`` otherwise)."""
    proc = subprocess.Popen([str(EXE / "snake_statics_node"), "--ros-args", "--params-file", str(params), *extra],
                            env=dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id())), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"the node ran on: {err}")
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


@pytest.mark.parametrize("override, words", [
    ("qos_overrides: {/cable_tensions: {subscription: {depth: 0}}}",
     "qos_overrides./cable_tensions.subscription.depth must be an integer from 1 to 1000 (as input_qos_depth), got 0"),
    ("qos_overrides: {/tip_pose: {publisher: {depth: -3}}}",
     "qos_overrides./tip_pose.publisher.depth must be an integer from 1 to 1000"),
    ("qos_overrides: {/cable_tensions: {subscription: {reliability: sometimes}}}",
     "qos_overrides./cable_tensions.subscription.reliability must be one of reliable, best_effort"),
    ("input_qos_depth: 0", "input_qos_depth"),
])
def test_a_qos_override_no_topic_can_have_is_refused_in_one_line_like_input_qos_depth(override, words, tmp_path):
    """A depth of 0 ran with the system default after a two-line Python warning; -3 and an unknown policy
    ended in rcutils' and rclpy's lines that did not name the parameter."""
    done = _node_exits(_with(tmp_path, override))
    assert done.returncode == 1 and done.stdout == "", done
    assert done.stderr.startswith("error: ") and done.stderr.count("\n") == 1 and words in done.stderr, done.stderr


def test_every_output_carries_the_frame_prefix_robot_state_publisher_shares():
    """Namespaced robots published in the unprefixed base_link while their TF frames were left/...; with the
    prefix the launch file gives both, every output is in left/base_link, and a measured tip must be too."""
    from diagnostic_msgs.msg import DiagnosticArray  # noqa: F401
    from geometry_msgs.msg import PoseWithCovarianceStamped, WrenchStamped
    from nav_msgs.msg import Path as PathMsg
    from rclpy.parameter import Parameter
    from visualization_msgs.msg import MarkerArray
    from snake_statics_ros.node import SnakeStaticsNode
    from .ros_harness import overrides_from_file
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT, frame_prefix="left/", measured_tip_sigma=0.001))
    try:
        got = {name: h.record(kind, name) for name, kind in (
            ("tip_pose", PoseStamped), ("backbone", PathMsg), ("tip_pose_with_covariance", PoseWithCovarianceStamped),
            ("markers", MarkerArray), ("estimated_tip_wrench", WrenchStamped))}
        pub = h.publisher(JointState, "cable_tensions")
        tip_pub = h.publisher(PoseStamped, "measured_tip_pose")
        h.wait_for_subscribers("cable_tensions")
        h.wait_for_subscribers("measured_tip_pose")
        assert h.spin_until(lambda: all(h.node.count_subscribers(t) for t in got), timeout=10.0)
        h.spin_for(0.3)                                   # the node's look-up of its subscribers
        pub.publish(tensions_msg(T1, sec=10))
        assert h.spin_until(lambda: all(got[k] for k in ("tip_pose", "backbone", "tip_pose_with_covariance",
                                                         "markers")), timeout=10.0)
        assert {got[k][-1].header.frame_id for k in ("tip_pose", "backbone", "tip_pose_with_covariance")} == \
            {"left/base_link"}
        assert {m.header.frame_id for m in got["markers"][-1].markers} == {"left/base_link"}
        measured = PoseStamped()
        measured.header.stamp = Time(sec=10, nanosec=500)
        measured.header.frame_id = "base_link"                      # not the robot's frame any more
        measured.pose.position = got["tip_pose"][-1].pose.position
        tip_pub.publish(measured)
        assert h.spin_until(lambda: h.node.estimator.rejections.totals.get("measurement_frame_id") == 1)
        measured.header.frame_id = "left/base_link"
        tip_pub.publish(measured)
        assert h.spin_until(lambda: got["estimated_tip_wrench"], timeout=10.0)
        assert got["estimated_tip_wrench"][-1].header.frame_id == "left/base_link"
        assert not h.node.set_parameters([Parameter("frame_prefix", value="bad prefix/")])[0].successful
    finally:
        h.close()


def test_the_node_declares_its_topics_as_inputs_and_outputs():
    """The remap check reads INPUTS and OUTPUTS: they are every topic the node subscribes and publishes."""
    from snake_statics_ros.node import INPUTS, OUTPUTS, SnakeStaticsNode
    from .ros_harness import overrides_from_file
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT))
    try:
        subs = {s.topic_name for s in h.node.subscriptions} - {"/parameter_events"}
        pubs = {p.topic_name for p in h.node.publishers} - {"/parameter_events", "/rosout"}
        assert subs == {h.node.resolve_topic_name(t) for t in INPUTS}
        assert pubs == {h.node.resolve_topic_name(t) for t in OUTPUTS}
    finally:
        h.close()


@pytest.mark.parametrize("remap, words", [
    ("cable_tensions:=joint_states", "the input cable_tensions resolves to /joint_states, which the node publishes "
                                     "(its joint_states output)"),
    ("joint_states:=cable_tensions", "the input cable_tensions resolves to /cable_tensions, which the node "
                                     "publishes (its joint_states output)"),
    ("measured_joint_states:=/left/joint_states", "the input measured_joint_states resolves to /left/joint_states"),
])
def test_a_remap_that_points_an_input_at_an_output_is_refused_in_one_line(remap, words):
    done = _node_exits(ROBOT, "-r", "__ns:=/left" if "/left" in remap else "__ns:=/", "-r", remap)
    assert done.returncode == 1 and done.stderr.count("\n") == 1 and done.stderr.startswith("error: "), done
    assert words in done.stderr and "remap that output elsewhere too" in done.stderr, done.stderr


def test_the_ros2_control_set_up_reads_the_drivers_joint_states_and_publishes_elsewhere():
    """joint_state_broadcaster publishes the motors' efforts on joint_states: cable_tensions:=joint_states with
    the output remapped (joint_states:=estimated_joint_states) and the motors' names as cable_names."""
    from snake_statics_ros.node import SnakeStaticsNode
    from .ros_harness import overrides_from_file
    motors = ["motor_a", "motor_b", "motor_c", "motor_d"]
    remaps = ["--ros-args", "-r", "cable_tensions:=joint_states", "-r", "joint_states:=estimated_joint_states"]
    h = Harness(lambda **kw: SnakeStaticsNode(cli_args=remaps, **kw), overrides_from_file(ROBOT, cable_names=motors))
    try:
        estimated = h.record(JointState, "estimated_joint_states")
        tips = h.record(PoseStamped, "tip_pose")
        driver = h.publisher(JointState, "joint_states")
        h.wait_for_subscribers("joint_states")
        assert h.spin_until(lambda: h.node.count_subscribers("estimated_joint_states") > 0, timeout=10.0)
        assert h.node.count_subscribers("/joint_states") == 1 and h.node.count_publishers("/joint_states") == 1
        msg = tensions_msg(T1, sec=12)
        msg.name = motors + ["gripper"]
        msg.effort = T1 + [3.0]
        msg.position, msg.velocity = [0.0] * 5, [0.0] * 5
        driver.publish(msg)
        assert h.spin_until(lambda: estimated and tips, timeout=10.0)
        assert estimated[-1].name[0] == "joint_1" and estimated[-1].header.stamp.sec == 12
        assert tips[-1].pose.position.y * 1000 == pytest.approx(-106.23, abs=0.006)   # Table 3, G-M Est.1
        assert h.node.rejected == {}
    finally:
        h.close()


def test_the_reset_service_returns_to_the_base_orientation_parameter_and_clears_the_history():
    """After an IMU was seen the parameter is never used again; ~/reset (std_srvs/Trigger) starts the
    estimator over: the parameter until the next IMU message, no history (an earlier stamp is no time jump,
    the same stamp no duplicate)."""
    from sensor_msgs.msg import Imu
    from std_srvs.srv import Trigger
    from snake_statics_ros.node import SnakeStaticsNode
    from .ros_harness import overrides_from_file
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT))
    try:
        tips = h.record(PoseStamped, "tip_pose")
        pub, imu = h.publisher(JointState, "cable_tensions"), h.publisher(Imu, "base_orientation")
        reset = h.peer.create_client(Trigger, "/snake_statics/reset")
        h.wait_for_subscribers("cable_tensions")
        h.wait_for_subscribers("base_orientation")
        assert h.spin_until(lambda: reset.service_is_ready() and h.node.count_subscribers("tip_pose"), 10.0)
        h.spin_for(0.3)
        ceiling = Imu()
        ceiling.header.stamp = Time(sec=10)
        ceiling.orientation.x, ceiling.orientation.w = 1.0, 0.0
        imu.publish(ceiling)
        assert h.spin_until(lambda: h.node.counters["orientations"] == 1)
        pub.publish(tensions_msg(T1, sec=10))
        assert h.spin_until(lambda: len(tips) == 1)
        assert tips[-1].pose.position.z * 1000 == pytest.approx(155.18, abs=0.006)   # Table 3, C-M Est.1, z
        future = reset.call_async(Trigger.Request())
        assert h.spin_until(future.done, timeout=10.0) and future.result().success
        assert "base_orientation (0, 0, 0, 1)" in future.result().message
        pub.publish(tensions_msg(T1, sec=10))                  # the same stamp: no duplicate after the reset
        assert h.spin_until(lambda: len(tips) == 2)
        assert tips[-1].pose.position.z * 1000 == pytest.approx(86.79, abs=0.006)    # Table 3, G-M Est.1, z
        pub.publish(tensions_msg(T1, sec=5))
        assert h.spin_until(lambda: len(tips) == 3)
        assert h.node.counters["time_jumps"] == 1 and h.node.rejected == {}          # 10 -> 5 after the reset
    finally:
        h.close()


class _Logger:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def warning(self, text: str, **kwargs) -> None:
        self.lines.append(text)

    info = error = warning


def test_still_waiting_is_said_until_tensions_come_and_a_silence_once():
    from rclpy.serialization import serialize_message
    from snake_statics_ros.node import SnakeStaticsNode
    from .ros_harness import overrides_from_file
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT))
    try:
        node, log = h.node, _Logger()
        node.get_logger = lambda: log
        node._warn_if_waiting()
        node._warn_if_waiting()
        assert log.lines == ["still waiting for tensions on /cable_tensions"] * 2   # none came yet
        node._on_tensions(serialize_message(tensions_msg(T1, sec=3)))
        log.lines.clear()
        for _ in range(4):                                  # they came, then stopped
            node._warn_if_waiting()
        assert len(log.lines) == 1 and log.lines[0].startswith("no tensions on /cable_tensions for"), log.lines
        node._on_tensions(serialize_message(tensions_msg(T1, sec=4)))
        node._warn_if_waiting()
        node._warn_if_waiting()
        node._warn_if_waiting()
        assert len(log.lines) == 2 and log.lines[1].startswith("no tensions on"), log.lines   # a new silence
    finally:
        h.close()


def test_each_reason_of_a_rejection_is_logged_a_burst_of_one_hides_no_other():
    """Four bad tension messages of four kinds in a row: each kind is logged once (a throttle of its own), a
    second of one kind within the period is not; the counters count all five."""
    from rclpy.serialization import serialize_message
    from snake_statics_ros.node import SnakeStaticsNode
    from .ros_harness import overrides_from_file
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT))
    try:
        node, log = h.node, _Logger()
        node.get_logger = lambda: log
        bad = [tensions_msg([0.98, float("nan"), 0.98, 1.96], sec=20), tensions_msg([0.98, -1.0, 0.98, 1.96], sec=21),
               tensions_msg([0.98, 0.98, 0.98], sec=22), tensions_msg([0.98, 0.98, 0.98, 1.96], sec=23)]
        bad[2].name = ["cable_1", "cable_2", "cable_3", "cable_4"]              # 4 names, 3 efforts
        bad[3].name = ["cable_1", "cable_2", "cable_3", "joint_9"]
        for msg in bad + [tensions_msg([float("nan")] * 4, sec=24)]:
            node._on_tensions(serialize_message(msg))
        assert len(log.lines) == 4 and all(line.startswith("rejected: cable_tensions") for line in log.lines), log.lines
        assert len(set(log.lines)) == 4 and sum(node.rejected.values()) == 5, (log.lines, node.rejected)
        message = node.diagnostic_status().message                   # the status names them too, by key
        assert message.startswith("5 input(s) rejected") and "2 x tensions_not_finite" in message, message
    finally:
        h.close()


def test_wall_clock_stamps_under_sim_time_are_said_and_warned():
    """input_age went to -1.8e9 s without a word: stamps far from /clock and near the wall clock WARN."""
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock
    from snake_statics_ros.node import SnakeStaticsNode
    from .ros_harness import overrides_from_file
    h = Harness(SnakeStaticsNode, overrides_from_file(ROBOT))
    try:
        node, log = h.node, _Logger()
        node.set_parameters([Parameter("use_sim_time", value=True)])
        clock = h.publisher(Clock, "/clock")
        h.wait_for_subscribers("/clock")
        clock.publish(Clock(clock=Time(sec=100)))
        assert h.spin_until(lambda: node.get_clock().now().nanoseconds == 100 * 10**9, timeout=5.0)
        wall = time.time_ns()
        from rclpy.serialization import serialize_message
        node._on_tensions(serialize_message(tensions_msg(T1, sec=wall // 10**9, nanosec=wall % 10**9)))
        status = node.diagnostic_status()
        assert status.level == DiagnosticStatus.WARN and "stamped by the wall clock" in status.message, status
        node.get_logger = lambda: log
        node._publish_diagnostics()
        assert len(log.lines) == 1 and "use_sim_time" in log.lines[0]
        node._on_tensions(serialize_message(tensions_msg(T1, sec=99, nanosec=500_000_000)))   # the sim's clock
        assert node._clock_mismatch() is None and node.diagnostic_status().level == DiagnosticStatus.OK
    finally:
        h.close()
