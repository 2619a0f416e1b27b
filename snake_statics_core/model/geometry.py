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

All functions accept leading batch dimensions (rows = samples). The slopes
dl/dtheta and curvatures of these lengths enter the joint equations in their
fused form (:mod:`.equations`).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..errors import InputError

__all__ = [
    "skew",
    "vex",
    "cross",
    "axis_rotation",
    "quaternion_to_matrix",
    "matrix_to_quaternion",
    "normalize_quaternion",
    "gap_lengths",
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
    scale = float(np.max(np.abs(arr)))               # scaled first: |q| of huge finite values overflows
    unit = arr / scale if scale > 0.0 else arr
    unit_norm = float(np.linalg.norm(unit))
    with np.errstate(over="ignore"):
        norm = unit_norm * scale
    if norm < 1e-9:
        raise InputError(f"{name} cannot be normalised: its norm is {norm:g}")
    if tolerance is not None and abs(norm - 1.0) > tolerance:
        raise InputError(f"{name} must be a unit quaternion (|q| = 1 +- {tolerance:g}), got |q| = {norm:.6g}")
    return unit / unit_norm


def quaternion_to_matrix(q: FloatArray) -> FloatArray:
    """Rotation matrix of unit quaternions (..., 4) as (x, y, z, w) -> (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, xw, yw, zw = x * y, x * z, y * z, x * w, y * w, z * w
    out[..., 0, 0], out[..., 0, 1], out[..., 0, 2] = 1 - 2 * (yy + zz), 2 * (xy - zw), 2 * (xz + yw)
    out[..., 1, 0], out[..., 1, 1], out[..., 1, 2] = 2 * (xy + zw), 1 - 2 * (xx + zz), 2 * (yz - xw)
    out[..., 2, 0], out[..., 2, 1], out[..., 2, 2] = 2 * (xz - yw), 2 * (yz + xw), 1 - 2 * (xx + yy)
    return out


def matrix_to_quaternion(R: FloatArray) -> FloatArray:
    """Unit quaternion (x, y, z, w) with w >= 0 of rotation matrices (..., 3, 3).

    Shepperd's method: the largest of the four squared components is taken
    from the trace, the others from off-diagonal sums, so no component is a
    square root of a rounding error.
    """
    R = np.asarray(R, dtype=float)
    m = R.reshape(-1, 9)
    vals = m @ _SHEPPERD_MIX + _SHEPPERD_ONE          # 4 q_x^2, 4 q_y^2, 4 q_z^2, 4 q_w^2, then 4 x (xy, xz, yz,
    rows = np.arange(len(m))                           # xw, yw, zw): sums and differences of off-diagonals
    idx = np.argmax(vals[:, :4], axis=1)
    vals[:, 3] = vals[rows, idx]                       # the largest, 16 |q_i|^2 / 4 = s^2 / 4
    s = 2.0 * np.sqrt(vals[:, 3])                      # 4 |q_i|
    q = vals[rows[:, None], _SHEPPERD_TABLE[idx]] / s[:, None]                # component = numerator / s
    q *= np.where(q[:, 3:4] < 0.0, -1.0, 1.0)
    q /= np.sqrt(np.einsum("ij,ij->i", q, q))[:, None]
    return q.reshape(R.shape[:-2] + (4,))


def _shepperd_mix() -> FloatArray:
    """(9, 10): row-major R -> 1 + (+-m00 +-m11 +-m22) (4 x the squared x, y, z, w; the 1 is added
    apart), then m01 + m10, m02 + m20, m12 + m21 (4 xy, 4 xz, 4 yz), m21 - m12, m02 - m20, m10 - m01
    (4 xw, 4 yw, 4 zw)."""
    mix = np.zeros((9, 10))
    for col, signs in enumerate(((1, -1, -1), (-1, 1, -1), (-1, -1, 1), (1, 1, 1))):
        mix[[0, 4, 8], col] = signs
    for col, (plus, minus_or_plus, sign) in enumerate(((1, 3, 1), (2, 6, 1), (5, 7, 1),
                                                       (7, 5, -1), (2, 6, -1), (3, 1, -1)), start=4):
        mix[plus, col] = 1.0
        mix[minus_or_plus, col] = sign
    return mix


_SHEPPERD_MIX = _shepperd_mix()
_SHEPPERD_ONE = np.array([1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
#: For the largest component i (x, y, z, w), the columns of ``vals`` that give (x, y, z, w) x s:
#: 3 holds s^2 / 4 (the largest), 4-6 the xy, xz, yz sums, 7-9 the xw, yw, zw differences.
_SHEPPERD_TABLE = np.array([[3, 4, 5, 7], [4, 3, 6, 8], [5, 6, 3, 9], [7, 8, 9, 3]])


def gap_lengths(theta: FloatArray, d: FloatArray, h: FloatArray, R: float) -> FloatArray:
    """Cable length across every joint gap, l_jk(theta_k) [m].

    Parameters
    ----------
    theta : (..., n_joints) [rad]
    d, h : (n_joints, n_cables) [m], see the module notation.
    R : float [m]

    Returns
    -------
    (..., n_joints, n_cables) [m]
    """
    half = np.asarray(theta, dtype=float)[..., None] / 2.0
    return 2.0 * (R - d * np.sin(half) - h * np.cos(half))          # Eqs. (1)-(4)
