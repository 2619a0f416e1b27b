"""The covariance of a weighted least-squares fit, shared by the force estimate and the diagnosis.

For residuals r(x) = (model(x) - y) / sigma with Jacobian A = d r / d x, the
linearised covariance of the fitted x is (A^T A)^-1 (times the residual
variance where sigma was not known). It is formed from the singular values
of A, so a direction the data hardly see (a tiny singular value) gets a huge
variance instead of a division by zero or an infinity: it never looks known.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["least_squares_covariance"]

FloatArray = npt.NDArray[np.float64]


def least_squares_covariance(A: npt.ArrayLike, *, rcond: float, tiny: float = 1e-300) -> FloatArray:
    """(A^T A)^-1 by SVD, (..., k, k), of Jacobians ``A`` (..., m, k).

    Singular values below ``rcond`` times the largest (and below ``tiny``) are
    raised to that floor before inverting.

    Examples
    --------
    >>> least_squares_covariance(np.diag([2.0, 0.5]), rcond=1e-12).round(12)
    array([[0.25, 0.  ],
           [0.  , 4.  ]])
    """
    A = np.asarray(A, dtype=float)
    _, s, Vt = np.linalg.svd(A, full_matrices=False)
    if s.shape[-1] == 0:
        return np.zeros(A.shape[:-2] + (0, 0))
    floor = np.maximum(rcond * s[..., :1], tiny)
    return np.einsum("...ki,...k,...kj->...ij", Vt, 1.0 / np.maximum(s, floor) ** 2, Vt)
