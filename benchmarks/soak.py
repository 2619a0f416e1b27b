"""Soak test of the estimator node: tensions at 1 kHz into a separate node process.

    python benchmarks/soak.py [--rate 1000] [--seconds 30] [--executor events|single_threaded]
                              [--all-outputs] [--floor | --raw-floor | --compiled-floor] [--hog] [--targets-rate 500] [--json OUT.json]

Starts ``snake_statics_node`` (12-link robot) as its own process on a private
domain id, publishes cable tensions at the given rate with the send time in
the header stamp, and records every tip pose that comes back. Prints:
messages sent, estimated, dropped (transport losses; the node
estimates every message it takes, those queued behind another with it), end-to-end latency (stamp -> tip pose received) median / p99 /
max, the node's resident memory at start and end, the CPU time of the node
and of this driver while it sends, and the node's own per-stage means from
/diagnostics (the median over its 1 s periods). The driver sleeps to each
send time (it does not spin: on two cores a spinning driver takes the
node's CPU). With ``--targets-rate R`` it also sends ``tip_target`` messages at
R Hz (a smooth trajectory of targets the robot reaches, interleaved with the
tensions) and reports the tension commands that came back and their latency
(stamp -> tension_command received).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import resource
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

ROOT = Path(__file__).resolve().parent.parent


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return -1


def cpu_seconds(pid: int) -> float:
    """utime + stime of a process, all threads [s]."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def own_cpu_seconds() -> float:
    use = resource.getrusage(resource.RUSAGE_SELF)
    return use.ru_utime + use.ru_stime


def target_path(config: str, n: int = 2000) -> list[tuple[float, float, float]]:
    """Targets the robot reaches, ground-mounted: the forward tips of a slow sweep through tensions in 0.5-3 N."""
    from snake_statics_core import solve_batch
    from snake_statics_core.io import load_robot_params
    from snake_statics_core.model.loads import base_gravity
    params = load_robot_params(config)
    s = np.linspace(0.0, 1.0, n)[:, None]
    T = np.hstack([1 + 2 * s, 0.5 + 1.5 * np.sin(3 * s) ** 2, 3 - 2 * s, 1 + s])
    g = np.repeat(base_gravity(params, np.array([[0.0, 0.0, 0.0, 1.0]])), n, axis=0)
    return [tuple(p) for p in solve_batch(params, T, g).tips.tolist()]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, default=1000.0, help="tension messages per second")
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--config", default=str(ROOT / "msg_examples" / "config" / "experiment_12link.yaml"))
    ap.add_argument("--json")
    ap.add_argument("--executor", default="events", choices=("events", "single_threaded"),
                    help="the node's executor parameter")
    ap.add_argument("--all-outputs", action="store_true",
                    help="subscribe to joint_states, backbone and tip_pose_with_covariance too (the node computes "
                         "and publishes only what has subscribers)")
    ap.add_argument("--floor", action="store_true",
                    help="drive benchmarks/floor_node.py instead of the estimator: a node that only copies each "
                         "tension's stamp into a fixed tip_pose (what rclpy, the executor and DDS cost alone)")
    ap.add_argument("--raw-floor", action="store_true",
                    help="--floor with the floor node taking the tensions as the estimator node does: CDR bytes, "
                         "its input QoS (no deserialisation)")
    ap.add_argument("--compiled-floor", action="store_true",
                    help="--raw-floor with the floor node answering each tension with the tip pose the package's "
                         "compiled reader and engine give (no Python around them but the callback's): the least "
                         "an estimator node in Python could cost")
    ap.add_argument("--targets-rate", type=float, default=0.0,
                    help="also send tip_target messages at this rate [Hz] (0 = none) and time tension_command")
    ap.add_argument("--hog", action="store_true",
                    help="run one CPU hog (a busy process) beside the node for the whole soak, as on a robot's "
                         "computer shared with other work")
    args = ap.parse_args(argv)
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if args.hog else None
    try:
        return _soak(args)
    finally:
        if hog is not None:
            hog.kill()
            hog.wait()


