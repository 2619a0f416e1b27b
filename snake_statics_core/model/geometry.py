"""Rotations and the cable/contact geometry of one rolling joint.

Notation (the paper's Eqs. (1)-(12); frames of docs/CONVENTIONS.md):

===========  ============================================  ======
symbol       name                                          unit
===========  ============================================  ======
theta_k      bending angle of joint k                      rad
a_k          joint axis of joint k (link k frame)          -
b_k          bending direction, a_k x z                    -
d_jk         offset of cable j's hole along b_k            m
h_jk         sqrt(R^2 - d_jk^2), hole height over the axis m
l_jk         length of cable j across joint k's gap        m
===========  ============================================  ======

A rotation by +theta about a_k carries link k's +z toward b_k. By the mirror
symmetry of two equal cylinders rolling on each other, the cable segment in the
gap of joint k is normal to the symmetry plane, at theta/2 from both links'
axes (Eqs. (1), (3)), and its length is

    l_jk(theta) = 2 (R - d_jk sin(theta/2) - h_jk cos(theta/2)).

All functions accept leading batch dimensions (rows = samples). The lengths,
their slopes dl/dtheta and curvatures enter the joint equations and the
potential in their fused form, in the compiled engine (:mod:`.equations`,
:func:`.loads.potential_energy`).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from .. import native

__all__ = [
    "skew",
    "vex",
    "cross",
    "axis_rotation",
    "quaternion_to_matrix",
    "matrix_to_quaternion",
    "normalize_quaternion",
    "unit_quaternions",
]

FloatArray = npt.NDArray[np.float64]


def skew(v: FloatArray) -> FloatArray:
    """[v]_x (..., 3, 3) of vectors ``v`` (..., 3): [v]_x w = v x w; its transpose is [-v]_x.

    Examples
    --------
    >>> skew(np.array([1.0, 2.0, 3.0])) @ [0.0, 0.0, 1.0]
    array([ 2., -1.,  0.])
    """
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape + (3,))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return out


def vex(M: FloatArray) -> FloatArray:
    """The vector (..., 3) of the antisymmetric part of ``M`` (..., 3, 3): the inverse of :func:`skew`.

    For a rotation Exp(delta) it is sin|delta| delta/|delta|, delta to first order.

    Examples
    --------
    >>> vex(skew(np.array([1.0, 2.0, 3.0])))
    array([1., 2., 3.])
    """
    M = np.asarray(M, dtype=float)
    if M.ndim == 2:                                    # one matrix: three numbers, not three arrays
        return 0.5 * np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
    return 0.5 * np.stack([M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]], -1)


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """a x b over the last axis, broadcast (cheaper than np.cross for small arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], -1)


def axis_rotation(axis: FloatArray, angle: FloatArray) -> FloatArray:
    """Rotation matrices about unit ``axis`` (3,) by ``angle`` (...,), Rodrigues.

    Returns an array of shape (..., 3, 3).

    Examples
    --------
    >>> R = axis_rotation(np.array([0.0, 1.0, 0.0]), np.pi / 2)
    >>> np.round(R @ [0.0, 0.0, 1.0], 12) + 0.0
    array([1., 0., 0.])
    """
    a = np.asarray(axis, dtype=float)
    t = np.asarray(angle, dtype=float)[..., None, None]
    K = skew(a)
    return np.eye(3) + np.sin(t) * K + (1.0 - np.cos(t)) * (K @ K)


def unit_quaternions(q: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The unit quaternions (..., 4) of finite quaternions ``q`` (..., 4) and their norms (...,): the one
    normalisation of every path (command line, CSV, recordings, the node).

    Each is scaled by its largest component first, so a huge (1e200) or tiny (1e-200) finite quaternion
    is normalised right instead of overflowing to inf or underflowing to zero; a norm that overflows a
    double is inf. A zero quaternion gives NaN components and norm 0 (the caller refuses it).

    Examples
    --------
    >>> unit_quaternions(np.array([1e200, 1e200, 0.0, 0.0]))[0].round(6)
    array([0.707107, 0.707107, 0.      , 0.      ])
    """
    q = np.asarray(q, dtype=float)
    scale = np.max(np.abs(q), axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        scaled = q / scale
        scaled_norm = np.sqrt(np.einsum("...i,...i->...", scaled, scaled))
        unit = scaled / scaled_norm[..., None]
        norm = np.where(scale[..., 0] > 0.0, scaled_norm * scale[..., 0], 0.0)
    return unit, norm


def normalize_quaternion(q: npt.ArrayLike, *, name: str = "orientation",
                         tolerance: float | None = None) -> FloatArray:
    """Check and normalise a quaternion (x, y, z, w), shape (4,).

    Parameters
    ----------
    q : array_like, shape (4,)
    name : str
        Name used in error messages.
    tolerance : float or None
        If given, ``abs(|q| - 1)`` must not exceed it (a non-unit quaternion
        is an error); otherwise any non-zero finite quaternion is normalised.

    Raises
    ------
    InputError
        Wrong length, non-finite values, zero norm, or outside ``tolerance``.
    """
    arr = np.asarray(q, dtype=float)
    if arr.shape != (4,):
        raise InputError(f"{name} must be a quaternion of 4 values (x, y, z, w), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite, got {arr.tolist()}")
    unit, norm = unit_quaternions(arr)
    norm = float(norm)
    if norm < 1e-9:
        raise InputError(f"{name} cannot be normalised: its norm is {norm:g}")
    if tolerance is not None and abs(norm - 1.0) > tolerance:
        raise InputError(f"{name} must be a unit quaternion (|q| = 1 +- {tolerance:g}), got |q| = {norm:.6g}")
    return unit


def quaternion_multiply(a: FloatArray, b: FloatArray) -> FloatArray:
    """The Hamilton product a b of quaternions (..., 4) as (x, y, z, w): the rotation R(a) R(b).

    Examples
    --------
    >>> quaternion_multiply(np.array([0.0, 0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0, 0.0])) + 0.0   # 2 x 180 deg
    array([ 0.,  0.,  0., -1.])
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    av, aw, bv, bw = a[..., :3], a[..., 3:], b[..., :3], b[..., 3:]
    return np.concatenate([aw * bv + bw * av + np.cross(av, bv), aw * bw - np.sum(av * bv, axis=-1, keepdims=True)],
                          axis=-1)


def quaternion_to_matrix(q: FloatArray) -> FloatArray:
    """Rotation matrix of unit quaternions (..., 4) as (x, y, z, w) -> (..., 3, 3) (compiled:
    ``native/sensitivity.c``, ``rotation_of``, which the sensitivity applies too)."""
    q = np.ascontiguousarray(q, dtype=float)
    out = np.empty(q.shape[:-1] + (3, 3))
    native.rotations(q.reshape(-1, 4), out.reshape(-1, 3, 3))
    return out


def matrix_to_quaternion(R: FloatArray) -> FloatArray:
    """Unit quaternion (x, y, z, w) with w >= 0 of rotation matrices (..., 3, 3).

    Shepperd's method: the largest of the four squared components is taken
    from the trace, the others from off-diagonal sums, so no component is a
    square root of a rounding error (compiled: ``native/model.c``, ``quaternion_of``).

    Examples
    --------
    >>> matrix_to_quaternion(axis_rotation(np.array([1.0, 0.0, 0.0]), np.pi / 2)).round(6) + 0.0
    array([0.707107, 0.      , 0.      , 0.707107])
    """
    R = np.ascontiguousarray(R, dtype=float)
    q = np.empty(R.shape[:-2] + (4,))
    native.quaternions(R.reshape(-1, 3, 3), q.reshape(-1, 4))
    return q
