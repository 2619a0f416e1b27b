"""A launch-free harness: the real node in-process on its own context, executor and domain id."""

from __future__ import annotations

import itertools
import math
import os
import time
from typing import Any, Callable

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy

from snake_statics_core.io.config import read_parameter_file

_DOMAINS = itertools.count(11 + (os.getpid() % 40) * 4)


def next_domain_id() -> int:
    """A domain id of its own for each harness (unique within the run)."""
    return next(_DOMAINS) % 200 + 1


def overrides_from_file(path, **extra: Any) -> list[Parameter]:
    _, values = read_parameter_file(path)
    values.update(extra)
    return [Parameter(k, value=v) for k, v in values.items()]


def non_finite_fields(msg: Any, prefix: str = "") -> list[str]:
    """The fields of an rclpy message (nested, sequences included) holding a NaN or an infinity."""
    bad: list[str] = []
    if hasattr(msg, "get_fields_and_field_types"):
        for name in msg.get_fields_and_field_types():
            bad += non_finite_fields(getattr(msg, name), f"{prefix}{name}.")
    elif isinstance(msg, float):
        if not math.isfinite(msg):
            bad.append(prefix.rstrip("."))
    elif isinstance(msg, (list, tuple)) or hasattr(msg, "tolist"):
        for i, item in enumerate(msg.tolist() if hasattr(msg, "tolist") else msg):
            bad += non_finite_fields(item, f"{prefix}[{i}].")
    return bad


class WaitingSubscription:
    """A stand-in for a subscription with messages waiting in its queue: the node's drain takes them with
    ``handle.take_message`` (the executor's own take), counted in ``takes``."""

    def __init__(self, real: Any, waiting: list[Any]) -> None:
        self.msg_type, self.raw = real.msg_type, real.raw
        self.waiting, self.takes = list(waiting), 0

    @property
    def handle(self) -> "WaitingSubscription":
        return self

    def __enter__(self) -> "WaitingSubscription":
        return self

    def __exit__(self, *exc: Any) -> None:
        return None

    def take_message(self, msg_type: Any, raw: bool) -> tuple[Any, None] | None:
        self.takes += 1
        return (self.waiting.pop(0), None) if self.waiting else None


class Harness:
    """The node under test plus a peer node with publishers and recorders."""

    def __init__(self, node_factory: Callable[..., Any], overrides: list[Parameter], *, domain_id: int | None = None):
        self.domain_id = next_domain_id() if domain_id is None else domain_id
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.node = node_factory(context=self.context, parameter_overrides=overrides) if node_factory else None
        self.peer = rclpy.create_node("test_peer", context=self.context)
        if self.node is not None:
            self.executor.add_node(self.node)
        self.executor.add_node(self.peer)
        self.received: dict[str, list[Any]] = {}
        self._pubs: dict[str, Any] = {}

    def publisher(self, msg_type, topic: str):
        if topic not in self._pubs:
            self._pubs[topic] = self.peer.create_publisher(
                msg_type, topic, QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        return self._pubs[topic]

    def record(self, msg_type, topic: str) -> list[Any]:
        box = self.received.setdefault(topic, [])
        self.peer.create_subscription(msg_type, topic, box.append,
                                      QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        return box

    def spin_until(self, predicate: Callable[[], bool], timeout: float = 5.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)
            if predicate():
                return True
        return predicate()

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def wait_for_subscribers(self, topic: str, count: int = 1, timeout: float = 5.0) -> None:
        pub = self._pubs[topic]
        assert self.spin_until(lambda: pub.get_subscription_count() >= count, timeout), f"no subscriber on {topic}"

    def close(self) -> None:
        self.executor.shutdown()
        if self.node is not None:
            self.node.destroy_node()
        self.peer.destroy_node()
        rclpy.shutdown(context=self.context)
