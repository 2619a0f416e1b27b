"""rosbag2 recordings (mcap or sqlite3) through rosbags: read and write (the replay is :mod:`..replay`).

The typestore is pinned to ROS 2 Jazzy. Topic names are those of
docs/CONVENTIONS.md ("ROS interface"), configurable; a relative name matches the
recording's absolute one in the root namespace. Inputs are converted and
outputs built by the same functions as the live node's
(:mod:`~snake_statics_core.io.conversions`, :mod:`~snake_statics_core.io.messages`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

import numpy as np
import numpy.typing as npt

from ..errors import DataFormatError, InputError
from .outputs import atomic_directory

__all__ = ["open_recording", "TopicNames", "EXPECTED_TYPES", "recording_messages", "write_recording",
           "write_messages", "jazzy_typestore", "STORAGE_FORMATS"]

STORAGE_FORMATS = ("mcap", "sqlite3")
FloatArray = npt.NDArray[np.float64]


def jazzy_typestore() -> Any:
    """The rosbags typestore of ROS 2 Jazzy."""
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


_TOPIC = re.compile(r"/?[A-Za-z_][A-Za-z0-9_]*(?:/[A-Za-z_][A-Za-z0-9_]*)*")


def check_topic_name(name: str, what: str) -> str:
    """A ROS 2 topic name (tokens of letters, digits and '_', not starting with a digit, joined by single '/',
    optionally absolute), or InputError: a recording's topic names must be ones a node can subscribe to."""
    if not isinstance(name, str) or not _TOPIC.fullmatch(name):
        raise InputError(f"{what}: {name!r} is not a ROS topic name (letters, digits and '_' in tokens that do not "
                         f"start with a digit, joined by single '/')")
    return name


def _absolute(name: str) -> str:
    return name if name.startswith("/") else "/" + name


@dataclass(frozen=True)
class TopicNames:
    """Topic names of the estimator's inputs, outputs and measured ground truth."""

    cable_tensions: str = "cable_tensions"
    base_orientation: str = "base_orientation"
    joint_states: str = "joint_states"
    tip_pose: str = "tip_pose"
    backbone: str = "backbone"
    tip_pose_with_covariance: str = "tip_pose_with_covariance"
    measured_tip_pose: str = "measured_tip_pose"
    measured_joint_states: str = "measured_joint_states"
    tip_compliance: str = "tip_compliance"
    estimated_tip_wrench: str = "estimated_tip_wrench"
    tip_wrench_covariance: str = "tip_wrench_covariance"

    def absolute(self, key: str) -> str:
        return _absolute(getattr(self, key))


EXPECTED_TYPES = {
    "cable_tensions": "sensor_msgs/msg/JointState",
    "base_orientation": "sensor_msgs/msg/Imu",
    "measured_tip_pose": "geometry_msgs/msg/PoseStamped",
    "measured_joint_states": "sensor_msgs/msg/JointState",
}


def _reader(path: Path):
    from rosbags.highlevel import AnyReader
    try:
        return AnyReader([path], default_typestore=jazzy_typestore())
    except Exception as err:                               # rosbags raises several kinds
        raise DataFormatError(f"{path}: not a readable rosbag2 recording: {err}") from err


def open_recording(path: str | Path) -> Any:
    """The recording at ``path`` opened for reading (a rosbags AnyReader; close it), or DataFormatError naming
    the file: every reader of a recording opens it here, so a damaged metadata.yaml is one clear line."""
    path = Path(path)
    if not path.exists():
        raise DataFormatError(f"{path}: no such recording")
    reader = _reader(path)
    try:
        reader.open()
    except Exception as err:                               # rosbags raises several kinds
        raise DataFormatError(f"{path}: cannot open the recording: {' '.join(str(err).split())}") from err
    return reader


def _same_definition(ts: Any, reference: Any, msgtype: str) -> bool:
    """Whether ``msgtype`` and every type it nests have the same fields in both typestores."""
    todo, seen = [msgtype], set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        mine, theirs = ts.fielddefs.get(name), reference.fielddefs.get(name)
        if mine is None or mine != theirs:
            return False
        todo.extend(_nested(theirs[1]))
    return True


