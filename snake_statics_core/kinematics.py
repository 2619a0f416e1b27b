"""Link frames, backbone and tip pose of the rolling-joint chain, Eqs. (18)-(20).

Notation (frames of CONVENTIONS.md, "Frames"; all in ``base_link``):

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

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .geometry import axis_rotation, matrix_to_quaternion
from .params import RobotParams

__all__ = ["ChainFrames", "chain_frames", "tip_pose", "backbone_points"]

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


def chain_frames(params: RobotParams, theta: FloatArray) -> ChainFrames:
    """Compute all link frames (Eqs. (18)-(20)) for ``theta`` (..., n_joints) [rad].

    Examples
    --------
    >>> p = RobotParams(n_links=3, link_length=0.012, contact_radius=0.02,
    ...                 cable_radius=0.0075, orientation_angle=0.0, tip_offset=0.005)
    >>> round(float(chain_frames(p, np.zeros(2)).tip[2]), 6)   # 3 x 12 mm + 5 mm
    0.041
    """
    theta = np.asarray(theta, dtype=float)
    batch = theta.shape[:-1]
    n, L, R = params.n_links, params.link_length, params.contact_radius
    pos = np.empty(batch + (n, 3))
    rot = np.empty(batch + (n, 3, 3))
    contacts = np.empty(batch + (n - 1, 3))
    axes = np.empty(batch + (n - 1, 3))
    pos[..., 0, :] = (0.0, 0.0, params.base_offset + L / 2.0)     # Eq. (18): d_1
    rot[..., 0, :, :] = np.eye(3)
    for k in range(n - 1):
        a, b = params.joint_axes[k], params.bend_directions[k]
        half = theta[..., k, None] / 2.0
        n_local = np.sin(half) * b + np.cos(half) * _Z             # (..., 3)
        Rk = rot[..., k, :, :]
        rho = (L - 2.0 * R) * np.cos(half) + 2.0 * R                # Eq. (19), |(x0, z0)|
        pos[..., k + 1, :] = pos[..., k, :] + rho * np.einsum("...ij,...j->...i", Rk, n_local)
        contacts[..., k, :] = pos[..., k, :] + np.einsum(
            "...ij,...j->...i", Rk, (L / 2.0 - R) * _Z + R * n_local)
        axes[..., k, :] = Rk @ a
        rot[..., k + 1, :, :] = Rk @ axis_rotation(a, theta[..., k])   # Eq. (20)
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
