"""Batched CDR encoding of the estimator's outputs for recordings.

Every output message of one replay has the same layout (same frame, joint
names and path length), so the bytes of one message, serialised by rosbags
from the shared message builders, serve as a template: the numeric fields
are written into copies of it for all samples at once. The first message of
every batch is checked byte for byte against rosbags' own serialisation of
the builders' message, so the fast path can only ever write what the slow
path would.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import numpy.typing as npt

from . import messages
from .conversions import Estimate

__all__ = ["encode_outputs", "CDR_TYPES"]

CDR_TYPES = {"joint_states": "sensor_msgs/msg/JointState", "tip_pose": "geometry_msgs/msg/PoseStamped",
             "backbone": "nav_msgs/msg/Path"}


class _Layout:
    """Offsets of the fields of a fixed-layout CDR payload (after the 4-byte encapsulation)."""

    def __init__(self) -> None:
        self.pos = 0
        self.fields: dict[str, list[int]] = {}

    def _align(self, n: int) -> None:
        self.pos = (self.pos + n - 1) & -n

    def scalar(self, name: str, size: int) -> None:
        self._align(size)
        self.fields.setdefault(name, []).append(self.pos)
        self.pos += size

    def string(self, text: str) -> None:
        self._align(4)
        self.pos += 4 + len(text.encode()) + 1

    def count(self) -> None:
        self._align(4)
        self.pos += 4

    def doubles(self, name: str, n: int) -> None:
        self.count()
        if n:
            self._align(8)
            self.fields.setdefault(name, []).append(self.pos)
            self.pos += 8 * n

    def header(self, frame_id: str) -> None:
        self.scalar("sec", 4)
        self.scalar("nanosec", 4)
        self.string(frame_id)

    def pose(self) -> None:
        for name in ("px", "py", "pz", "qx", "qy", "qz", "qw"):
            self.scalar(name, 8)


def _joint_state_layout(est: Estimate, frame_id: str) -> _Layout:
    lay = _Layout()
    lay.header(frame_id)
    lay.count()
    for name in est.joint_names:
        lay.string(name)
    lay.doubles("position", len(est.theta))
    lay.doubles("velocity", 0)
    lay.doubles("effort", 0)
    return lay


def _pose_stamped_layout(frame_id: str) -> _Layout:
    lay = _Layout()
    lay.header(frame_id)
    lay.pose()
    return lay


def _path_layout(est: Estimate, frame_id: str) -> _Layout:
    lay = _Layout()
    lay.header(frame_id)
    lay.count()
    for _ in range(len(est.backbone)):
        lay.header(frame_id)
        lay.pose()
    return lay


def _put(buf: np.ndarray, offset: int, values: np.ndarray, dtype: str) -> None:
    vals = np.ascontiguousarray(values, dtype=dtype)
    n = buf.shape[0]
    width = vals.dtype.itemsize * (vals.size // n)
    buf[:, 4 + offset: 4 + offset + width] = vals.view(np.uint8).reshape(n, width)


def encode_outputs(typestore: Any, template: Estimate, frame_id: str, stamps: npt.NDArray[np.int64],
                   theta: np.ndarray, backbone: np.ndarray, orientations: np.ndarray) -> dict[str, list[bytes]]:
    """CDR bytes of joint_states, tip_pose and backbone for every sample.

    Parameters
    ----------
    template : the first sample's Estimate (its messages, serialised by rosbags, are the templates).
    stamps : (n,) [ns]; theta : (n, n_joints) [rad];
    backbone : (n, n_links + 2, 3) [m]; orientations : (n, n_links + 2, 4), the path's poses.
    """
    types = messages.rosbags_types(typestore)
    builders: dict[str, Callable[..., Any]] = {"joint_states": messages.joint_state, "tip_pose": messages.tip_pose,
                                               "backbone": messages.backbone}
    layouts = {"joint_states": _joint_state_layout(template, frame_id), "tip_pose": _pose_stamped_layout(frame_id),
               "backbone": _path_layout(template, frame_id)}
    n = len(stamps)
    sec = (stamps // 1_000_000_000).astype("<i4")
    nsec = (stamps % 1_000_000_000).astype("<u4")
    tip, tip_q = backbone[:, -1, :], orientations[:, -1, :]
    out: dict[str, list[bytes]] = {}
    for key, layout in layouts.items():
        reference = bytes(typestore.serialize_cdr(builders[key](types, template, frame_id), CDR_TYPES[key]))
        if len(reference) != 4 + layout.pos:
            raise RuntimeError(f"CDR layout of {CDR_TYPES[key]} does not match rosbags' ({len(reference)} bytes)")
        buf = np.tile(np.frombuffer(reference, dtype=np.uint8), (n, 1))
        f = layout.fields
        for off in f["sec"]:
            _put(buf, off, sec, "<i4")
        for off in f["nanosec"]:
            _put(buf, off, nsec, "<u4")
        if key == "joint_states":
            _put(buf, f["position"][0], theta, "<f8")
        elif key == "tip_pose":
            for name, col in zip(("px", "py", "pz"), tip.T):
                _put(buf, f[name][0], col, "<f8")
            for name, col in zip(("qx", "qy", "qz", "qw"), tip_q.T):
                _put(buf, f[name][0], col, "<f8")
        else:
            for name, axis in zip(("px", "py", "pz"), range(3)):
                for i, off in enumerate(f[name]):
                    _put(buf, off, backbone[:, i, axis], "<f8")
            for name, axis in zip(("qx", "qy", "qz", "qw"), range(4)):
                for i, off in enumerate(f[name]):
                    _put(buf, off, orientations[:, i, axis], "<f8")
        if n and buf[0].tobytes() != reference:
            raise RuntimeError(f"batched CDR of {CDR_TYPES[key]} differs from rosbags' serialisation")
        out[key] = [row.tobytes() for row in buf]
    return out
