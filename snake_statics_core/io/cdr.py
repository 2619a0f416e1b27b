"""CDR: the batched encoding of the estimator's outputs (joint_states, tip_pose, backbone). (The tension
input, sensor_msgs/JointState, is read from its bytes by :class:`~snake_statics_core.io.conversions.TensionInput`,
compiled in ``io/cdrread.c``.)

Every output message of one robot and frame has the same layout (same frame
name, joint names and path length), so the bytes of one message, serialised
by rosbags from the shared message builders (:mod:`.messages`), serve as a
template: the stamps and the numbers are written into copies of it, for all
samples at once. The layout is checked against rosbags' serialisation when
an encoder is made, so the fast path can only write what the builders'
messages serialise to. The live node publishes these bytes and the offline
replay records them: one encoding for both.
"""

from __future__ import annotations

import struct
from collections.abc import Collection
from typing import TYPE_CHECKING, Any, Callable, NamedTuple

import numpy as np
import numpy.typing as npt

from . import messages

if TYPE_CHECKING:                   # the estimator's record, read field by field (io imports no application)
    from ..app.estimates import Estimate

__all__ = ["OutputEncoder", "CommandEncoder", "encode_outputs", "encode_matrices", "CDR_TYPES", "COVARIANCE_TYPE"]

CDR_TYPES = {"joint_states": "sensor_msgs/msg/JointState", "tip_pose": "geometry_msgs/msg/PoseStamped",
             "backbone": "nav_msgs/msg/Path"}
COVARIANCE_TYPE = "geometry_msgs/msg/PoseWithCovarianceStamped"


class _Layout:
    """Offsets, in the CDR payload (after the 4-byte encapsulation), of a message's numbers."""

    def __init__(self) -> None:
        self.pos = 0
        self.sec: list[int] = []
        self.nanosec: list[int] = []
        self.doubles: list[int] = []          # in the order the values are supplied

    def _align(self, n: int) -> None:
        self.pos = (self.pos + n - 1) & -n

    def _int(self, into: list[int]) -> None:
        self._align(4)
        into.append(self.pos)
        self.pos += 4

    def double(self) -> None:
        self._align(8)
        self.doubles.append(self.pos)
        self.pos += 8

    def string(self, text: str) -> None:
        self._align(4)
        self.pos += 4 + len(text.encode()) + 1

    def count(self) -> None:
        self._align(4)
        self.pos += 4

    def double_sequence(self, n: int) -> None:
        self.count()
        for _ in range(n):
            self.double()

    def header(self, frame_id: str) -> None:
        self._int(self.sec)
        self._int(self.nanosec)
        self.string(frame_id)

    def pose(self) -> None:                   # position x, y, z; orientation x, y, z, w
        for _ in range(7):
            self.double()


def _layouts(template: Estimate, frame_id: str) -> dict[str, _Layout]:
    js = _Layout()
    js.header(frame_id)
    js.count()
    for name in template.joint_names:
        js.string(name)
    js.double_sequence(len(template.theta))
    js.double_sequence(0)
    js.double_sequence(0)
    tip = _Layout()
    tip.header(frame_id)
    tip.pose()
    path = _Layout()
    path.header(frame_id)
    path.count()
    for _ in range(len(template.backbone)):
        path.header(frame_id)
        path.pose()
    out = {"joint_states": js, "tip_pose": tip, "backbone": path}
    if template.tip_covariance is not None:
        cov = _Layout()
        cov.header(frame_id)
        cov.pose()
        for _ in range(36):
            cov.double()
        out["tip_pose_with_covariance"] = cov
    return out


