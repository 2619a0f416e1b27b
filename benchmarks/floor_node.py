"""The rclpy floor of the node's per-message cost: a node that does no estimation.

    python benchmarks/floor_node.py [--executor events|single_threaded] [--raw]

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
"""

from __future__ import annotations

import argparse
import struct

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

    if args.raw:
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


if __name__ == "__main__":
    raise SystemExit(main())
