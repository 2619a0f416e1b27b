"""Play a rosbag2 recording into the ROS graph at its recorded pace (no ``ros2 bag`` needed).

Messages are read with rosbags and published as the recorded CDR bytes, so
nothing is converted on the way; ``/clock`` (rosgraph_msgs/Clock) carries the
recording time when asked, for nodes running with ``use_sim_time``.
"""

from __future__ import annotations

import importlib
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from snake_statics_core.errors import DataFormatError, InputError
from snake_statics_core.io.bag import open_recording

__all__ = ["RecordedMessage", "Recording", "load_messages", "Player", "MIN_RATE"]

#: The slowest playback: one second of recording in 1e6 s (11.6 days); a slower rate is a mistake (``--rate
#: 1e-300`` made waits that no clock can hold). ``math.inf`` plays as fast as possible.
MIN_RATE = 1e-6
#: [s] the longest single wait between two messages: a longer one is waited in steps (time.sleep overflows
#: past about 9.2e9 s).
_WAIT_STEP = 1e6


@dataclass(frozen=True)
class RecordedMessage:
    """One message of a recording: its time [ns], topic, type and CDR bytes."""

    log_time: int
    topic: str
    msgtype: str
    data: bytes


class Recording:
    """The messages of a recording (optionally only ``topics``), streamed in time order: iterating reads them
    from the file one at a time (memory stays flat however long the recording); ``topics`` maps each topic
    played to its type, known before the first message is read."""

    def __init__(self, path: str | Path, topics: list[str] | None = None) -> None:
        self.path = Path(path)
        reader = open_recording(self.path)
        try:
            have = {c.topic: c.msgtype for c in reader.connections}
        finally:
            reader.close()
        unknown = sorted(set(topics or ()) - set(have))
        if unknown:            # an empty selection would mean every topic to rosbags: never play what was not asked
            raise InputError(f"--topics: {', '.join(unknown)} not in {path} (topics: {', '.join(sorted(have))})")
        self.topics = {t: m for t, m in have.items() if topics is None or t in topics}

    def __iter__(self) -> Iterator[RecordedMessage]:
        reader = open_recording(self.path)
        try:
            wanted = [c for c in reader.connections if c.topic in self.topics]
            try:
                for c, t, raw in reader.messages(wanted):
                    yield RecordedMessage(t, c.topic, c.msgtype, bytes(raw))
            except Exception as err:
                raise DataFormatError(f"{self.path}: cannot read the recording: {' '.join(str(err).split())}") \
                    from err
        finally:
            reader.close()


def load_messages(path: str | Path, topics: list[str] | None = None) -> Recording:
    """The messages of a recording (optionally only ``topics``), in time order, streamed (:class:`Recording`)."""
    return Recording(path, topics)


def _message_class(msgtype: str):
    pkg, kind, name = msgtype.split("/")
    try:
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ImportError, AttributeError) as err:
        raise DataFormatError(f"message type {msgtype} is not available in this ROS installation") from err


class Player:
    """Publishes recorded messages through ``node`` at ``rate`` x the recorded pace.

    Parameters
    ----------
    node : rclpy Node that owns the publishers.
    messages : the recording's messages (see :func:`load_messages`).
    rate : float > 0, playback speed; ``math.inf`` = as fast as possible.
    clock : bool, publish /clock with the recording time before each message.
    """

    def __init__(self, node: Node, messages: Recording | list[RecordedMessage], *, rate: float = 1.0,
                 clock: bool = True):
        if not rate >= MIN_RATE:
            raise InputError(f"rate must be at least {MIN_RATE:g} (inf: as fast as possible), got {rate}")
        self.node, self.messages, self.rate = node, messages, rate
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        topics = messages.topics if isinstance(messages, Recording) else {m.topic: m.msgtype for m in messages}
        self.publishers = {topic: node.create_publisher(_message_class(msgtype), topic, qos)
                           for topic, msgtype in topics.items()}
        self.clock = node.create_publisher(Clock, "/clock", qos) if clock else None
        self.published = 0

    def wait_for_subscribers(self, timeout: float, wait: Callable[[float], None] = time.sleep) -> bool:
        """Wait up to ``timeout`` [s] until every topic (and /clock) has a subscriber; False if some have none."""
        end = time.monotonic() + timeout
        pubs = list(self.publishers.values()) + ([self.clock] if self.clock is not None else [])
        while any(p.get_subscription_count() == 0 for p in pubs):
            if time.monotonic() >= end:
                return False
            wait(0.05)
        return True

    def flush(self, timeout: float = 2.0) -> bool:
        """Wait up to ``timeout`` [s] until every subscriber acknowledged what was published."""
        from rclpy.duration import Duration
        pubs = list(self.publishers.values()) + ([self.clock] if self.clock is not None else [])
        return all(p.wait_for_all_acked(Duration(nanoseconds=int(timeout * 1e9))) for p in pubs)

    def run(self, wait: Callable[[float], None] = time.sleep,
            after: Callable[[RecordedMessage], None] | None = None) -> int:
        """Publish everything; ``wait(seconds)`` paces (spin there if needed); returns the count."""
        start_wall = time.monotonic()
        start_log = None
        for m in self.messages:                          # streamed: one message in memory at a time
            if start_log is None:
                start_log = m.log_time
            due = (m.log_time - start_log) * 1e-9 / self.rate
            while (delay := due - (time.monotonic() - start_wall)) > 0.0:
                wait(min(delay, _WAIT_STEP))
            if self.clock is not None:
                sec, nsec = divmod(m.log_time, 1_000_000_000)
                msg = Clock()
                msg.clock.sec, msg.clock.nanosec = int(sec), int(nsec)
                self.clock.publish(msg)
            self.publishers[m.topic].publish(m.data)
            self.published += 1
            if after is not None:
                after(m)
        return self.published
