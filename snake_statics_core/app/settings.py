"""What the estimator may be told at run time, checked as a whole: :class:`EstimatorSettings`, with the rule of
a frame name and of the outputs' frame (``frame_prefix + base_frame``).

Apart from the estimator (:mod:`~snake_statics_core.app.estimator`, which re-exports them) so that every command
reads and checks a parameter file's keys (:mod:`snake_statics_core.cli.settings`) without importing the pipeline.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from ..errors import InputError
from ..io.parameters import default
from ..model.geometry import normalize_quaternion
from ..model.limits import NOISE_ANGLE, NOISE_LENGTH, NOISE_TENSION, check_range
from ..solvers import SolverOptions

__all__ = ["EstimatorSettings", "ORIENTATION_TIMEOUTS", "check_frame_name", "output_frame"]

#: What a tension message whose orientation is stale gets (the setting orientation_timeout).
ORIENTATION_TIMEOUTS = ("reject", "hold")

_FRAME = re.compile(r"[A-Za-z_/][A-Za-z0-9_/]*")


def check_frame_name(name: str, what: str = "base_frame") -> str:
    """A tf frame name (letters, digits, '_' and '/', not starting with a digit), or InputError."""
    if not isinstance(name, str) or not _FRAME.fullmatch(name):
        raise InputError(f"{what} must be a frame name (letters, digits, '_', '/'), got {name!r}")
    return name


def output_frame(base_frame: str, frame_prefix: str = "") -> str:
    """The frame_id of every output, ``frame_prefix + base_frame``: ``base_frame`` a frame name, the prefix a
    string, and the two together a frame name (``left/`` + ``base_link``), or InputError naming the key."""
    check_frame_name(base_frame)
    if not isinstance(frame_prefix, str):
        raise InputError(f"frame_prefix must be a string, got {frame_prefix!r}")
    return check_frame_name(frame_prefix + base_frame, "frame_prefix + base_frame")


def _non_negative(name: str, value: float, unit: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value >= 0.0):
        raise InputError(f"{name} must be finite and >= 0 {unit}, got {value!r}")


@dataclass(frozen=True)
class EstimatorSettings:
    """What the estimator may be told at run time; validated as a whole (SI). The defaults are the
    node's parameters' (:mod:`snake_statics_core.io.parameters`).

    Attributes
    ----------
    solver : one of SOLVERS.
    tolerance : stopping tolerance (Newton step [rad] or tip step [m]); 0 = the solver's default.
    max_iterations : 0 = the solver's default.
    base_orientation : (4,) q_wb used until the first orientation message.
    imu_rotation : (4,) q_bi, the IMU's mounting: an orientation message's q_wi becomes q_wi q_bi^-1.
    max_orientation_age : [s] older orientations are stale (0 = no limit).
    orientation_timeout : "reject" a tension message whose orientation is stale, or "hold" the last one.
    held_orientation_rate : [rad/s] the base's turn rate assumed while an orientation is held: its covariance
        grows by (rate x age)^2 about every axis; 0 = the fastest turn seen between consecutive orientations.
    tension_stddev : [N] per-cable tension noise for the tip covariance.
    gravity_compensation : False = the model without gravity.
    measured_tip_sigma, measured_theta_sigma : [m], [rad] measurement noise (0 = not set).
    max_measurement_age : [s] (0 = no limit).
    cable_names : the cables' names in cable_tensions, in cable order; () = cable_1..cable_N.
    """

    solver: str = default("solver")
    tolerance: float = default("tolerance")
    max_iterations: int = default("max_iterations")
    base_orientation: tuple[float, float, float, float] = default("base_orientation")
    imu_rotation: tuple[float, float, float, float] = default("imu_rotation")
    max_orientation_age: float = default("max_orientation_age")
    orientation_timeout: str = default("orientation_timeout")
    held_orientation_rate: float = default("held_orientation_rate")
    tension_stddev: float = default("tension_stddev")
    gravity_compensation: bool = default("gravity_compensation")
    measured_tip_sigma: float = default("measured_tip_sigma")
    measured_theta_sigma: float = default("measured_theta_sigma")
    max_measurement_age: float = default("max_measurement_age")
    cable_names: tuple[str, ...] = default("cable_names")

    def __post_init__(self) -> None:
        if self.orientation_timeout not in ORIENTATION_TIMEOUTS:
            raise InputError(f"orientation_timeout must be one of {', '.join(ORIENTATION_TIMEOUTS)}, "
                             f"got {self.orientation_timeout!r}")
        self.solver_options()                          # the solver, tolerance and max_iterations, validated there
        names = self.cable_names
        if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) and n and n.strip() == n for n in names):
            raise InputError(f"cable_names must be a list of non-empty names, got {names!r}")
        if len(set(names)) != len(names):
            raise InputError(f"cable_names must not repeat a name, got {list(names)}")
        object.__setattr__(self, "cable_names", tuple(names))
        q = normalize_quaternion(self.base_orientation, name="base_orientation", tolerance=1e-3)
        object.__setattr__(self, "base_orientation", tuple(float(v) for v in q))
        q = normalize_quaternion(self.imu_rotation, name="imu_rotation", tolerance=1e-3)
        object.__setattr__(self, "imu_rotation", tuple(float(v) for v in q))
        for name, unit in (("max_orientation_age", "s"), ("tension_stddev", "N"), ("measured_tip_sigma", "m"),
                           ("measured_theta_sigma", "rad"), ("max_measurement_age", "s"),
                           ("held_orientation_rate", "rad/s")):
            _non_negative(name, getattr(self, name), unit)
        check_range("tension_stddev", self.tension_stddev, NOISE_TENSION, "N")
        for name, bounds, unit in (("measured_tip_sigma", NOISE_LENGTH, "m"), ("measured_theta_sigma", NOISE_ANGLE,
                                                                              "rad")):
            if getattr(self, name):                     # 0 = not set
                check_range(name, getattr(self, name), bounds, unit)

    def solver_options(self) -> SolverOptions:
        """The options of the chosen solver."""
        return SolverOptions(solver=self.solver, tolerance=self.tolerance, max_iterations=self.max_iterations)
