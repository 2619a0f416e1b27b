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
``MAX_ORIENTATION_     1e2 rad^2        an entry of an IMU's orientation covariance
VARIANCE``                              (a variance beyond pi^2 says nothing more)
``ROBOT``              see below        the robot's parameters (RobotParams)
=====================  ===============  =========================================

The robot's parameters: lengths and offsets within 10 m, masses at most
1e3 kg, gravity at most 1e3 m/s^2, mu at most 100 /rad, a load cell's gain
at most 1e3 and its bias within the tension limit, constant tip loads within
the tip-load limits.
"""

from __future__ import annotations

import math

from ..errors import InputError

__all__ = ["MAX_TENSION", "MAX_TIP_FORCE", "MAX_TIP_MOMENT", "MAX_POSITION", "NOISE_LENGTH", "NOISE_ANGLE",
           "NOISE_TENSION", "MAX_ORIENTATION_VARIANCE", "ROBOT", "check_range", "DEFAULT_MIN_TENSION"]

MAX_TENSION = 1e5
#: [N] the least tension the inverse commands by default (``inverse``, the node's ``command_tension_range``): ten
#: times the node's default tension noise (0.01 N), so a commanded cable is measurably taut; a slack cable leaves
#: the path the model assumes, and without gravity the shape depends on the tensions' ratios only, so the least
#: total tension needs a positive floor to exist. Not a physical limit: a range may start at 0 where gravity acts.
DEFAULT_MIN_TENSION = 0.1
MAX_TIP_FORCE = 1e5
MAX_TIP_MOMENT = 1e4
MAX_POSITION = 1e3
NOISE_LENGTH = (1e-9, 1.0)
NOISE_ANGLE = (1e-9, math.pi)
NOISE_TENSION = (0.0, 1e3)
MAX_ORIENTATION_VARIANCE = 1e2
#: The largest magnitude of each robot parameter (each element of a list), with its unit.
ROBOT = {"link_length": (10.0, "m"), "contact_radius": (10.0, "m"), "cable_radius": (10.0, "m"),
         "base_offset": (10.0, "m"), "tip_offset": (10.0, "m"), "link_mass": (1e3, "kg"), "tip_mass": (1e3, "kg"),
         "gravity": (1e3, "m/s^2"), "mu": (100.0, "1/rad"), "tip_force": (MAX_TIP_FORCE, "N"),
         "tip_moment": (MAX_TIP_MOMENT, "N m"), "tension_gain": (1e3, "-"), "tension_bias": (MAX_TENSION, "N")}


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
