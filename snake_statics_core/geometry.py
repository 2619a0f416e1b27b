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
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def matrix_to_quaternion(R: FloatArray) -> FloatArray:
    """Unit quaternion (x, y, z, w) with w >= 0 of rotation matrices (..., 3, 3)."""
    R = np.asarray(R, dtype=float)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    # Shepperd's method: the largest of the four squared components is safe.
    cand = np.stack([1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22,
                     1 + m00 + m11 + m22], -1)
    idx = np.argmax(cand, axis=-1)
    q = np.empty(R.shape[:-2] + (4,))
    s = np.sqrt(np.take_along_axis(cand, idx[..., None], -1)[..., 0]) * 2.0  # 4 |q_i|
    r21, r12 = R[..., 2, 1], R[..., 1, 2]
    r02, r20 = R[..., 0, 2], R[..., 2, 0]
    r10, r01 = R[..., 1, 0], R[..., 0, 1]
    opts = [
        np.stack([s / 4, (r01 + r10) / s, (r02 + r20) / s, (r21 - r12) / s], -1),
        np.stack([(r01 + r10) / s, s / 4, (r12 + r21) / s, (r02 - r20) / s], -1),
        np.stack([(r02 + r20) / s, (r12 + r21) / s, s / 4, (r10 - r01) / s], -1),
        np.stack([(r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s, s / 4], -1),
    ]
    for i, opt in enumerate(opts):
        q = np.where((idx == i)[..., None], opt, q)
    q = np.where(q[..., 3:4] < 0.0, -q, q)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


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