def _soak(args: argparse.Namespace) -> int:
    domain = random.Random(os.getpid()).randrange(100, 200)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    exe = Path(sys.executable).parent / "snake_statics_node"
    if args.floor or args.raw_floor or args.compiled_floor:
        command = [sys.executable, str(ROOT / "benchmarks" / "floor_node.py"), "--executor", args.executor] + (
            ["--raw"] if args.raw_floor else ["--compiled", args.config] if args.compiled_floor else [])
    else:
        command = [str(exe), "--ros-args", "--params-file", args.config, "-p", "publish_markers:=false",
                   "-p", f"executor:={args.executor}"]
    node_proc = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rclpy.init(domain_id=domain)
    peer = rclpy.create_node("soak_driver")
    received: dict[int, int] = {}
    commanded: dict[int, int] = {}
    diag: list[dict[str, str]] = []

    def on_tip(data: bytes) -> None:
        # raw CDR: the header stamp follows the 4-byte encapsulation (int32 sec, uint32 nanosec);
        # the driver deserialises nothing more, so its Python work does not take the node's CPU
        order = "<" if data[1] == 1 else ">"
        sec, nanosec = struct.unpack_from(order + "iI", data, 4)
        received[sec * 10**9 + nanosec] = time.time_ns()

    def on_command(data: bytes) -> None:
        order = "<" if data[1] == 1 else ">"
        sec, nanosec = struct.unpack_from(order + "iI", data, 4)
        commanded[sec * 10**9 + nanosec] = time.time_ns()

    def on_diag(msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name.endswith("estimator"):
                values = {kv.key: kv.value for kv in st.values}
                if values.get("stage solve [ms]"):          # a period in which messages were estimated
                    diag.append(values)

    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    peer.create_subscription(PoseStamped, "tip_pose", on_tip, qos, raw=True)
    if args.all_outputs:
        from geometry_msgs.msg import PoseWithCovarianceStamped
        from nav_msgs.msg import Path as PathMsg
        for msg_type, topic in ((JointState, "joint_states"), (PathMsg, "backbone"),
                                (PoseWithCovarianceStamped, "tip_pose_with_covariance")):
            peer.create_subscription(msg_type, topic, lambda m: None, qos, raw=True)
    peer.create_subscription(DiagnosticArray, "/diagnostics", on_diag, qos)
    pub = peer.create_publisher(JointState, "cable_tensions", qos)
    targets = target_path(args.config) if args.targets_rate > 0 else None
    if targets is not None:
        from geometry_msgs.msg import PointStamped
        peer.create_subscription(JointState, "tension_command", on_command, qos, raw=True)
        pub_target = peer.create_publisher(PointStamped, "tip_target", qos)
        target_msg = PointStamped()
        target_msg.header.frame_id = "base_link"
    executor = SingleThreadedExecutor()
    executor.add_node(peer)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        deadline = time.monotonic() + 30.0
        while pub.get_subscription_count() == 0 or peer.count_publishers("tip_pose") == 0 or (
                args.all_outputs and peer.count_publishers("tip_pose_with_covariance") == 0) or (
                targets is not None and peer.count_publishers("tension_command") == 0):
            if time.monotonic() > deadline or node_proc.poll() is not None:
                raise SystemExit("the node did not come up")
            time.sleep(0.05)
        time.sleep(1.0)
        rss_start = rss_kib(node_proc.pid)
        n = int(args.rate * args.seconds)
        period = 1.0 / args.rate
        msg = JointState()
        msg.name = ["cable_1", "cable_2", "cable_3", "cable_4"]
        sent: list[int] = []
        sent_targets: list[int] = []
        every = max(1, round(args.rate / args.targets_rate)) if targets is not None else 0
        cpu_node0, cpu_own0 = cpu_seconds(node_proc.pid), own_cpu_seconds()
        t0 = time.monotonic()
        for i in range(n):
            due = t0 + i * period
            if (wait := due - time.monotonic()) > 0.0:
                time.sleep(wait)
            s = i / n
            msg.effort = [0.98 + 2.0 * s, 0.98, 0.98 + s, 1.96 + 2.0 * (1 - s)]
            stamp = time.time_ns()
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 10**9)
            pub.publish(msg)
            sent.append(stamp)
            if every and i % every == 0:
                x, y, z = targets[(i // every) % len(targets)]
                target_msg.point.x, target_msg.point.y, target_msg.point.z = x, y, z
                stamp = time.time_ns()
                target_msg.header.stamp.sec, target_msg.header.stamp.nanosec = divmod(stamp, 10**9)
                pub_target.publish(target_msg)
                sent_targets.append(stamp)
        send_time = time.monotonic() - t0
        cpu_node, cpu_own = cpu_seconds(node_proc.pid) - cpu_node0, own_cpu_seconds() - cpu_own0
        time.sleep(2.0)
        rss_end = rss_kib(node_proc.pid)
    finally:
        # the spinning thread first (a node destroyed under it ended the process in a C++ terminate, and a
        # driver whose node had died kept spinning at full CPU instead of exiting)
        executor.shutdown(timeout_sec=5.0)
        spinner.join(timeout=5.0)
        peer.destroy_node()
        rclpy.try_shutdown()
        node_proc.send_signal(2)
        try:
            node_proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            node_proc.kill()
    lat = np.array([received[s] - s for s in sent if s in received]) * 1e-9
    last = diag[-1] if diag else {}
    stages = {}                    # the node's per-message means: the median over its diagnostics periods
    for key in (diag[0] if diag else {}):
        if key.startswith("stage ") and (values := [float(d[key]) for d in diag if d.get(key)]):
            stages[key[len("stage "):-len(" [ms]")]] = float(np.median(values))
    fig = {"rate_hz": args.rate, "seconds": args.seconds, "achieved_send_rate_hz": len(sent) / send_time,
           "sent": len(sent), "estimated": int(lat.size), "dropped": len(sent) - int(lat.size),
           "latency_median_ms": float(np.median(lat) * 1e3) if lat.size else None,
           "latency_p99_ms": float(np.percentile(lat, 99) * 1e3) if lat.size else None,
           "latency_max_ms": float(lat.max() * 1e3) if lat.size else None,
           "node_rss_start_kib": rss_start, "node_rss_end_kib": rss_end, "node_counters": last,
           "executor": args.executor, "node_cpu_fraction": cpu_node / send_time,
           "driver_cpu_fraction": cpu_own / send_time,
           "node_cpu_us_per_answer": 1e6 * cpu_node / max(int(lat.size), 1)}
    target = ("the raw floor node (no estimation, no deserialisation)" if args.raw_floor else
              "the compiled floor node (the compiled reader, solve and tip packing alone)" if args.compiled_floor else
              "the floor node (no estimation)" if args.floor else "the 12-link node")
    print(f"soak: {fig['sent']} tension messages at {fig['achieved_send_rate_hz']:.0f} Hz for {args.seconds:g} s "
          f"into {target} (separate process, {args.executor} executor); subscribed: "
          f"{'every output' if args.all_outputs else 'tip_pose and /diagnostics'}")
    print(f"  estimated {fig['estimated']}, dropped {fig['dropped']} "
          f"(node: received {last.get('received', '?')}, queued {last.get('queued', '?')} behind another and "
          f"estimated with it)")
    if lat.size:
        print(f"  latency stamp -> tip_pose: median {fig['latency_median_ms']:.2f} ms, p99 {fig['latency_p99_ms']:.2f} ms, "
              f"max {fig['latency_max_ms']:.2f} ms")
    print(f"  node memory (RSS): {rss_start / 1024:.1f} MiB at start, {rss_end / 1024:.1f} MiB at end")
    print(f"  CPU while sending: node {100 * fig['node_cpu_fraction']:.0f} % of a core "
          f"({fig['node_cpu_us_per_answer']:.0f} us per answered message), driver "
          f"{100 * fig['driver_cpu_fraction']:.0f} %")
    if stages:
        print("  node, per message: " + ", ".join(f"{name} {v * 1000:.0f} us" for name, v in stages.items()))
    fig["node_stages_ms"] = stages
    if targets is not None:
        tl = np.array([commanded[s] - s for s in sent_targets if s in commanded]) * 1e-9
        fig.update({"targets_sent": len(sent_targets), "targets_commanded": int(tl.size),
                    "target_rate_hz": len(sent_targets) / send_time,
                    "command_latency_median_ms": float(np.median(tl) * 1e3) if tl.size else None,
                    "command_latency_p99_ms": float(np.percentile(tl, 99) * 1e3) if tl.size else None})
        print(f"  targets: sent {len(sent_targets)} at {fig['target_rate_hz']:.0f} Hz, commanded {tl.size}"
              + (f"; latency stamp -> tension_command: median {fig['command_latency_median_ms']:.2f} ms, "
                 f"p99 {fig['command_latency_p99_ms']:.2f} ms" if tl.size else ""))
    if args.json:
        Path(args.json).write_text(json.dumps(fig, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
