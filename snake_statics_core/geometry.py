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

All functions accept leading batch dimensions (rows = samples).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .errors import InputError

__all__ = [
    "axis_rotation",
    "quaternion_to_matrix",
    "matrix_to_quaternion",
    "normalize_quaternion",
    "gap_lengths",
    "gap_length_slopes",
    "gap_length_curvatures",
]

FloatArray = npt.NDArray[np.float64]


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
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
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
    norm = float(np.linalg.norm(arr))
    if norm < 1e-9:
        raise InputError(f"{name} cannot be normalised: its norm is {norm:g}")
    if tolerance is not None and abs(norm - 1.0) > tolerance:
        raise InputError(f"{name} must be a unit quaternion (|q| = 1 +- {tolerance:g}), got |q| = {norm:.6g}")
    return arr / norm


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
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = m.T
    cand = np.stack([1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22, 1 + m00 + m11 + m22])
    idx = np.argmax(cand, axis=0)
    s = 2.0 * np.sqrt(np.take_along_axis(cand, idx[None, :], 0)[0])          # 4 |q_i|
    a, b, c = m01 + m10, m02 + m20, m12 + m21                                 # xy, xz, yz sums (x4)
    d, e, f = m21 - m12, m02 - m20, m10 - m01                                 # xw, yw, zw differences (x4)
    opts = np.array([[s / 4, a / s, b / s, d / s], [a / s, s / 4, c / s, e / s],
                     [b / s, c / s, s / 4, f / s], [d / s, e / s, f / s, s / 4]])   # (case, component, n)
    q = opts[idx, :, np.arange(len(idx))]                                     # (n, 4)
    q *= np.where(q[:, 3:4] < 0.0, -1.0, 1.0)
    q /= np.sqrt(np.einsum("ij,ij->i", q, q))[:, None]
    return q.reshape(R.shape[:-2] + (4,))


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


def gap_length_slopes(theta: FloatArray, d: FloatArray, h: FloatArray) -> FloatArray:
    """d l_jk / d theta_k = h sin(theta/2) - d cos(theta/2) [m/rad], (..., n_joints, n_cables)."""
    half = np.asarray(theta, dtype=float)[..., None] / 2.0
    return h * np.sin(half) - d * np.cos(half)


def gap_length_curvatures(theta: FloatArray, d: FloatArray, h: FloatArray) -> FloatArray:
    """d^2 l_jk / d theta_k^2 = (d sin(theta/2) + h cos(theta/2)) / 2 [m/rad^2]."""
    half = np.asarray(theta, dtype=float)[..., None] / 2.0
    return 0.5 * (d * np.sin(half) + h * np.cos(half))