class OutputEncoder:
    """Encodes joint_states, tip_pose, backbone (and, when the template has a covariance,
    tip_pose_with_covariance) for one robot and frame, many times."""

    def __init__(self, typestore: Any, template: Estimate, frame_id: str) -> None:
        types = messages.rosbags_types(typestore)
        builders: dict[str, Callable[..., Any]] = {"joint_states": messages.joint_state,
                                                   "tip_pose": messages.tip_pose, "backbone": messages.backbone,
                                                   "tip_pose_with_covariance": messages.tip_pose_with_covariance}
        msgtypes = {**CDR_TYPES, "tip_pose_with_covariance": COVARIANCE_TYPE}
        self._layouts = _layouts(template, frame_id)
        self._templates: dict[str, np.ndarray] = {}
        self._index: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, int, int]] = {}
        for key, layout in self._layouts.items():
            reference = bytes(typestore.serialize_cdr(builders[key](types, template, frame_id), msgtypes[key]))
            if len(reference) != 4 + layout.pos:
                raise RuntimeError(f"CDR layout of {msgtypes[key]} does not match rosbags' ({len(reference)} bytes)")
            self._templates[key] = np.frombuffer(reference, dtype=np.uint8)
            payload = layout.pos
            self._index[key] = (np.array(layout.sec) // 4, np.array(layout.nanosec) // 4,
                                np.array(layout.doubles, dtype=np.intp) // 8, payload // 8 * 8, payload // 4 * 4)
        self._wanted_cache: dict[tuple[frozenset[str] | None, bool], list[str]] = {}
        # the row path: where an output has one stamp and its doubles in one run (joint_states, tip_pose,
        # tip_pose_with_covariance), two struct calls write them (_Row)
        self._runs: dict[str, _Row] = {key: _Row(self._templates[key].tobytes(), layout)
                                       for key, layout in self._layouts.items()
                                       if _Row.fits(self._templates[key].tobytes(), layout)}
        if "tip_pose" not in self._runs:
            raise RuntimeError("CDR layout of geometry_msgs/msg/PoseStamped: not one stamp and 7 doubles in a "
                               "row, little-endian")
        self._row: dict[str, tuple[bytearray, np.ndarray, np.ndarray, tuple[np.ndarray, ...]]] = {}
        for key, template_bytes in self._templates.items():
            if key in self._runs:
                continue
            buf = bytearray(template_bytes.tobytes())
            i_sec, i_nsec, i_dbl, n8, n4 = self._index[key]
            self._row[key] = (buf, np.frombuffer(buf, dtype="<u4", count=n4 // 4, offset=4),
                              np.frombuffer(buf, dtype="<f8", count=n8 // 8, offset=4), self._index[key])
        q_path = template.path_orientations
        cov = None if template.tip_covariance is None else np.asarray(template.tip_covariance)[None]
        check = self.encode(np.array([template.stamp_ns]), template.theta[None, :], template.backbone[None],
                            q_path[None], cov)
        twice = self.encode(np.array([template.stamp_ns] * 2), np.repeat(template.theta[None, :], 2, axis=0),
                            np.repeat(template.backbone[None], 2, axis=0), np.repeat(q_path[None], 2, axis=0),
                            None if cov is None else np.repeat(cov, 2, axis=0))
        for key, data in check.items():              # the row path, and the batch path, against rosbags
            if data[0] != self._templates[key].tobytes() or twice[key][1] != data[0]:
                raise RuntimeError(f"batched CDR of {msgtypes[key]} differs from rosbags' serialisation")

    def encode(self, stamps: npt.NDArray[np.int64], theta: np.ndarray, backbone: np.ndarray,
               orientations: np.ndarray, covariances: np.ndarray | None = None,
               keys: Collection[str] | None = None) -> dict[str, list[bytes]]:
        """CDR bytes of the outputs for every sample.

        stamps : (n,) [ns]; theta : (n, n_joints) [rad];
        backbone : (n, n_links + 2, 3) [m]; orientations : (n, n_links + 2, 4), the path's poses;
        covariances : (n, 6, 6) tip-pose covariances, for tip_pose_with_covariance (None = not encoded);
        keys : the outputs to encode (None = all).
        """
        stamps = np.asarray(stamps, dtype=np.int64)
        n = len(stamps)
        if n == 1:                                       # one row (the live node's): into the kept buffers
            return self.encode_one(int(stamps[0]), theta, backbone, orientations, covariances, keys)
        wanted = self._wanted(keys, covariances is not None)
        if n and not (stamps.min() > 0 and stamps.max() < (_INT32_MAX + 1) * 1_000_000_000):
            raise ValueError("an output stamp must be a builtin_interfaces/Time after the epoch (sec an int32): "
                             "the outputs carry their input's stamp, never another")
        sec = (stamps // 1_000_000_000).astype(np.int32)
        nsec = (stamps % 1_000_000_000).astype(np.uint32)
        out: dict[str, list[bytes]] = {}
        for key in wanted:
            i_sec, i_nsec, i_dbl, n8, n4 = self._index[key]
            buf = np.tile(self._templates[key], (n, 1))
            words = buf[:, 4:4 + n4].view("<u4")
            words[:, i_sec] = sec.view(np.uint32)[:, None]
            words[:, i_nsec] = nsec[:, None]
            buf[:, 4:4 + n8].view("<f8")[:, i_dbl] = self._values(key, n, theta, backbone, orientations, covariances)
            out[key] = [row.tobytes() for row in buf]
        return out

    def encode_one(self, stamp: int, theta: np.ndarray, backbone: np.ndarray, orientations: np.ndarray,
                   covariances: np.ndarray | None = None, keys: Collection[str] | None = None) -> dict[str, list[bytes]]:
        """:meth:`encode` of one sample stamped ``stamp`` [ns] (the arrays of a batch of one, as there): the numbers
        written into one kept copy of each template (the same offsets and the same bytes as the batch's;
        tests/test_replay.py holds them equal)."""
        out: dict[str, list[bytes]] = {}
        tip: list[float] | None = None
        for key in self._wanted(keys, covariances is not None):
            run = self._runs.get(key)
            if run is None:                                  # (the backbone: a stamp and a pose per point)
                buf, words, doubles, (i_sec, i_nsec, i_dbl, _, _) = self._row[key]
                sec, nsec = divmod(stamp, 1_000_000_000)
                words[i_sec] = sec & 0xFFFFFFFF              # int32 seconds as their two's-complement word
                words[i_nsec] = nsec
                doubles[i_dbl] = self._values(key, 1, theta, backbone, orientations, covariances)[0]
                out[key] = [bytes(buf)]
                continue
            if key == "joint_states":                        # one header, then the doubles one after another
                numbers = theta[0].tolist()
            else:
                if tip is None:
                    tip = backbone[0, -1].tolist() + orientations[0, -1].tolist()
                numbers = tip if key == "tip_pose" else tip + np.ravel(covariances[0]).tolist()
            out[key] = [run.encode(stamp, numbers)]
        return out

    def _wanted(self, keys: Collection[str] | None, covariance: bool) -> list[str]:
        """The outputs to encode, in the templates' order: ``keys`` (None = all), the covariance's if given
        (kept for each set of keys: the node asks with the same few sets again and again)."""
        known = keys if keys is None or isinstance(keys, frozenset) else frozenset(keys)
        hit = self._wanted_cache.get((known, covariance))
        if hit is None:
            hit = [key for key in self._templates if (keys is None or key in keys)
                   and (key != "tip_pose_with_covariance" or covariance)]
            if len(self._wanted_cache) < 64:
                self._wanted_cache[(known, covariance)] = hit
        return hit

    @staticmethod
    def _values(key: str, n: int, theta: np.ndarray, backbone: np.ndarray, orientations: np.ndarray,
                covariances: np.ndarray | None) -> np.ndarray:
        """The doubles of output ``key`` for n samples, (n, count), in the layout's order."""
        if key == "joint_states":
            return np.asarray(theta, dtype=np.float64).reshape(n, -1)
        if key == "backbone":
            return np.concatenate([backbone, orientations], axis=2).reshape(n, -1)
        tip = np.concatenate([backbone[:, -1, :], orientations[:, -1, :]], axis=1)
        if key == "tip_pose":
            return tip
        assert covariances is not None
        return np.concatenate([tip, np.asarray(covariances, dtype=np.float64).reshape(n, 36)], axis=1)

def encode_outputs(typestore: Any, template: Estimate, frame_id: str, stamps: npt.NDArray[np.int64],
                   theta: np.ndarray, backbone: np.ndarray, orientations: np.ndarray) -> dict[str, list[bytes]]:
    """CDR bytes of joint_states, tip_pose and backbone for every sample (see :class:`OutputEncoder`)."""
    return OutputEncoder(typestore, template, frame_id).encode(stamps, theta, backbone, orientations)


def encode_matrices(typestore: Any, matrices: np.ndarray, labels: tuple[str, str]) -> list[bytes]:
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


class _Row:
    """One message of a fixed layout, one stamp and then its doubles in one run (little-endian, as rosbags
    writes them): rosbags' bytes of it as the template, the stamp and the doubles written into a kept copy with
    two struct calls. :meth:`fits` says whether a layout is of that form."""

    def __init__(self, reference: bytes, layout: _Layout) -> None:
        if not self.fits(reference, layout):
            raise RuntimeError(f"CDR layout: not one stamp and its doubles in a row, little-endian, as rosbags' "
                               f"{len(reference)} bytes")
        self._buf = bytearray(reference)
        self._at_stamp, self._at_values = 4 + layout.sec[0], 4 + layout.doubles[0]
        self._values = struct.Struct(f"<{len(layout.doubles)}d")

    @staticmethod
    def fits(reference: bytes, layout: _Layout) -> bool:
        i = layout.doubles
        return (len(reference) == 4 + layout.pos and reference[1] == 1 and len(layout.sec) == 1
                and layout.nanosec == [layout.sec[0] + 4] and len(i) > 0
                and i == list(range(i[0], i[0] + 8 * len(i), 8)))

    def encode(self, stamp: int, values: list[float]) -> bytes:
        sec, nsec = divmod(stamp, 1_000_000_000)
        _STAMP.pack_into(self._buf, self._at_stamp, sec, nsec)
        self._values.pack_into(self._buf, self._at_values, *values)
        return bytes(self._buf)


class CommandEncoder:
    """Encodes the inverse's outputs for one frame and set of cable names, many times: ``tension_command``
    (sensor_msgs/JointState: ``name`` = the cables, ``effort`` = tensions [N]) and ``tip_pose_command``
    (geometry_msgs/PoseStamped), the bytes :func:`~.messages.tension_command` and :func:`~.messages.pose_stamped`
    serialise to (checked against rosbags for two sets of values when made)."""

    def __init__(self, typestore: Any, frame_id: str, names: Collection[str]) -> None:
        types = messages.rosbags_types(typestore)
        names = list(names)
        command = _Layout()
        command.header(frame_id)
        command.count()
        for name in names:
            command.string(name)
        command.double_sequence(0)
        command.double_sequence(0)
        command.double_sequence(len(names))
        tip = _Layout()
        tip.header(frame_id)
        tip.pose()

        def reference(stamp: int, tensions: list[float], pose: list[float]) -> tuple[bytes, bytes]:
            return (bytes(typestore.serialize_cdr(messages.tension_command(types, stamp, frame_id, names, tensions),
                                                  "sensor_msgs/msg/JointState")),
                    bytes(typestore.serialize_cdr(messages.pose_stamped(types, stamp, frame_id, pose[:3], pose[3:]),
                                                  "geometry_msgs/msg/PoseStamped")))

        first = reference(1, [1.0] * len(names), [0.0] * 6 + [1.0])
        self._command, self._tip = _Row(first[0], command), _Row(first[1], tip)
        stamp, tensions, pose = 1_700_000_000_123_456_789, [0.5 + k for k in range(len(names))], \
            [0.01, -0.02, 0.13, 0.1, -0.2, 0.3, 0.9]
        if self.encode(stamp, tensions, pose[:3], pose[3:]) != reference(stamp, tensions, pose):
            raise RuntimeError("CDR of tension_command or tip_pose_command differs from rosbags' serialisation")

    def encode(self, stamp: int, tensions: Any, tip: Any, q: Any) -> tuple[bytes, bytes]:
        """(tension_command, tip_pose_command) stamped ``stamp`` [ns]: tensions (n_cables,) [N], the tip (3,) [m]
        and its orientation (x, y, z, w)."""
        return (self._command.encode(stamp, [float(v) for v in tensions]),
                self._tip.encode(stamp, [float(v) for v in tip] + [float(v) for v in q]))


_STAMP = struct.Struct("<iI")
_INT32_MAX = 2**31 - 1                   # the outputs' stamp (sec, nanosec), little-endian
