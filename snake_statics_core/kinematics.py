"""Link frames, backbone and tip pose of the rolling-joint chain, Eqs. (18)-(20).

Notation (frames of docs/CONVENTIONS.md, "Frames"; all in ``base_link``):

===========  =============================================  ======
symbol       name                                           unit
===========  =============================================  ======
p_i          centre of link i                               m
R_i          orientation of link i (columns: its x, y, z)   -
c_k          contact point of joint k                       m
w_k          rolling axis of joint k, R_k a_k               -
rho_k        distance p_k -> p_{k+1}: (L - 2R) cos(theta/2) + 2R   m
===========  =============================================  ======

Link k+1 sits at p_{k+1} = p_k + rho_k R_k n_k with n_k = sin(theta_k/2) b_k +
cos(theta_k/2) z (the paper's Eq. (19) with x_0, z_0 written out) and
R_{k+1} = R_k Rot(a_k, theta_k). Every function takes ``theta`` of shape
(..., n_joints): leading dimensions are samples.
"""

from __future__ import annotations

import functools
from itertools import accumulate
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .geometry import matrix_to_quaternion
from .params import RobotParams

__all__ = ["ChainFrames", "chain_frames", "joint_rotations", "tip_pose", "backbone_points"]

FloatArray = npt.NDArray[np.float64]
_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class ChainFrames:
    """Every frame of the chain for a batch of joint-angle vectors.

    Attributes
    ----------
    positions : (..., n_links, 3) [m] link centres p_i.
    rotations : (..., n_links, 3, 3) link orientations R_i.
    contacts : (..., n_joints, 3) [m] contact points c_k.
    axes : (..., n_joints, 3) rolling axes w_k (unit).
    tip : (..., 3) [m] tip point.
    """

    positions: FloatArray
    rotations: FloatArray
    contacts: FloatArray
    axes: FloatArray
    tip: FloatArray


def joint_rotations(params: RobotParams, theta: FloatArray) -> FloatArray:
    """Rot(a_k, theta_k) of every joint, (..., n_joints, 3, 3).

    Rodrigues' formula, Rot = cos I + (1 - cos) a a^T + sin [a]_x, with the
    per-joint constant matrices a a^T and [a]_x computed once.
    """
    theta = np.asarray(theta, dtype=float)[..., None, None]
    outer, skew = _axis_matrices(params)
    c = np.cos(theta)
    return c * np.eye(3) + (1.0 - c) * outer + np.sin(theta) * skew


@functools.lru_cache(maxsize=64)
def _axis_matrices(params: RobotParams) -> tuple[FloatArray, FloatArray]:
    a = params.joint_axes
    outer = a[:, :, None] * a[:, None, :]
    skew = np.zeros((len(a), 3, 3))
    skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = -a[:, 2], a[:, 1], -a[:, 0]
    skew[:, 1, 0], skew[:, 2, 0], skew[:, 2, 1] = a[:, 2], -a[:, 1], a[:, 0]
    return outer, skew


def chain_frames(params: RobotParams, theta: FloatArray) -> ChainFrames:
    """Compute all link frames (Eqs. (18)-(20)) for ``theta`` (..., n_joints) [rad].

    Vectorised over samples and joints; only the product of the joint
    rotations runs joint by joint.

    Examples
    --------
    >>> p = RobotParams(n_links=3, link_length=0.012, contact_radius=0.02,
    ...                 cable_radius=0.0075, orientation_angle=0.0, tip_offset=0.005)
    >>> round(float(chain_frames(p, np.zeros(2)).tip[2]), 6)   # 3 x 12 mm + 5 mm
    0.041
    """
    theta = np.asarray(theta, dtype=float)
    n, L, R = params.n_links, params.link_length, params.contact_radius
    rel = joint_rotations(params, theta)                            # (..., nj, 3, 3)
    rot = np.empty(theta.shape[:-1] + (n, 3, 3))
    rot[..., 0, :, :] = np.eye(3)                                   # Eq. (18): no rotation
    if theta.ndim == 1:                                             # Eq. (20)
        rot[1:] = list(accumulate(rel, np.matmul))
    else:
        rot[..., 1:, :, :] = np.stack(list(accumulate(np.moveaxis(rel, -3, 0), np.matmul)), axis=-3)
    half = theta / 2.0
    sh, ch = np.sin(half)[..., None], np.cos(half)[..., None]
    b = params.bend_directions                                       # (nj, 3), in the x-y plane
    parent = rot[..., :-1, :, :]
    bend_w = b[:, 0, None] * parent[..., :, 0] + b[:, 1, None] * parent[..., :, 1]   # R_k b_k
    z_w = parent[..., :, 2]                                          # R_k z
    n_w = sh * bend_w + ch * z_w                                     # R_k n_k
    rho = (L - 2.0 * R) * ch + 2.0 * R                               # Eq. (19), |(x0, z0)|
    pos = np.empty(theta.shape[:-1] + (n, 3))
    pos[..., 0, :] = (0.0, 0.0, params.base_offset + L / 2.0)       # Eq. (18): d_1
    np.cumsum(rho * n_w, axis=-2, out=pos[..., 1:, :])
    pos[..., 1:, :] += pos[..., :1, :]
    contacts = pos[..., :-1, :] + (L / 2.0 - R) * z_w + R * n_w
    a = params.joint_axes
    axes = a[:, 0, None] * parent[..., :, 0] + a[:, 1, None] * parent[..., :, 1]
    tip = pos[..., -1, :] + (L / 2.0 + params.tip_offset) * rot[..., -1, :, 2]
    return ChainFrames(pos, rot, contacts, axes, tip)


def tip_pose(params: RobotParams, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Tip position (..., 3) [m] and orientation (..., 4) as (x, y, z, w) in base_link."""
    frames = chain_frames(params, theta)
    return frames.tip, matrix_to_quaternion(frames.rotations[..., -1, :, :])


def backbone_points(params: RobotParams, theta: FloatArray) -> FloatArray:
    """Base origin, every link centre and the tip: (..., n_links + 2, 3) [m]."""
    frames = chain_frames(params, theta)
    batch = frames.tip.shape[:-1]
    origin = np.zeros(batch + (1, 3))
    return np.concatenate([origin, frames.positions, frames.tip[..., None, :]], axis=-2)
