"""The physical range of every input the project computes with (SI): beyond it an input is refused, never used.

A tension of 1e308 N or a noise of 1e-300 m is no measurement: computed with,
it overflows (warnings, inf, NaN) and a non-finite result could pass for an
answer. The bounds are far beyond any robot of this kind and far inside a
double's range, so nothing physical is refused and nothing refused overflows.

=====================  ===============  =========================================
name                   value            what
=====================  ===============  =========================================
``MAX_TENSION``        1e5 N            a cable tension (as measured, calibrated)
``MAX_TIP_FORCE``      1e5 N            a tip force component
``MAX_TIP_MOMENT``     1e4 N m          a tip moment component
``MAX_POSITION``       1e3 m            a measured tip coordinate
``NOISE_LENGTH``       1e-9 .. 1 m      a tip noise (sigma)
``NOISE_ANGLE``        1e-9 .. pi rad   an angle noise (sigma)
``NOISE_TENSION``      0 .. 1e3 N       a tension noise (sigma; 0 = none)
=====================  ===============  =========================================
"""

from __future__ import annotations

import math

from ..errors import InputError

__all__ = ["MAX_TENSION", "MAX_TIP_FORCE", "MAX_TIP_MOMENT", "MAX_POSITION", "NOISE_LENGTH", "NOISE_ANGLE",
           "NOISE_TENSION", "check_range"]

MAX_TENSION = 1e5
MAX_TIP_FORCE = 1e5
MAX_TIP_MOMENT = 1e4
MAX_POSITION = 1e3
NOISE_LENGTH = (1e-9, 1.0)
NOISE_ANGLE = (1e-9, math.pi)
NOISE_TENSION = (0.0, 1e3)


def check_range(name: str, value: float, bounds: tuple[float, float], unit: str) -> float:
    """``value`` if it is finite and within ``bounds`` (inclusive), else InputError naming ``name``.

    Examples
    --------
    >>> check_range("--tip-sigma", 5e-4, NOISE_LENGTH, "m")
    0.0005
    """
    low, high = bounds
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            and low <= value <= high):
        raise InputError(f"{name} must be from {low:g} to {high:g} {unit}, got {value!r}")
    return float(value)
