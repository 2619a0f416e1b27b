"""rosbag2 recordings (mcap or sqlite3) through rosbags: read, replay offline, write.

The typestore is pinned to ROS 2 Jazzy. Topic names are those of
docs/CONVENTIONS.md ("ROS interface"), configurable; a relative name matches the
recording's absolute one in the root namespace. Inputs are converted and
outputs built by the same functions as the live node's
(:mod:`~snake_statics_core.io.conversions`, :mod:`~snake_statics_core.io.messages`).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np
import numpy.typing as npt

from ..errors import DataFormatError, InputError
from ..params import RobotParams
from ..geometry import matrix_to_quaternion
from ..kinematics import chain_frames
from . import messages
from .cdr import CDR_TYPES, encode_outputs
from .messages import MATRIX_LABELS
from .outputs import atomic_directory
from .conversions import (make_estimate, measured_joints_from_message, measured_tip_from_message,
                          orientation_from_message, rejection_reason, select_orientation,
                          tensions_from_message)

__all__ = ["TopicNames", "Measurement", "Recording", "ReplayResult", "OutputStream", "read_recording", "replay",
           "write_recording", "write_messages", "encode_matrices", "jazzy_typestore", "STORAGE_FORMATS",
           "terminal_progress"]

STORAGE_FORMATS = ("mcap", "sqlite3")
FloatArray = npt.NDArray[np.float64]


def jazzy_typestore() -> Any:
    """The rosbags typestore of ROS 2 Jazzy."""
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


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


@dataclass(frozen=True)
class Measurement:
    """One measured_tip_pose or measured_joint_states message: recording time and stamp [ns], values.

    ``tip`` (3,) [m] or None; ``theta`` (n_joints,) [rad], NaN = not measured, or None.
    """

    log_time: int
    stamp: int
    tip: FloatArray | None
    theta: FloatArray | None


@dataclass(frozen=True)
class Recording:
    """What a recording holds for the estimator; tension rows in recording order.

    Attributes
    ----------
    tension_stamps : (n,) int [ns] header stamps of the accepted tension messages.
    tension_log_times : (n,) int [ns] recording times of those messages.
    tensions : (n, n_cables) [N]
    orientation_stamps : sorted list of int [ns]; orientations : (m, 4) q_wb.
    measured_tips : {stamp_ns: (3,) [m]}; measured_thetas : {stamp_ns: (n_joints,) [rad], NaN = not measured}.
    measurements : every accepted measurement message in recording order (for the force estimate).
    rejected : {reason: count} of tension/orientation messages that were not used.
    n_messages : int, every message in the recording.
    """

    tension_stamps: npt.NDArray[np.int64]
    tension_log_times: npt.NDArray[np.int64]
    tensions: FloatArray
    orientation_stamps: list[int]
    orientations: FloatArray
    measured_tips: dict[int, FloatArray]
    measured_thetas: dict[int, FloatArray]
    rejected: dict[str, int]
    n_messages: int
    source: str
    measurements: tuple[Measurement, ...] = ()


def _reader(path: Path):
    from rosbags.highlevel import AnyReader
    try:
        return AnyReader([path], default_typestore=jazzy_typestore())
    except Exception as err:                               # rosbags raises several kinds
        raise DataFormatError(f"{path}: not a readable rosbag2 recording: {err}") from err


def _count(rejected: dict[str, int], reason: str) -> None:
    key = rejection_reason(reason)
    rejected[key] = rejected.get(key, 0) + 1


def read_recording(path: str | Path, *, n_cables: int, n_joints: int,
                   topics: TopicNames = TopicNames()) -> Recording:
    """Read the estimator's inputs (and any measured ground truth) from a recording.

    Raises
    ------
    DataFormatError
        Not a recording, truncated/corrupt data, no tension topic, or a topic
        of the wrong type. Bad individual messages are counted in ``rejected``.
    """
    path = Path(path)
    if not path.exists():
        raise DataFormatError(f"{path}: no such recording")
    reader = _reader(path)
    rejected: dict[str, int] = {}
    t_stamps: list[int] = []
    t_log: list[int] = []
    t_vals: list[FloatArray] = []
    o_pairs: list[tuple[int, FloatArray]] = []
    measurements: list[Measurement] = []
    tips: dict[int, FloatArray] = {}
    thetas: dict[int, FloatArray] = {}
    names = {k: topics.absolute(k) for k in EXPECTED_TYPES}
    try:
        reader.open()
    except Exception as err:
        raise DataFormatError(f"{path}: cannot open the recording: {err}") from err
    n_messages = 0
    try:
        by_topic = {c.topic: c for c in reader.connections}
        if names["cable_tensions"] not in by_topic:
            raise DataFormatError(f"{path}: no topic {names['cable_tensions']} in the recording "
                                  f"(topics: {', '.join(sorted(by_topic)) or 'none'})")
        for key, topic in names.items():
            conn = by_topic.get(topic)
            if conn is not None and conn.msgtype != EXPECTED_TYPES[key]:
                raise DataFormatError(f"{path}: topic {topic} has type {conn.msgtype}, expected {EXPECTED_TYPES[key]}")
        wanted = [c for c in reader.connections if c.topic in names.values()]
        n_messages = sum(c.msgcount for c in reader.connections)
        last_stamp = -1
        seen: set[int] = set()
        for conn, log_time, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == names["cable_tensions"]:
                try:
                    stamp, t = tensions_from_message(msg, n_cables)
                    if stamp in seen:
                        raise InputError("cable_tensions: duplicate stamp")
                    if stamp < last_stamp:
                        raise InputError("cable_tensions: stamp earlier than the previous tension message "
                                         "(out of order)")
                except InputError as err:
                    _count(rejected, str(err))
                    continue
                seen.add(stamp)
                last_stamp = stamp
                t_stamps.append(stamp)
                t_log.append(log_time)
                t_vals.append(t)
            elif conn.topic == names["base_orientation"]:
                try:
                    stamp, q, _ = orientation_from_message(msg)
                except InputError as err:
                    _count(rejected, str(err))
                    continue
                o_pairs.append((stamp, q))
            elif conn.topic == names["measured_tip_pose"]:
                try:
                    stamp, tip = measured_tip_from_message(msg)
                except InputError as err:
                    _count(rejected, str(err))
                    continue
                tips[stamp] = tip
                measurements.append(Measurement(int(log_time), stamp, tip, None))
            else:
                try:
                    stamp, row = measured_joints_from_message(msg, n_joints)
                except InputError as err:
                    _count(rejected, str(err))
                    continue
                thetas[stamp] = row
                measurements.append(Measurement(int(log_time), stamp, None, row))
    except DataFormatError:
        raise
    except Exception as err:
        raise DataFormatError(f"{path}: truncated or corrupt recording: {err}") from err
    finally:
        reader.close()
    o_pairs.sort(key=lambda item: item[0])
    return Recording(
        np.array(t_stamps, dtype=np.int64), np.array(t_log, dtype=np.int64),
        np.array(t_vals, dtype=float).reshape(len(t_vals), n_cables),
        [s for s, _ in o_pairs], np.array([q for _, q in o_pairs]).reshape(len(o_pairs), 4),
        tips, thetas, rejected, n_messages, str(path), tuple(measurements))


@dataclass(frozen=True)
class ReplayResult:
    """Outcome of an offline replay: one row per accepted tension message.

    Attributes
    ----------
    stamps : (n,) int [ns]; theta : (n, n_joints) [rad]; tips : (n, 3) [m];
    converged : (n,) bool; orientations : (n, 4) q_wb used for each row;
    rejected : {reason: count} (inputs not used, rows without equilibrium);
    n_written : messages in the output recording;
    unstable : (n,) bool, converged to an unstable equilibrium.
    """

    stamps: npt.NDArray[np.int64]
    theta: FloatArray
    tips: FloatArray
    converged: npt.NDArray[np.bool_]
    orientations: FloatArray
    rejected: dict[str, int]
    n_written: int = 0
    unstable: npt.NDArray[np.bool_] | None = None


def pair_orientations(rec: Recording, default: FloatArray, max_age: float) -> tuple[FloatArray, npt.NDArray[np.bool_], dict[str, int]]:
    """q_wb for each tension row (latest at or before its stamp, else ``default``)."""
    q = np.tile(np.asarray(default, dtype=float), (len(rec.tension_stamps), 1))
    ok = np.ones(len(rec.tension_stamps), dtype=bool)
    rejected: dict[str, int] = {}
    for i, stamp in enumerate(rec.tension_stamps):
        try:
            j = select_orientation(rec.orientation_stamps, int(stamp), max_age)
        except InputError as err:
            ok[i] = False
            _count(rejected, str(err))
            continue
        if j is not None:
            q[i] = rec.orientations[j]
    return q, ok, rejected


def replay(in_path: str | Path, params: RobotParams, out_path: str | Path | None, *,
           topics: TopicNames = TopicNames(), storage: str = "mcap", solver: str = "newton",
           base_orientation: FloatArray = np.array([0.0, 0.0, 0.0, 1.0]), max_orientation_age: float = 1.0,
           gravity: bool = True, base_frame: str = "base_link", sigma_tip: float | None = None,
           sigma_theta: float | None = None, max_measurement_age: float = 0.1,
           progress: Callable[[int, int], None] | None = None) -> ReplayResult:
    """Solve every tension message of a recording and write the outputs next to the inputs.

    The new recording (``out_path``; None = do not write) holds every input
    message unchanged plus ``joint_states``, ``tip_pose``, ``backbone`` and
    ``tip_compliance`` for each solved tension message, stamped with its
    header stamp and recorded at its recording time, and, for every
    measured_tip_pose or measured_joint_states message, ``estimated_tip_wrench``
    and ``tip_wrench_covariance`` recorded at the measurement's time, as the
    live node publishes them (the node rate-limits tip_compliance; offline
    every estimate has one). ``sigma_tip`` [m] and ``sigma_theta`` [rad] are
    the measurement noise (None = not given: those measurements are counted
    as not estimated); a measurement pairs with the latest solved tension
    message at or before its stamp, at most ``max_measurement_age`` [s] older.
    """
    from ..compliance import tip_compliance
    from ..force_estimation import ForceStatus, estimate_measured_forces
    from ..statics import Load, gravity_in_base

    rec = read_recording(in_path, n_cables=params.n_cables, n_joints=params.n_joints, topics=topics)
    q, ok, rejected = pair_orientations(rec, base_orientation, max_orientation_age)
    for k, v in rec.rejected.items():
        rejected[k] = rejected.get(k, 0) + v
    g = gravity_in_base(q, params.gravity) if gravity else np.zeros((len(q), 3))
    theta = np.full((len(q), params.n_joints), np.nan)
    converged = np.zeros(len(q), dtype=bool)
    unstable = np.zeros(len(q), dtype=bool)
    idx = np.flatnonzero(ok)
    if idx.size:
        batch = _solve_recording(params, rec.tensions[idx], g[idx], solver)
        theta[idx] = batch.theta
        converged[idx] = batch.converged
        unstable[idx] = batch.unstable & batch.converged
        failed = int(np.count_nonzero(~batch.converged))
        if failed:
            rejected["no equilibrium for the tensions"] = failed
    tips = np.full((len(q), 3), np.nan)
    ok_rows = np.flatnonzero(converged)
    streams: list[OutputStream] = []
    ts = jazzy_typestore() if out_path is not None else None
    if ok_rows.size:
        frames = chain_frames(params, theta[ok_rows])
        tips[ok_rows] = frames.tip
        if out_path is not None:
            n_ok = ok_rows.size
            quats = matrix_to_quaternion(frames.rotations)
            backbone = np.concatenate([np.zeros((n_ok, 1, 3)), frames.positions, frames.tip[:, None, :]], axis=1)
            path_q = np.concatenate([np.tile([0.0, 0.0, 0.0, 1.0], (n_ok, 1, 1)), quats, quats[:, -1:, :]], axis=1)
            template = make_estimate(params, theta[ok_rows[0]], int(rec.tension_stamps[ok_rows[0]]))
            outputs = encode_outputs(ts, template, base_frame, rec.tension_stamps[ok_rows], theta[ok_rows],
                                     backbone, path_q)
            times = rec.tension_log_times[ok_rows]
            streams += [OutputStream(topics.absolute(key), msgtype, times, outputs[key])
                        for key, msgtype in CDR_TYPES.items()]
            C = tip_compliance(params, Load(rec.tensions[ok_rows], g[ok_rows]), theta[ok_rows], frames=frames)
            streams.append(OutputStream(topics.absolute("tip_compliance"), "std_msgs/msg/Float64MultiArray", times,
                                        encode_matrices(ts, C, MATRIX_LABELS["tip_compliance"])))
    if rec.measurements:
        forces = estimate_measured_forces(
            params, rec.tension_stamps[ok_rows], rec.tensions[ok_rows], g[ok_rows],
            [(m.stamp, m.tip, m.theta) for m in rec.measurements], sigma_tip=sigma_tip, sigma_theta=sigma_theta,
            max_age=max_measurement_age, solver=solver)
        done = [(m, f) for m, f in zip(rec.measurements, forces) if f.status is ForceStatus.ESTIMATED]
        for f in forces:
            if f.status is not ForceStatus.ESTIMATED:
                key = f"estimated_tip_wrench: {f.status.value}"
                rejected[key] = rejected.get(key, 0) + 1
        if done and out_path is not None:
            types = messages.rosbags_types(ts)
            times = np.array([m.log_time for m, _ in done], dtype=np.int64)
            wrench = [bytes(ts.serialize_cdr(messages.tip_wrench(types, f.stamp, base_frame, f.force),
                                             "geometry_msgs/msg/WrenchStamped")) for _, f in done]
            cov = encode_matrices(ts, np.array([f.covariance for _, f in done]),
                                  MATRIX_LABELS["tip_wrench_covariance"])
            streams += [OutputStream(topics.absolute("estimated_tip_wrench"), "geometry_msgs/msg/WrenchStamped",
                                     times, wrench),
                        OutputStream(topics.absolute("tip_wrench_covariance"), "std_msgs/msg/Float64MultiArray",
                                     times, cov)]
    n_written = 0
    if out_path is not None:
        n_written = write_recording(in_path, out_path, streams, storage=storage, progress=progress)
    return ReplayResult(rec.tension_stamps, theta, tips, converged, q, rejected, n_written, unstable)


def encode_matrices(typestore: Any, matrices: FloatArray, labels: tuple[str, str]) -> list[bytes]:
    """CDR of std_msgs/Float64MultiArray 3 x 3 matrices (n, 3, 3): the 9 doubles end each message.

    The layout (labels, sizes, strides) is the same for all, so one message is
    serialised by rosbags and its last 72 bytes are replaced; the first is
    checked against rosbags' own bytes.
    """
    matrices = np.asarray(matrices, dtype=np.float64).reshape(-1, 9)
    if not len(matrices):
        return []
    types = messages.rosbags_types(typestore)
    msgtype = "std_msgs/msg/Float64MultiArray"
    first = bytes(typestore.serialize_cdr(messages.matrix3(types, matrices[0], labels), msgtype))
    head = np.frombuffer(first[:-72], dtype=np.uint8)
    buf = np.empty((len(matrices), len(first)), dtype=np.uint8)
    buf[:, :-72] = head
    buf[:, -72:] = matrices.astype("<f8").view(np.uint8).reshape(len(matrices), 72)
    if buf[0].tobytes() != first:
        raise RuntimeError("batched CDR of std_msgs/Float64MultiArray differs from rosbags' serialisation")
    return [row.tobytes() for row in buf]


def _solve_recording(params: RobotParams, tensions: FloatArray, gravity: FloatArray, solver: str,
                     stride: int = 8):
    """Batched solves of a recording's samples in time order.

    Recordings change slowly, so every ``stride``-th sample is solved from the
    shape without gravity and the others start from the solution of the
    seed before them; any that then fail are solved again cold. Where the
    equilibrium is unique (the tests check it) that is what cold solves give,
    in fewer iterations.
    """
    from ..solvers import BatchSolveResult, solve_batch
    n = tensions.shape[0]
    if solver != "newton" or n < 4 * stride:
        return solve_batch(params, tensions, gravity, solver=solver)
    seeds = np.arange(0, n, stride)
    first = solve_batch(params, tensions[seeds], gravity[seeds], solver=solver)
    seed_of = (np.arange(n) // stride) * stride
    start = first.theta[np.searchsorted(seeds, seed_of)]
    rest = np.setdiff1d(np.arange(n), seeds)
    usable = first.converged[np.searchsorted(seeds, seed_of[rest])]
    theta = np.empty((n, params.n_joints))
    conv = np.zeros(n, dtype=bool)
    unstable = np.zeros(n, dtype=bool)
    iters = np.zeros(n, dtype=np.int64)
    resid = np.full(n, np.nan)
    msgs = [""] * n

    def take(rows, res):
        theta[rows], conv[rows], iters[rows], resid[rows] = res.theta, res.converged, res.iterations, res.residual
        unstable[rows] = res.unstable
        for r, m in zip(rows, res.messages):
            msgs[r] = m

    take(seeds, first)
    warm_rows = rest[usable]
    if warm_rows.size:
        take(warm_rows, solve_batch(params, tensions[warm_rows], gravity[warm_rows], solver=solver,
                                    theta0=start[warm_rows]))
    cold_rows = np.concatenate([rest[~usable], warm_rows[~conv[warm_rows]]])
    if cold_rows.size:
        take(cold_rows, solve_batch(params, tensions[cold_rows], gravity[cold_rows], solver=solver))
    return BatchSolveResult(theta, conv, iters, resid, tuple(msgs), first.solver, unstable)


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


@dataclass(frozen=True)
class OutputStream:
    """Messages of one output topic to add to a recording: CDR ``data``, one per entry of ``log_times`` [ns]."""

    topic: str
    msgtype: str
    log_times: npt.NDArray[np.int64]
    data: list[bytes]


def write_recording(in_path: str | Path, out_path: str | Path, streams: list[OutputStream], *,
                    storage: str = "mcap", progress: Callable[[int, int], None] | None = None) -> int:
    """Copy every message of ``in_path`` and add the output streams; returns the messages written.

    An output message is written right after the input message recorded at
    the same time (the one it answers), streams in the given order.
    """
    ts = jazzy_typestore()
    with atomic_directory(out_path) as tmp:
        return _write_recording(ts, in_path, _writer(tmp, storage), streams, progress)


def _write_recording(ts: Any, in_path: str | Path, writer: Any, streams: list[OutputStream],
                     progress: Callable[[int, int], None] | None) -> int:
    reader = _reader(Path(in_path))
    reader.open()
    written = 0
    try:
        with writer:
            conns = {}
            for c in reader.connections:
                qos = getattr(c.ext, "offered_qos_profiles", ()) or (_qos(),)
                conns[c.id] = writer.add_connection(c.topic, c.msgtype, typestore=ts, offered_qos_profiles=qos)
            outs = [writer.add_connection(st.topic, st.msgtype, typestore=ts, offered_qos_profiles=(_qos(),))
                    for st in streams]
            all_times = np.concatenate([np.asarray(st.log_times, dtype=np.int64) for st in streams]) \
                if streams else np.zeros(0, dtype=np.int64)
            which = np.concatenate([np.full(len(st.log_times), i) for i, st in enumerate(streams)]) \
                if streams else np.zeros(0, dtype=np.int64)
            offset = np.concatenate([np.arange(len(st.log_times)) for st in streams]) \
                if streams else np.zeros(0, dtype=np.int64)
            order = np.lexsort((which, all_times))             # by time, then stream
            times = [int(t) for t in all_times[order]]
            items = list(zip(which[order].tolist(), offset[order].tolist()))
            total = reader.message_count + len(times)
            k = 0

            def flush(until: int, inclusive: bool) -> int:
                nonlocal k
                count = 0
                while k < len(times) and (times[k] < until or (inclusive and times[k] == until)):
                    s_i, j = items[k]
                    writer.write(outs[s_i], times[k], streams[s_i].data[j])
                    count += 1
                    k += 1
                return count

            for conn, log_time, raw in reader.messages():
                written += flush(log_time, False)
                writer.write(conns[conn.id], log_time, raw)
                written += 1 + flush(log_time, True)
                if progress is not None and written % 4096 < 4:
                    progress(written, total)
            written += flush(2**63 - 1, True)
    finally:
        reader.close()
    if progress is not None:
        progress(written, written)
    return written


def terminal_progress(done: int, total: int) -> None:
    """A one-line progress bar on stderr (only on a terminal)."""
    if not sys.stderr.isatty():
        return
    width = 40
    frac = 0.0 if total <= 0 else min(1.0, done / total)
    sys.stderr.write(f"\r[{'#' * int(frac * width):<{width}}] {done}/{total} messages")
    if done >= total:
        sys.stderr.write("\n")
    sys.stderr.flush()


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