def _nested(fields: Any) -> Iterator[str]:
    for _, (kind, sub) in fields:
        while kind.name == "ARRAY" or kind.name == "SEQUENCE":
            kind, sub = sub[0]
        if kind.name == "NAME":
            yield sub


def recording_messages(path: str | Path, topics: TopicNames = TopicNames(),
                       info: dict[str, int] | None = None) -> Iterator[tuple[str, int, Any]]:
    """The estimator's messages of a recording in recording order: (key, log time [ns], message); a
    ``cable_tensions`` message is its CDR bytes, as the live node takes it (the estimator reads and checks
    them: :class:`~snake_statics_core.io.conversions.TensionInput`).

    ``key`` is a field of :class:`TopicNames` (``cable_tensions``, ``base_orientation``,
    ``measured_tip_pose``, ``measured_joint_states``); other topics are skipped.
    ``info``, if given, receives ``n_messages``: every message of the recording.

    Raises
    ------
    DataFormatError
        Not a recording, truncated/corrupt data, no tension topic, or a topic of the wrong type.
    """
    path = Path(path)
    reader = open_recording(path)
    names = {k: topics.absolute(k) for k in EXPECTED_TYPES}
    keys = {v: k for k, v in names.items()}
    try:
        by_topic = {c.topic: c for c in reader.connections}
        if names["cable_tensions"] not in by_topic:
            raise DataFormatError(f"{path}: no topic {names['cable_tensions']} in the recording "
                                  f"(topics: {', '.join(sorted(by_topic)) or 'none'})")
        jazzy = jazzy_typestore()
        for key, topic in names.items():
            for conn in (c for c in reader.connections if c.topic == topic):   # every connection, not the last
                if conn.msgtype != EXPECTED_TYPES[key]:
                    raise DataFormatError(f"{path}: topic {topic} has type {conn.msgtype}, expected "
                                          f"{EXPECTED_TYPES[key]}")
                if not _same_definition(reader.typestore, jazzy, conn.msgtype):
                    raise DataFormatError(f"{path}: topic {topic}: the recording's definition of {conn.msgtype} "
                                          "differs from ROS 2 Jazzy's (a damaged or foreign schema)")
        wanted = [c for c in reader.connections if c.topic in keys]
        if info is not None:
            info["n_messages"] = sum(c.msgcount for c in reader.connections)
        read = {c.id: 0 for c in wanted}
        try:
            for conn, log_time, raw in reader.messages(connections=wanted):
                read[conn.id] += 1
                key = keys[conn.topic]
                # the tensions as the live node takes them: their CDR bytes (the estimator reads and checks them)
                yield key, int(log_time), (bytes(raw) if key == "cable_tensions" else
                                           reader.deserialize(raw, conn.msgtype))
        except DataFormatError:
            raise
        except Exception as err:
            raise DataFormatError(f"{path}: truncated or corrupt recording: {err}") from err
        for conn in wanted:                            # a damaged chunk is skipped by the reader: say so, never drop
            if conn.msgcount and read[conn.id] != conn.msgcount:
                missing = conn.msgcount - read[conn.id]
                raise DataFormatError(f"{path}: topic {conn.topic}: {read[conn.id]} of the {conn.msgcount} messages "
                                      f"the recording lists could be read ({missing} missing: a damaged or truncated "
                                      f"recording)")
    finally:
        reader.close()


def _qos(reliable: bool = True) -> Any:
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    zero = QosTime(sec=0, nsec=0)
    return Qos(QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.VOLATILE, zero, zero, QosLiveliness.AUTOMATIC, zero, False)


def _writer(out_path: Path, storage: str):
    from rosbags.rosbag2 import StoragePlugin, Writer
    if storage not in STORAGE_FORMATS:
        raise InputError(f"storage must be one of {', '.join(STORAGE_FORMATS)}, got {storage!r}")
    if out_path.exists():
        raise InputError(f"{out_path} exists: choose a new output recording")
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    return Writer(out_path, version=9, storage_plugin=plugin)


