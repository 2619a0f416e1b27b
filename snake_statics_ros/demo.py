"""``snake-statics demo``: the estimator node in-process, fed a recording through a real publisher.

The node and a player run on one executor and their own context; each
tension message is published, processed and answered before the next, so
every estimate is kept. Prints the estimated tip trajectory; the command
writes a figure of the shapes (snake_statics_core.cli.plots.shapes_figure).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy

from snake_statics_core.errors import SnakeStaticsError
from snake_statics_core.io.config import read_parameter_file

from .node import SnakeStaticsNode
from .player import Player, load_messages

__all__ = ["DemoResult", "parameter_overrides", "run_demo", "default_example"]


def parameter_overrides(path: str | Path, **extra: object) -> list[Parameter]:
    """The first node's parameters of a parameter file as rclpy overrides."""
    _, values = read_parameter_file(path)
    values.update(extra)
    return [Parameter(k, value=v) for k, v in values.items()]


def default_example() -> tuple[Path, Path]:
    """The bundled example: (parameter file, recording) of the repository's msg_examples/."""
    root = Path(__file__).resolve().parent.parent / "msg_examples"
    if not root.is_dir():
        from ament_index_python.packages import get_package_share_directory
        root = Path(get_package_share_directory("snake_statics_ros"))
    return root / "config" / "experiment_12link.yaml", root / "recordings" / "sweep_ground"


@dataclass(frozen=True)
class DemoResult:
    """Estimates received from the node: stamps [ns], tips (n, 3) [m], backbones (n, n_links + 2, 3) [m]."""

    stamps: np.ndarray
    tips: np.ndarray
    backbones: np.ndarray
    tension_messages: int
    wall_time: float


def run_demo(config: str | Path, recording: str | Path, *, domain_id: int | None = None,
             timeout: float = 120.0) -> DemoResult:
    """Start the node in-process, play ``recording`` into it, collect its outputs."""
    messages = load_messages(recording)
    n_tensions = sum(m.topic == "/cable_tensions" for m in messages)
    if n_tensions == 0:
        raise SnakeStaticsError(f"{recording}: no /cable_tensions messages to play")
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    executor = SingleThreadedExecutor(context=context)
    node = feeder = None
    t0 = time.monotonic()
    try:
        node = SnakeStaticsNode(context=context, parameter_overrides=parameter_overrides(config))
        feeder = rclpy.create_node("snake_statics_demo_player", context=context)
        executor.add_node(node)
        executor.add_node(feeder)
        tips: list[PoseStamped] = []
        paths: list[PathMsg] = []
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        feeder.create_subscription(PoseStamped, "tip_pose", tips.append, qos)
        feeder.create_subscription(PathMsg, "backbone", paths.append, qos)
        player = Player(feeder, messages, rate=math.inf, clock=False)

        def spin_until(predicate, limit: float) -> bool:
            end = time.monotonic() + limit
            while time.monotonic() < end:
                if predicate():
                    return True
                executor.spin_once(timeout_sec=0.01)
            return predicate()

        pubs = player.publishers
        spin_until(lambda: all(p.get_subscription_count() > 0 for t, p in pubs.items()
                               if t in ("/cable_tensions", "/base_orientation")), 10.0)
        spin_until(lambda: node.count_subscribers("tip_pose") > 0 and node.count_subscribers("backbone") > 0, 10.0)

        def after(m) -> None:
            if m.topic == "/cable_tensions":
                target = node.counters["received"] + 1
                spin_until(lambda: node.counters["received"] >= target and node.idle, 5.0)
            elif m.topic == "/base_orientation":     # the node has it before the next tensions
                target = node.counters["orientations"] + 1
                spin_until(lambda: node.counters["orientations"] >= target, 5.0)
            else:
                executor.spin_once(timeout_sec=0.0)

        player.run(wait=lambda dt: None, after=after)
        spin_until(lambda: len(paths) >= node.counters["estimated"] and len(tips) >= node.counters["estimated"],
                   min(timeout, 10.0))
    finally:
        executor.shutdown()
        for n in (node, feeder):
            if n is not None:
                n.destroy_node()
        rclpy.try_shutdown(context=context)
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in tips], dtype=np.int64)
    tip_xyz = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in tips]).reshape(-1, 3)
    bb = np.array([[[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in m.poses] for m in paths])
    return DemoResult(stamps, tip_xyz, bb, n_tensions, time.monotonic() - t0)
