"""The rclpy floor of the node's per-message cost: a node that does no estimation.

    python benchmarks/floor_node.py [--executor events|single_threaded] [--raw | --compiled CONFIG]

It subscribes ``cable_tensions`` (sensor_msgs/JointState) and, for each message,
publishes a fixed ``tip_pose`` (geometry_msgs/PoseStamped) carrying the tension's
stamp, as CDR bytes, with the executor the estimator node uses. ``benchmarks/soak.py
--floor`` drives it exactly as it drives the node, so the CPU per answered message it
prints is what rclpy, the executor and DDS cost with nothing computed: the part of the
node's budget no change to the estimator can remove.

By default it takes each tension as rclpy's message (deserialised), with reliable
QoS of depth 10: the floor every figure in the README was measured against. ``--raw``
takes it as the estimator node does, as CDR bytes with the node's input QoS (best
effort, depth 5): the floor without the deserialisation the node does not pay
(``soak.py --raw-floor``).

``--compiled CONFIG`` is the raw floor plus the compiled pieces an estimate needs, and nothing else:
the tensions read by the package's compiled reader, solved by its engine from the cold start (the robot
of the parameter file, ground-mounted) and the tip pose packed into the reply (``soak.py
--compiled-floor``). No stamp rules, pairing, calibration, counters, history, diagnostics or
rejection: the least an estimator node written in Python around the same compiled code could cost,
to set beside the estimator's figure and the raw floor's.
"""

from __future__ import annotations

import argparse
import struct
from typing import Callable

import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--executor", default="events", choices=("events", "single_threaded"))
    ap.add_argument("--raw", action="store_true", help="take the tensions as CDR bytes, with the node's input QoS")
    ap.add_argument("--compiled", metavar="CONFIG",
                    help="--raw, and each reply the tip pose the compiled reader and engine give (robot of CONFIG)")
    args, _ = ap.parse_known_args()
    rclpy.init()
    node = rclpy.create_node("snake_statics")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(PoseStamped, "tip_pose", qos)
    template = PoseStamped()
    template.header.frame_id = "base_link"
    template.pose.orientation.w = 1.0
    payload = bytearray(serialize_message(template))

    def answer(sec: int, nanosec: int) -> None:
        struct.pack_into("<iI", payload, 4, sec, nanosec)
        pub.publish(bytes(payload))

    def on_tensions(msg: JointState) -> None:
        answer(msg.header.stamp.sec, msg.header.stamp.nanosec)

    def on_raw(data: bytes) -> None:        # the stamp follows the 4-byte encapsulation
        answer(*struct.unpack_from("<iI" if data[1] == 1 else ">iI", data, 4))

    if args.compiled:
        node.create_subscription(JointState, "cable_tensions", _compiled_answer(args.compiled, payload, pub),
                                 QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT), raw=True)
    elif args.raw:
        node.create_subscription(JointState, "cable_tensions", on_raw,
                                 QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT), raw=True)
    else:
        node.create_subscription(JointState, "cable_tensions", on_tensions, qos)
    if args.executor == "events":
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor()
    else:
        executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.5)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _compiled_answer(config: str, payload: bytearray, pub) -> Callable[[bytes], None]:
    """The callback of ``--compiled``: read, solve and pack with the package's compiled pieces alone."""
    import numpy as np

    from snake_statics_core import native
    from snake_statics_core.io import cdrread
    from snake_statics_core.io.config import load_robot_params
    from snake_statics_core.model.equations import block_spans
    from snake_statics_core.model.limits import MAX_TENSION
    from snake_statics_core.solvers.newton import _settings
    from snake_statics_core.solvers.options import DEFAULT_OPTIONS

    params = load_robot_params(config)
    nj, nc = params.n_joints, params.n_cables
    settings, engine = _settings(DEFAULT_OPTIONS), params.engine
    g = np.array([[0.0, 0.0, -params.gravity]])
    wire = tuple(f"cable_{k}".encode() for k in range(1, nc + 1))
    b1, p1 = block_spans(nj)["backbone"][1], block_spans(nj)["path"][1]
    frame_end = 8 + 4 + len("base_link") + 1      # (the body's offsets: after the 4-byte encapsulation)
    at_pose = 4 + frame_end + (-frame_end % 8)    # the doubles start 8-aligned after the frame id
    assert len(payload) == at_pose + 56

    def on_raw(data: bytes) -> None:
        T = np.empty((1, nc))
        sec, nanosec = cdrread.tensions(data, wire, MAX_TENSION, T[0])
        theta, outcomes, blocks = np.empty((1, nj)), np.empty(1, dtype=native.OUTCOME), native.new_blocks(1, nj)
        native.solve(engine, settings, T, g, None, None, 0.0, theta, outcomes, blocks, True)
        struct.pack_into("<iI", payload, 4, sec, nanosec)
        struct.pack_into("<7d", payload, at_pose, *blocks[0, b1 - 3:b1].tolist(), *blocks[0, p1 - 4:p1].tolist())
        pub.publish(bytes(payload))

    return on_raw


if __name__ == "__main__":
    raise SystemExit(main())