def write_recording(in_path: str | Path, out_path: str | Path, topics: list[tuple[str, str]],
                    outputs: Iterable[tuple[int, int, bytes]], *, storage: str = "mcap",
                    progress: Callable[[int, int], None] | None = None,
                    replace: Iterable[str] = ()) -> tuple[int, list[str]]:
    """Copy the messages of ``in_path`` and add the output messages, streamed.

    ``topics`` are the output topics (name, type), each added when its first message comes (a topic
    without messages is not in the recording); ``outputs`` yields
    (recording time [ns], index into ``topics``, CDR bytes) sorted by time,
    and is consumed as the input is copied, so neither side is held in
    memory. An output message is written right after the input message
    recorded at the same time (the one it answers). Input messages on a
    topic of ``replace`` are not copied (earlier outputs of the same kind,
    e.g. a recording of a live node). ``progress(done, total)`` counts the
    input messages copied, of all those to copy (the last call: every one
    copied). Returns the messages written and the topics replaced that the
    input held.
    """
    ts = jazzy_typestore()
    with atomic_directory(out_path) as tmp:
        return _write_recording(ts, in_path, _writer(tmp, storage), topics, iter(outputs), progress, set(replace))


def _write_recording(ts: Any, in_path: str | Path, writer: Any, topics: list[tuple[str, str]],
                     outputs: Iterator[tuple[int, int, bytes]], progress: Callable[[int, int], None] | None,
                     replace: set[str]) -> tuple[int, list[str]]:
    reader = open_recording(in_path)
    written = 0
    try:
        with writer:
            conns = {}
            replaced = sorted({c.topic for c in reader.connections if c.topic in replace})
            for c in reader.connections:
                if c.topic in replace:
                    continue
                qos = getattr(c.ext, "offered_qos_profiles", ()) or (_qos(),)
                conns[c.id] = writer.add_connection(c.topic, c.msgtype, typestore=ts, offered_qos_profiles=qos)
            outs: dict[int, Any] = {}                 # made on an output topic's first message: no empty topics

            def out(index: int) -> Any:
                if index not in outs:
                    topic, msgtype = topics[index]
                    outs[index] = writer.add_connection(topic, msgtype, typestore=ts, offered_qos_profiles=(_qos(),))
                return outs[index]
            copying = [c for c in reader.connections if c.id in conns]
            total = sum(c.msgcount for c in copying)   # progress counts the input messages copied, of these
            copied = 0
            pending = next(outputs, None)

            def flush(until: int, inclusive: bool) -> int:
                nonlocal pending
                count = 0
                while pending is not None and (pending[0] < until or (inclusive and pending[0] == until)):
                    writer.write(out(pending[1]), pending[0], pending[2])
                    count += 1
                    pending = next(outputs, None)
                return count

            for conn, log_time, raw in reader.messages(connections=copying):
                written += flush(log_time, False)
                writer.write(conns[conn.id], log_time, raw)
                written += 1 + flush(log_time, True)
                copied += 1
                if progress is not None and copied % 1024 == 0:
                    progress(copied, total)
            written += flush(2**63 - 1, True)
    finally:
        reader.close()
    if progress is not None:
        progress(copied, copied)
    return written, replaced


def write_messages(out_path: str | Path, items: Iterable[tuple[str, int, Any]], *, storage: str = "mcap",
                   typestore: Any = None) -> int:
    """Write (topic, log_time_ns, rosbags message) items, in time order, as a new recording."""
    ts = jazzy_typestore() if typestore is None else typestore
    with atomic_directory(out_path) as tmp:
        return _write_items(ts, _writer(tmp, storage), items)


def _write_items(ts: Any, writer: Any, items: Iterable[tuple[str, int, Any]]) -> int:
    conns: dict[str, Any] = {}
    count = 0
    with writer:
        for topic, log_time, msg in sorted(items, key=lambda item: item[1]):
            name = _absolute(topic)
            if name not in conns:
                conns[name] = writer.add_connection(name, msg.__msgtype__, typestore=ts,
                                                    offered_qos_profiles=(_qos(),))
            writer.write(conns[name], int(log_time), ts.serialize_cdr(msg, msg.__msgtype__))
            count += 1
    return count
