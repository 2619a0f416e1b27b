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

Every quantity of joint k in the frame of link k (the joint rotation
Rot(a_k, theta_k), the step u_k = rho_k n_k, the contact offset
v_k = (L/2 - R) z + R n_k, its rate e_k = (R/2) (c b_k - s z) and the axis a_k)
is linear in the products of (1, s, c) (Rodrigues' formula with
sin(theta) = 2 s c and 1 - cos(theta) = 2 s^2), so one small matrix product
per joint gives them all (:func:`chain_coefficients`); the link orientations
follow by a prefix product (Eq. (20)) and one more product carries the local
vectors into base_link. :func:`chain` is this computation, shared by the
joint equations (:mod:`.equations`), the frames (:func:`chain_frames`) and
everything built on them. Leading dimensions of ``theta`` (..., n_joints)
are samples.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from .geometry import matrix_to_quaternion, skew
from .params import RobotParams

__all__ = ["ChainFrames", "ChainCoefficients", "Chain", "chain_coefficients", "chain", "chain_frames", "tip_pose",
           "backbone_points"]

FloatArray = npt.NDArray[np.float64]
_IDENTITY = np.eye(3)
_IDENTITY.setflags(write=False)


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


class ChainCoefficients(NamedTuple):
    """Per-robot constants of :func:`chain` (cached per robot by :func:`chain_coefficients`).

    coef (n_joints, 9, 21): the joint rotation (9) and u, v, e, a (3 x 4) of every joint as linear
    combinations of the products of (1, s, c); base (3,) [m] the base link's centre, Eq. (18);
    tip_arm [m] from the distal link's centre to the tip point along its axis.
    """

    coef: FloatArray
    base: FloatArray
    tip_arm: float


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
    nj, L, R = params.n_joints, params.link_length, params.contact_radius
    a, b = params.joint_axes, params.bend_directions
    outer = a[:, :, None] * a[:, None, :]
    K = skew(a)                                      # K = [a]_x, K^2 = a a^T - I
    z = np.array([0.0, 0.0, 1.0])
    # Slots of the outer product v v^T, v = (1, s, c): 0: 1, 1: s, 2: c, 4: s^2, 5: s c, 8: c^2.
    # Rot(a, theta) = I + sin(theta) K + (1 - cos(theta)) K^2 (Rodrigues).
    rot = np.zeros((nj, 9, 3, 3))
    rot[:, 0] = np.eye(3)
    rot[:, 5] = 2.0 * K
    rot[:, 4] = 2.0 * (outer - np.eye(3))
    # Local vectors, columns u, v, e, a:
    #   u = rho n, rho = (L - 2R) c + 2R, n = s b + c z                          Eq. (19)
    #   v = (L/2 - R) z + R n                                                    Eq. (19)
    #   e = dv/dtheta = (R/2) (c b - s z)
    vec = np.zeros((nj, 9, 3, 4))
    vec[:, 1, :, 0] = 2.0 * R * b                  # u: 2R s b
    vec[:, 5, :, 0] = (L - 2.0 * R) * b            #    (L - 2R) s c b
    vec[:, 2, :, 0] = 2.0 * R * z                  #    2R c z
    vec[:, 8, :, 0] = (L - 2.0 * R) * z            #    (L - 2R) c^2 z
    vec[:, 0, :, 1] = (L / 2.0 - R) * z            # v
    vec[:, 1, :, 1] = R * b
    vec[:, 2, :, 1] = R * z
    vec[:, 2, :, 2] = 0.5 * R * b                  # e
    vec[:, 1, :, 2] = -0.5 * R * z
    vec[:, 0, :, 3] = a                            # a
    coef = np.concatenate([rot.reshape(nj, 9, 9), vec.reshape(nj, 9, 12)], axis=2)     # (nj, 9, 21)
    base = np.array([0.0, 0.0, params.base_offset + L / 2.0])                        # Eq. (18)
    for arr in (coef, base):
        arr.setflags(write=False)
    return ChainCoefficients(coef, base, L / 2.0 + params.tip_offset)


def chain(coefficients: ChainCoefficients, theta: FloatArray) -> Chain:
    """The chain at ``theta`` (..., n_joints) [rad], Eqs. (18)-(20), from the robot's :func:`chain_coefficients`."""
    coef, base, tip_arm = coefficients
    nj = coef.shape[0]
    theta = np.asarray(theta, dtype=float)
    lead = theta.shape[:-1]
    half = 0.5 * theta
    v = np.empty(lead + (nj, 3))                                     # (1, s, c) per joint
    v[..., 0] = 1.0
    v[..., 1] = np.sin(half)
    v[..., 2] = np.cos(half)
    mono = (v[..., :, None] * v[..., None, :]).reshape(lead + (nj, 9))
    if lead:                                # joint by joint: (samples x 9) @ (9 x 21), one BLAS call each
        rows = np.swapaxes(mono.reshape(-1, nj, 9), 0, 1)
        out = np.swapaxes(rows @ coef, 0, 1).reshape(lead + (nj, 21))
    else:
        out = (mono[:, None, :] @ coef).reshape(nj, 21)
    rot = np.empty(lead + (nj + 1, 3, 3))
    rot[..., 0, :, :] = _IDENTITY                                    # Eq. (18)
    if lead:                                # R_{k+1} = R_k Rot(a_k, theta_k), Eq. (20)
        local = out[..., :9].reshape(lead + (nj, 3, 3))              # Rot(a_k, theta_k)
        for k in range(1, nj + 1):          # (distinct in- and output: no temporary copy)
            np.matmul(rot[..., k - 1, :, :], local[..., k - 1, :, :], out=rot[..., k, :, :])
    else:                                   # one sample: a prefix scan, fewer calls
        rot[1:] = out[:, :9].reshape(nj, 3, 3)
        d = 1
        while d <= nj:
            rot[d:] = rot[:-d] @ rot[d:]
            d *= 2
    vec = rot[..., :-1, :, :] @ out[..., 9:].reshape(lead + (nj, 3, 4))   # u, v, e, w in base_link
    pos = np.empty(lead + (nj + 1, 3))
    pos[..., 0, :] = base                                            # Eq. (18)
    pos[..., 1:, :] = vec[..., 0]
    np.cumsum(pos, axis=-2, out=pos)                                 # p_1 .. p_n
    contacts = pos[..., :-1, :] + vec[..., 1]                        # c_k = p_k + R_k v_k
    tip = pos[..., -1, :] + tip_arm * rot[..., -1, :, 2]
    return Chain(v[..., 1], v[..., 2], rot, pos, contacts, vec[..., 3], vec[..., 2], tip)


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
