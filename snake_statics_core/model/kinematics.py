"""Link frames, backbone and tip pose of the rolling-joint chain, Eqs. (18)-(20): the one chain computation.

Notation (frames of docs/CONVENTIONS.md, "Frames"; all in ``base_link``):

===========  =============================================  ======
symbol       name                                           unit
===========  =============================================  ======
p_i          centre of link i                               m
R_i          orientation of link i (columns: its x, y, z)   -
c_k          contact point of joint k                       m
w_k          rolling axis of joint k, R_k a_k               -
e_k          dc_k / dtheta_k                                m/rad
rho_k        distance p_k -> p_{k+1}: (L - 2R) cos(theta/2) + 2R   m
s_k, c_k     sin(theta_k / 2), cos(theta_k / 2)             -
===========  =============================================  ======

Link k+1 sits at p_{k+1} = p_k + rho_k R_k n_k with n_k = sin(theta_k/2) b_k +
cos(theta_k/2) z (the paper's Eq. (19) with x_0, z_0 written out) and
R_{k+1} = R_k Rot(a_k, theta_k).

The chain is computed joint by joint in compiled code (``kernel.c``, the
model's one implementation, shared with :mod:`.equations`): per joint the
rotation Rot(a_k, theta_k) = I + sin(theta) [a]_x + (1 - cos(theta)) [a]_x^2
(Rodrigues), the step u_k = rho_k n_k, the contact offset
v_k = (L/2 - R) z + R n_k and its rate e_k = (R/2) (c b_k - s z), all in the
frame of link k, carried into base_link by R_k. :func:`chain` is this
computation; :func:`chain_frames` and the joint equations read it. Leading
dimensions of ``theta`` (..., n_joints) are samples.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from . import kernel
from .geometry import matrix_to_quaternion
from .params import RobotParams

__all__ = ["ChainFrames", "ChainCoefficients", "Chain", "chain_coefficients", "chain", "chain_frames", "tip_pose",
           "backbone_points"]

FloatArray = npt.NDArray[np.float64]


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

    def batch_of_one(self) -> ChainFrames:
        """One sample's frames as a batch of one (a leading axis of length 1 on every array)."""
        return ChainFrames(self.positions[None], self.rotations[None], self.contacts[None], self.axes[None],
                           self.tip[None])


class ChainCoefficients(NamedTuple):
    """Per-robot constants of :func:`chain` (cached per robot by :func:`chain_coefficients`).

    axes, bends (n_joints, 3): a_k and b_k in the frame of link k; scalars (3,): L, R [m] and the tip arm
    [m] from the distal link's centre to the tip point; base (3,) [m] the base link's centre, Eq. (18).
    """

    axes: FloatArray
    bends: FloatArray
    scalars: FloatArray
    base: FloatArray

    @property
    def tip_arm(self) -> float:
        """[m] from the distal link's centre to the tip point, along its axis."""
        return float(self.scalars[2])


class Chain(NamedTuple):
    """The chain at some angles (leading dims: samples): everything the joint equations read.

    half_sin, half_cos (..., nj); rotations (..., n_links, 3, 3); positions (..., n_links, 3) [m];
    contacts (..., nj, 3) [m]; axes (..., nj, 3) w_k; contact_rates (..., nj, 3) [m/rad] e_k;
    tip (..., 3) [m].
    """

    half_sin: FloatArray
    half_cos: FloatArray
    rotations: FloatArray
    positions: FloatArray
    contacts: FloatArray
    axes: FloatArray
    contact_rates: FloatArray
    tip: FloatArray

    def frames(self) -> ChainFrames:
        """These frames as a :class:`ChainFrames`."""
        return ChainFrames(self.positions, self.rotations, self.contacts, self.axes, self.tip)


@functools.lru_cache(maxsize=64)
def chain_coefficients(params: RobotParams) -> ChainCoefficients:
    """The per-robot constants of :func:`chain` (see the module notes)."""
    L = params.link_length
    out = ChainCoefficients(np.ascontiguousarray(params.joint_axes, dtype=float),
                            np.ascontiguousarray(params.bend_directions, dtype=float),
                            np.array([L, params.contact_radius, L / 2.0 + params.tip_offset]),
                            np.array([0.0, 0.0, params.base_offset + L / 2.0]))                 # Eq. (18)
    for arr in out:
        arr.setflags(write=False)
    return out


def chain(coefficients: ChainCoefficients, theta: FloatArray) -> Chain:
    """The chain at ``theta`` (..., n_joints) [rad], Eqs. (18)-(20), from the robot's :func:`chain_coefficients`."""
    axes, bends, scalars, base = coefficients
    nj = axes.shape[0]
    theta = np.ascontiguousarray(theta, dtype=float)
    lead = theta.shape[:-1]
    rot, pos = np.empty(lead + (nj + 1, 3, 3)), np.empty(lead + (nj + 1, 3))
    w, contacts, e = np.empty(lead + (nj, 3)), np.empty(lead + (nj, 3)), np.empty(lead + (nj, 3))
    s, c, tip = np.empty(lead + (nj,)), np.empty(lead + (nj,)), np.empty(lead + (3,))
    kernel.chain(theta.size // nj if nj else 0, nj, theta, axes, bends, scalars, base, rot, pos, w, contacts, e, s,
                 c, tip, None)
    return Chain(s, c, rot, pos, contacts, w, e, tip)


def chain_frames(params: RobotParams, theta: FloatArray) -> ChainFrames:
    """Compute all link frames (Eqs. (18)-(20)) for ``theta`` (..., n_joints) [rad] (see :func:`chain`).

    Examples
    --------
    >>> p = RobotParams(n_links=3, link_length=0.012, contact_radius=0.02,
    ...                 cable_radius=0.0075, orientation_angle=0.0, tip_offset=0.005)
    >>> round(float(chain_frames(p, np.zeros(2)).tip[2]), 6)   # 3 x 12 mm + 5 mm
    0.041
    """
    return chain(chain_coefficients(params), theta).frames()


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
