"""Measured equilibria of a robot: the one container of measured data.

The measured-data CSV reader (:mod:`snake_statics_core.io.measured`) gives it
with the file's provenance beside it, a recording's measurement messages give
it (:mod:`snake_statics_core.app.measured`), and the diagnosis fits it. Rows
are samples; NaN marks a value that was not measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from .geometry import axis_rotation

__all__ = ["MeasuredSet", "tips_as_measured", "tips_in_base"]

FloatArray = npt.NDArray[np.float64]


def _frame(params) -> tuple[FloatArray, FloatArray] | None:
    """(R, t) of the measurement frame (``frame_rotation``, ``frame_translation``), None when it is base_link."""
    v, t = np.asarray(params.frame_rotation, dtype=float), np.asarray(params.frame_translation, dtype=float)
    if not v.any() and not t.any():
        return None
    angle = float(np.linalg.norm(v))
    R = np.eye(3) if angle == 0.0 else axis_rotation(v / angle, angle)
    return R, t


def tips_as_measured(params, tips: FloatArray) -> FloatArray:
    """Tip positions (..., 3) [m] in base_link as the tracker measures them: R(frame_rotation) p +
    frame_translation (the robot's calibrated measurement frame; unchanged where it is base_link)."""
    frame = _frame(params)
    if frame is None:
        return tips
    R, t = frame
    return np.asarray(tips, dtype=float) @ R.T + t


def tips_in_base(params, measured: FloatArray) -> FloatArray:
    """Measured tip positions (..., 3) [m] in base_link: R^T (p_measured - frame_translation) (the inverse
    of :func:`tips_as_measured`; NaN stays NaN)."""
    frame = _frame(params)
    if frame is None:
        return measured
    R, t = frame
    return (np.asarray(measured, dtype=float) - t) @ R


@dataclass(frozen=True)
class MeasuredSet:
    """Measured equilibria; rows = samples.

    Attributes
    ----------
    tensions : (n, n_cables) [N] as measured; orientations : (n, 4) reported q_wb (x, y, z, w);
    tips : (n, 3) [m] (NaN = not measured); thetas : (n, n_joints) [rad] (NaN = not measured);
    stamps : (n,) [s] or None; tip_forces : (n, 3) [N] known external tip forces (base_link), or None.
    """

    tensions: FloatArray
    orientations: FloatArray
    tips: FloatArray
    thetas: FloatArray
    stamps: FloatArray | None = None
    tip_forces: FloatArray | None = None

    def __post_init__(self) -> None:
        n = len(self.tensions)
        for name in ("orientations", "tips", "thetas", "stamps", "tip_forces"):
            value = getattr(self, name)
            if value is not None and len(value) != n:
                raise InputError(f"{name} has {len(value)} rows, tensions have {n}")

    def __len__(self) -> int:
        return int(len(self.tensions))

    def subset(self, rows: npt.NDArray[np.intp]) -> "MeasuredSet":
        """The samples ``rows``."""
        pick = lambda a: None if a is None else a[rows]                      # noqa: E731
        return MeasuredSet(self.tensions[rows], self.orientations[rows], self.tips[rows], self.thetas[rows],
                           pick(self.stamps), pick(self.tip_forces))

    @property
    def n_values(self) -> tuple[int, int]:
        """(measured tip coordinates, measured angles)."""
        return int(np.count_nonzero(np.isfinite(self.tips))), int(np.count_nonzero(np.isfinite(self.thetas)))

    @property
    def tip_measured(self) -> npt.NDArray[np.bool_]:
        """(n,) rows whose tip was measured."""
        return np.all(np.isfinite(self.tips), axis=1)

    @property
    def theta_measured(self) -> npt.NDArray[np.bool_]:
        """(n, n_joints) which angles were measured."""
        return np.isfinite(self.thetas)
