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

The chain is computed joint by joint in the compiled engine
(``native/model.c``, ``chain_one``: the model's one implementation, which the
joint equations run too): per joint the rotation Rot(a_k, theta_k) = I +
sin(theta) [a]_x + (1 - cos(theta)) [a]_x^2 (Rodrigues), the step
u_k = rho_k n_k, the contact offset v_k = (L/2 - R) z + R n_k and its rate
e_k = (R/2) (c b_k - s z), all in the frame of link k, carried into base_link
by R_k. :func:`chain_frames` is this computation, with the backbone and its
quaternions; its arrays are views of the engine's blocks (one per sample).
Leading dimensions of ``theta`` (..., n_joints) are samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .. import native
from .params import RobotParams

__all__ = ["ChainFrames", "chain_frames", "chain_blocks", "tip_pose", "backbone_points", "block_views", "frames_of"]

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
    blocks : (rows, block size) or None, the engine's blocks these are views of (rows: the samples, flattened),
        which the compiled Jacobians read; None where the frames were made otherwise.
    """

    positions: FloatArray
    rotations: FloatArray
    contacts: FloatArray
    axes: FloatArray
    tip: FloatArray
    blocks: FloatArray | None = None


def block_views(blocks: FloatArray, n_joints: int, lead: tuple[int, ...]) -> dict[str, FloatArray]:
    """Views of the engine's blocks (rows, block size) by field name, each of shape ``lead`` + the field's
    (``native/engine.h`` lists them); rows = prod(lead)."""
    view = native.fields_of(blocks, n_joints)
    dtype = view.dtype
    assert dtype.names is not None
    return {name: view[name].reshape(lead + dtype[name].shape) for name in dtype.names}


def chain_blocks(params: RobotParams, theta: FloatArray) -> tuple[FloatArray, tuple[int, ...]]:
    """The engine's blocks holding the chain, the backbone and its quaternions at ``theta`` (..., n_joints),
    and the leading shape."""
    theta = np.ascontiguousarray(theta, dtype=float)
    nj = params.n_joints
    lead = theta.shape[:-1]
    rows = theta.reshape(-1, nj)
    blocks = native.new_blocks(rows.shape[0], nj)
    native.evaluate(params.engine, native.LEVEL_CHAIN, rows, None, None, None, None, 0.0, blocks)
    return blocks, lead


def frames_of(fields: dict[str, FloatArray], blocks: FloatArray | None) -> ChainFrames:
    """The chain's frames among the fields of blocks (see :func:`block_views`)."""
    return ChainFrames(fields["positions"], fields["rotations"], fields["contacts"], fields["w"], fields["tip"],
                       blocks)


def chain_frames(params: RobotParams, theta: FloatArray) -> ChainFrames:
    """Compute all link frames (Eqs. (18)-(20)) for ``theta`` (..., n_joints) [rad].

    Examples
    --------
    >>> p = RobotParams(n_links=3, link_length=0.012, contact_radius=0.02,
    ...                 cable_radius=0.0075, orientation_angle=0.0, tip_offset=0.005)
    >>> round(float(chain_frames(p, np.zeros(2)).tip[2]), 6)   # 3 x 12 mm + 5 mm
    0.041
    """
    blocks, lead = chain_blocks(params, theta)
    return frames_of(block_views(blocks, params.n_joints, lead), blocks)


def tip_pose(params: RobotParams, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Tip position (..., 3) [m] and orientation (..., 4) as (x, y, z, w) in base_link."""
    blocks, lead = chain_blocks(params, theta)
    fields = block_views(blocks, params.n_joints, lead)
    return fields["tip"], fields["path"][..., -1, :]


def backbone_points(params: RobotParams, theta: FloatArray) -> FloatArray:
    """Base origin, every link centre and the tip: (..., n_links + 2, 3) [m]."""
    blocks, lead = chain_blocks(params, theta)
    return block_views(blocks, params.n_joints, lead)["backbone"]
