"""Validated, immutable robot parameters.

Notation (docs/CONVENTIONS.md, "Robot and parameters"; the paper's Section 2.1):

========================  =================  ======
symbol                    name               unit
========================  =================  ======
n                         ``n_links``        -
L                         ``link_length``    m
R                         ``contact_radius`` m
r                         ``cable_radius``   m
alpha                     ``orientation_angle`` rad
m                         ``link_mass``      kg
psi_j                     ``cable_angles``   rad
g                         ``gravity``        m/s^2
F_tip                     ``tip_force``      N (3, base_link)
M_tip                     ``tip_moment``     N m (3, base_link)
v                         ``base_tilt``      rad (3, rotation vector)
g_j, b_j                  ``tension_gain``,  -, N (one per cable)
                          ``tension_bias``
mu                        ``mu``             1/rad
========================  =================  ======

Link 1 is the fixed base link; its mass is ignored. Links 2..n each carry
``link_mass`` at their centre; ``tip_mass`` is a point mass at the tip point.
``tip_force`` and ``tip_moment`` are a constant load at the tip point, fixed
in base_link (docs/CONVENTIONS.md, "Tip loads"). ``base_tilt``, ``tension_gain``,
``tension_bias`` and ``mu`` are calibrations (docs/CONVENTIONS.md,
"Calibrated parameters"): they enter the forward model wherever it runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from numbers import Integral, Real

import numpy as np

from .. import native
from ..errors import ParameterError
from .geometry import axis_rotation
from .limits import ROBOT as ROBOT_LIMITS

__all__ = ["RobotParams", "default_cable_angles", "MAX_LINKS"]

#: The largest n_links accepted: the solvers hold arrays of n_links^2 per sample,
#: and no rolling-joint robot of the kind has come near this.
MAX_LINKS = 1000


def default_cable_angles(orientation_angle: float) -> tuple[float, float, float, float]:
    """The paper's cable layout: psi = (0, pi - alpha, pi, 2 pi - alpha) [rad].

    Examples
    --------
    >>> [round(math.degrees(a)) for a in default_cable_angles(math.pi / 2)]
    [0, 90, 180, 270]
    """
    a = float(orientation_angle)
    return (0.0, math.pi - a, math.pi, 2.0 * math.pi - a)


def _real(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ParameterError(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    out = float(value)
    if not math.isfinite(out):
        raise ParameterError(f"{name} must be finite, got {out}")
    return out


def _vector3(name: str, value: object) -> tuple[float, float, float]:
    try:
        items = list(value)                                   # type: ignore[call-overload]
    except TypeError:
        raise ParameterError(f"{name} must be a list of 3 numbers (x, y, z in base_link), got {value!r}") from None
    if len(items) != 3:
        raise ParameterError(f"{name} must have 3 values (x, y, z in base_link), got {len(items)}")
    x, y, z = (_real(f"{name}[{i}]", v) for i, v in enumerate(items))
    return (x, y, z)


@dataclass(frozen=True)
class RobotParams:
    """Geometry and masses of a rolling-joint snake robot (SI units).

    Parameters
    ----------
    n_links : int
        Number of links n >= 2 (n - 1 joints); link 1 is the base link.
    link_length : float
        L [m], centre-to-centre distance of two adjacent straight links, > 0.
    contact_radius : float
        R [m], radius of both cylindrical contact surfaces, > 0.
    cable_radius : float
        r [m], distance of every cable from the centre line, 0 < r < R.
    orientation_angle : float
        alpha [rad] in [-pi/2, pi/2]; 0 = planar, pi/2 = two orthogonal planes.
    link_mass : float
        [kg] of each of links 2..n, >= 0 (0 = gravity ignored).
    base_offset : float
        [m] from the base frame origin to the base link's bottom face along z.
    tip_offset : float
        [m] of the tip point beyond the distal link's free end along its axis.
    gravity : float
        g [m/s^2], >= 0.
    cable_angles : tuple of float or None
        psi_j [rad]; ``None`` gives the paper's layout, see
        :func:`default_cable_angles`.
    tip_mass : float
        [kg] point mass at the tip, >= 0.
    tip_force : (3,) float
        [N] constant force on the tip point, in base_link (default zero).
    tip_moment : (3,) float
        [N m] constant moment on the distal link, in base_link (default zero).
    base_tilt : (3,) float
        [rad] rotation vector v of the base relative to what its IMU reports:
        R_true = R(q_wb) Rot(v) (default zero; a calibration, e.g. from
        ``diagnose --write-config``).
    tension_gain, tension_bias : tuple of float or None
        Load-cell calibration: true tension = max(gain_j x measured + bias_j, 0)
        [-], [N], one per cable; ``None`` = 1 and 0.
    mu : float
        [1/rad] cable friction: at joint k a cable carries
        T_j exp(-mu sum_{m<k} abs(theta_m)), >= 0 (default 0, the paper's model).
    joint_friction : float
        [N m] Coulomb friction torque of every rolling joint, >= 0 (default 0): the
        state then depends on the path (:mod:`snake_statics_core.solvers.joint_friction`).
    frame_rotation, frame_translation : (3,) float
        [rad], [m] the frame measured tips are given in (a tracker's), relative to
        base_link: p_measured = R(frame_rotation) p + frame_translation (default
        zero: base_link itself; a calibration, e.g. from ``diagnose --write-config``).

    Examples
    --------
    >>> p = RobotParams(n_links=6, link_length=0.012, contact_radius=0.006,
    ...                 cable_radius=0.0035, orientation_angle=0.0)
    >>> p.n_joints, p.n_cables
    (5, 4)
    """

    n_links: int
    link_length: float
    contact_radius: float
    cable_radius: float
    orientation_angle: float
    link_mass: float = 0.0
    base_offset: float = 0.0
    tip_offset: float = 0.0
    gravity: float = 9.8
    cable_angles: tuple[float, ...] | None = None
    tip_mass: float = 0.0
    tip_force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tip_moment: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_tilt: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tension_gain: tuple[float, ...] | None = None
    tension_bias: tuple[float, ...] | None = None
    mu: float = 0.0
    frame_rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    frame_translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    joint_friction: float = 0.0
    # Derived once at construction (not init arguments).
    joint_axes: np.ndarray = field(init=False, repr=False, compare=False)
    bend_directions: np.ndarray = field(init=False, repr=False, compare=False)
    hole_offsets: np.ndarray = field(init=False, repr=False, compare=False)
    hole_heights: np.ndarray = field(init=False, repr=False, compare=False)
    default_layout: bool = field(init=False, repr=False, compare=False)
    tilt_matrix: np.ndarray | None = field(init=False, repr=False, compare=False)
    calibrated_tensions: bool = field(init=False, repr=False, compare=False)
    engine: native.Robot = field(init=False, repr=False, compare=False)
    tilt_matrix_c: np.ndarray | None = field(init=False, repr=False, compare=False)
    tip_force_given: bool = field(init=False, repr=False, compare=False)
    tip_moment_given: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if isinstance(self.n_links, bool) or not isinstance(self.n_links, Integral):
            raise ParameterError(f"n_links must be an integer, got {self.n_links!r}")
        if self.n_links < 2:
            raise ParameterError(f"n_links must be >= 2 (at least one joint), got {self.n_links}")
        if self.n_links > MAX_LINKS:
            raise ParameterError(f"n_links must be <= {MAX_LINKS} (the documented maximum), got {self.n_links}")
        object.__setattr__(self, "n_links", int(self.n_links))
        for name in ("link_length", "contact_radius", "cable_radius", "orientation_angle",
                     "link_mass", "base_offset", "tip_offset", "gravity", "tip_mass", "mu", "joint_friction"):
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        for name in ("link_length", "contact_radius", "cable_radius"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(f"{name} must be > 0 m, got {getattr(self, name)}")
        for name in ("link_mass", "gravity", "tip_mass", "mu", "joint_friction"):
            if getattr(self, name) < 0.0:
                raise ParameterError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not -math.pi / 2 - 1e-12 <= self.orientation_angle <= math.pi / 2 + 1e-12:
            raise ParameterError(
                f"orientation_angle must be in [-pi/2, pi/2] rad, got {self.orientation_angle}")
        R, r, L = self.contact_radius, self.cable_radius, self.link_length
        if r >= R:
            raise ParameterError(
                f"cable_radius must be smaller than contact_radius (r < R is required for the "
                f"cable holes to lie on the contact surfaces), got r = {r} m, R = {R} m")
        if self.cable_angles is None:
            angles = default_cable_angles(self.orientation_angle)
        else:
            try:
                angles = tuple(_real(f"cable_angles[{i}]", a) for i, a in enumerate(self.cable_angles))
            except TypeError as err:
                raise ParameterError(
                    f"cable_angles must be a list of angles [rad], got {self.cable_angles!r}") from err
            if len(angles) < 1:
                raise ParameterError("cable_angles must list at least one cable")
        object.__setattr__(self, "default_layout", self.cable_angles is None)
        object.__setattr__(self, "cable_angles", angles)
        for name in ("tip_force", "tip_moment", "base_tilt", "frame_rotation", "frame_translation"):
            object.__setattr__(self, name, _vector3(name, getattr(self, name)))
        object.__setattr__(self, "tip_force_given", any(self.tip_force))
        object.__setattr__(self, "tip_moment_given", any(self.tip_moment))
        if float(np.linalg.norm(self.frame_rotation)) >= math.pi:
            raise ParameterError(f"frame_rotation must be a rotation vector of less than pi rad, got "
                                 f"{float(np.linalg.norm(self.frame_rotation))} rad")
        if max(abs(v) for v in self.frame_translation) > 1000.0:
            raise ParameterError(f"frame_translation must be within +-1000 m, got {self.frame_translation}")
        tilt = float(np.linalg.norm(self.base_tilt))
        if tilt >= math.pi:
            raise ParameterError(f"base_tilt must be a rotation vector of less than pi rad, got {tilt} rad")
        rot = None if tilt == 0.0 else axis_rotation(np.asarray(self.base_tilt) / tilt, tilt)
        if rot is not None:
            rot.setflags(write=False)
        object.__setattr__(self, "tilt_matrix", rot)
        object.__setattr__(self, "tilt_matrix_c", None if rot is None else np.ascontiguousarray(rot))   # (the engine's)
        for name, default in (("tension_gain", 1.0), ("tension_bias", 0.0)):
            value = getattr(self, name)
            if value is None:
                value = (default,) * len(angles)
            try:
                items = tuple(_real(f"{name}[{i}]", v) for i, v in enumerate(value))
            except TypeError:
                raise ParameterError(f"{name} must be a list of one number per cable, got {value!r}") from None
            if len(items) != len(angles):
                raise ParameterError(f"{name} must have one value per cable ({len(angles)}), got {len(items)}")
            object.__setattr__(self, name, items)
        if any(g <= 0.0 for g in self.tension_gain):
            raise ParameterError(f"tension_gain must be > 0 (true = gain x measured + bias), got {self.tension_gain}")
        for name, (limit, unit) in ROBOT_LIMITS.items():           # a physical range (limits.py): no overflow
            value = getattr(self, name)
            values = value if isinstance(value, tuple) else (value,)
            if any(abs(v) > limit for v in values):
                raise ParameterError(f"{name} must be within +-{limit:g} {unit}, got {value}")
        object.__setattr__(self, "calibrated_tensions", any(g != 1.0 for g in self.tension_gain)
                           or any(b != 0.0 for b in self.tension_bias))

        psi = np.asarray(angles)
        holes = r * np.stack([np.cos(psi), np.sin(psi)], axis=1)          # (n_cables, 2)
        a = self.orientation_angle
        axis_odd = np.array([0.0, 1.0, 0.0])
        axis_even = np.array([math.sin(a), math.cos(a), 0.0])              # Rz(-alpha) y
        axes = np.array([axis_odd if k % 2 == 1 else axis_even for k in range(1, self.n_links)])
        bends = np.cross(axes, np.array([0.0, 0.0, 1.0]))                 # b = a x z
        d = bends[:, :2] @ holes.T                                         # (n_joints, n_cables)
        h = np.sqrt(R * R - d * d)                                         # Eqs. (2), (4)
        # Each link must keep a positive thickness at every cable: the top hole
        # (joint above) must lie above the bottom hole (joint below).
        h_odd, h_even = h[0], (h[1] if self.n_links > 2 else h[0])
        thickness = L - 2.0 * R + h_odd + h_even
        if np.any(thickness <= 0.0):
            raise ParameterError(
                f"link_length {L} m is too short for contact_radius {R} m and cable_radius {r} m: "
                f"the cable holes of a link would cross (L - 2R + 2 sqrt(R^2 - d^2) > 0 is required)")
        for name, value in (("joint_axes", axes), ("bend_directions", bends),
                            ("hole_offsets", d), ("hole_heights", h)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        # the robot as the compiled engine takes it, made once (native/engine.h, Robot): every call of the
        # model, the solver and the sensitivity hands this over instead of the arrays
        object.__setattr__(self, "engine", native.Robot(
            n_joints=self.n_joints, n_cables=self.n_cables, link_length=L, contact_radius=R,
            tip_arm=L / 2.0 + self.tip_offset, tip_mass=self.tip_mass,
            base=np.array([0.0, 0.0, self.base_offset + L / 2.0]),                        # Eq. (18)
            axes=np.ascontiguousarray(axes, dtype=float), bends=np.ascontiguousarray(bends, dtype=float),
            masses=np.ascontiguousarray(self.link_masses, dtype=float), heights=np.ascontiguousarray(h, dtype=float),
            offsets=np.ascontiguousarray(d, dtype=float), crossed=[self.n_joints] * self.n_cables))

    # ------------------------------------------------------------------
    @property
    def n_joints(self) -> int:
        """Number of joints, n - 1."""
        return self.n_links - 1

    @property
    def n_cables(self) -> int:
        """Number of cables."""
        return len(self.cable_angles)

    @property
    def link_masses(self) -> np.ndarray:
        """Mass [kg] of each link, shape (n_links,); link 1 (the base) carries none."""
        m = np.full(self.n_links, self.link_mass)
        m[0] = 0.0
        return m

    def __reduce__(self) -> tuple[object, ...]:
        """Pickled by its parameters (the derived arrays and the engine's robot are made again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        if self.default_layout:
            values["cable_angles"] = None
        return (_rebuild, (values,))

    def replace(self, **changes: object) -> "RobotParams":
        """A copy with some parameters changed (validated again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        unknown = set(changes) - set(values)
        if unknown:
            raise ParameterError(f"unknown robot parameter(s): {', '.join(sorted(unknown))}")
        if self.default_layout and "cable_angles" not in changes:
            values["cable_angles"] = None          # the paper's layout follows a new orientation_angle
        values.update(changes)
        return RobotParams(**values)


def _rebuild(values: dict[str, object]) -> RobotParams:
    """A pickled RobotParams (see RobotParams.__reduce__)."""
    return RobotParams(**values)
