"""Validated, immutable robot parameters.

Notation (docs/CONVENTIONS.md, "Robot and parameters"; the paper's Section 2.1):

========================  =================  ======
symbol                    name               unit
========================  =================  ======
n                         ``n_links``        -
L                         ``link_length``    m
R                         ``contact_radius`` m
r, r_j                    ``cable_radius``,  m
                          ``cable_radii``
alpha, alpha_s            ``orientation_angle``, rad
                          ``segment_orientation_angle``
n_s                       ``segment_links``  -
s_j                       ``cable_segment``  - (1-based)
m, m_i                    ``link_mass``,     kg
                          ``link_masses``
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
their mass (``link_masses``, or ``link_mass`` each) at their centre; ``tip_mass``
is a point mass at the tip point. The links form segments, base to tip
(``segment_links``; one segment of every link by default): joint k (between
links k and k+1) turns about +y of link k when k is odd and about
Rz(-alpha_s) y when k is even, s the segment of link k+1; cable j runs
through the holes of every link before the last link of its segment s_j and
ends on that link (docs/CONVENTIONS.md, "Segments").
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

__all__ = ["RobotParams", "default_cable_angles", "MAX_LINKS", "PAIRED_KEYS"]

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
    cable_radius : float or None
        r [m], distance of every cable from the centre line, 0 < r < R (not needed with ``cable_radii``;
        on the robot, the cables' common radius, or None where they differ).
    orientation_angle : float or None
        alpha [rad] in [-pi/2, pi/2]; 0 = planar, pi/2 = two orthogonal planes (not needed with
        ``segment_orientation_angle``; on the robot, the segments' common alpha, or None where they differ).
    link_mass : float or None
        [kg] of each of links 2..n, >= 0 (default 0: gravity acts on the tip mass alone; with ``link_masses``
        not needed; on the robot, the links' common mass, or None where they differ).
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
    segment_links : tuple of int or None
        links per segment, base to tip, adding up to ``n_links`` (default: one segment of every link).
    segment_orientation_angle : tuple of float or None
        [rad] alpha of each segment (default ``orientation_angle`` for every segment).
    cable_radii : tuple of float or None
        [m] each cable's distance from the centre line (default ``cable_radius`` for every cable).
    cable_segment : tuple of int or None
        the segment (1-based) on whose last link each cable ends; required with several segments (default:
        every cable ends on the distal link).
    link_masses : tuple of float or None
        [kg] the masses of links 2..n (n - 1 values; default ``link_mass`` each).

    Derived: ``masses`` (n_links,) [kg] every link's (link 1's: 0), ``crossed`` (n_cables,) the joints each
    cable crosses (cable j joints 1..crossed[j]), ``hole_offsets`` and ``hole_heights`` (n_joints, n_cables)
    [m], zero at the joints a cable does not cross, ``defaulted`` the optional keys left at their defaults
    (:meth:`replace` derives them again).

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
    cable_radius: float | None = None
    orientation_angle: float | None = None
    link_mass: float | None = None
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
    segment_links: tuple[int, ...] | None = None
    segment_orientation_angle: tuple[float, ...] | None = None
    cable_radii: tuple[float, ...] | None = None
    cable_segment: tuple[int, ...] | None = None
    link_masses: tuple[float, ...] | None = None
    # Derived once at construction (not init arguments).
    n_joints: int = field(init=False, repr=False, compare=False)        #: number of joints, n - 1
    n_cables: int = field(init=False, repr=False, compare=False)        #: number of cables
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
    masses: np.ndarray = field(init=False, repr=False, compare=False)
    crossed: tuple[int, ...] = field(init=False, repr=False, compare=False)
    defaulted: frozenset[str] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if isinstance(self.n_links, bool) or not isinstance(self.n_links, Integral):
            raise ParameterError(f"n_links must be an integer, got {self.n_links!r}")
        if self.n_links < 2:
            raise ParameterError(f"n_links must be >= 2 (at least one joint), got {self.n_links}")
        if self.n_links > MAX_LINKS:
            raise ParameterError(f"n_links must be <= {MAX_LINKS} (the documented maximum), got {self.n_links}")
        object.__setattr__(self, "n_links", int(self.n_links))
        object.__setattr__(self, "n_joints", self.n_links - 1)
        n = self.n_links
        defaulted = {name for name in _OPTIONAL if getattr(self, name) is None}
        for name in ("link_length", "contact_radius", "base_offset", "tip_offset", "gravity", "tip_mass", "mu",
                     "joint_friction"):
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        for name in ("link_length", "contact_radius"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(f"{name} must be > 0 m, got {getattr(self, name)}")
        for name in ("gravity", "tip_mass", "mu", "joint_friction"):
            if getattr(self, name) < 0.0:
                raise ParameterError(f"{name} must be >= 0, got {getattr(self, name)}")
        R, L = self.contact_radius, self.link_length
        # segments, base to tip, and each one's alpha
        segments = (n,) if self.segment_links is None else _integers("segment_links", self.segment_links)
        if any(k < 1 for k in segments) or sum(segments) != n:
            raise ParameterError(f"segment_links must be links per segment, each >= 1, adding up to n_links ({n}), "
                                 f"got {list(segments)}")
        alphas = _uniform("orientation_angle", self.orientation_angle, "segment_orientation_angle",
                          self.segment_orientation_angle, len(segments), "segment")
        for s_, a in enumerate(alphas):
            if not -math.pi / 2 - 1e-12 <= a <= math.pi / 2 + 1e-12:
                raise ParameterError(f"{'orientation_angle' if self.segment_orientation_angle is None else f'segment_orientation_angle[{s_}]'}"
                                     f" must be in [-pi/2, pi/2] rad, got {a}")
        object.__setattr__(self, "segment_links", segments)
        object.__setattr__(self, "segment_orientation_angle", alphas)
        object.__setattr__(self, "orientation_angle", alphas[0] if len(set(alphas)) == 1 else None)
        if self.cable_angles is None:
            if len(segments) > 1:
                raise ParameterError("cable_angles must list every cable's angle on a robot of several segments "
                                     "(the paper's layout is one segment's)")
            angles = default_cable_angles(alphas[0])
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
        object.__setattr__(self, "n_cables", len(angles))
        n_cables = len(angles)
        radii = _uniform("cable_radius", self.cable_radius, "cable_radii", self.cable_radii, n_cables, "cable")
        for j, r in enumerate(radii):
            name = "cable_radius" if self.cable_radii is None else f"cable_radii[{j}]"
            if r <= 0.0:
                raise ParameterError(f"{name} must be > 0 m, got {r}")
            if r >= R:
                raise ParameterError(
                    f"{name} must be smaller than contact_radius (r < R is required for the "
                    f"cable holes to lie on the contact surfaces), got r = {r} m, R = {R} m")
        object.__setattr__(self, "cable_radii", radii)
        object.__setattr__(self, "cable_radius", radii[0] if len(set(radii)) == 1 else None)
        if self.cable_segment is None:
            if len(segments) > 1:
                raise ParameterError("cable_segment must give, for each cable, the segment (1-based) on whose last "
                                     "link it ends: the robot has several segments")
            ends = (len(segments),) * n_cables
        else:
            ends = _integers("cable_segment", self.cable_segment)
            if len(ends) != n_cables:
                raise ParameterError(f"cable_segment must have one value per cable ({n_cables}), got {len(ends)}")
            bad = [j for j, e in enumerate(ends) if not 1 <= e <= len(segments)]
            if bad:
                raise ParameterError(f"cable_segment[{bad[0]}] must be a segment, 1 to {len(segments)}, got "
                                     f"{ends[bad[0]]}")
        last_link = np.cumsum(segments)                                      # the last link of each segment
        crossed = tuple(int(last_link[e - 1]) - 1 for e in ends)             # joints 1..crossed[j]
        for j, c in enumerate(crossed):
            if c < 1:
                raise ParameterError(f"cable_segment[{j}]: cable {j + 1} would end on link 1, the base, and cross "
                                     f"no joint")
        object.__setattr__(self, "cable_segment", ends)
        object.__setattr__(self, "crossed", crossed)
        masses = ((0.0,) * (n - 1) if self.link_mass is None and self.link_masses is None else   # default: none
                  _uniform("link_mass", self.link_mass, "link_masses", self.link_masses, n - 1, "link of 2..n"))
        for i, m in enumerate(masses):
            if m < 0.0:
                name = "link_mass" if self.link_masses is None else f"link_masses[{i}]"
                raise ParameterError(f"{name} must be >= 0, got {m}")
        object.__setattr__(self, "link_masses", masses)
        object.__setattr__(self, "link_mass", masses[0] if len(set(masses)) == 1 else None)
        all_masses = np.array((0.0,) + masses)
        all_masses.setflags(write=False)
        object.__setattr__(self, "masses", all_masses)
        object.__setattr__(self, "defaulted", frozenset(defaulted))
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
            value = getattr(self, _EVERY.get(name, name))           # (every cable's radius, every link's mass)
            values = value if isinstance(value, tuple) else (value,)
            if any(abs(v) > limit for v in values):
                raise ParameterError(f"{name} must be within +-{limit:g} {unit}, got {value}")
        object.__setattr__(self, "calibrated_tensions", any(g != 1.0 for g in self.tension_gain)
                           or any(b != 0.0 for b in self.tension_bias))

        psi = np.asarray(angles)
        holes = np.asarray(radii)[:, None] * np.stack([np.cos(psi), np.sin(psi)], axis=1)   # (n_cables, 2)
        axis_odd = np.array([0.0, 1.0, 0.0])
        segment_of_link = np.repeat(np.arange(len(segments)), segments)       # (n_links,) 0-based
        axes = np.array([axis_odd if k % 2 == 1 else                          # joint k: Rz(-alpha_s) y when even,
                         np.array([math.sin(alphas[segment_of_link[k]]),     # s the segment of link k + 1
                                   math.cos(alphas[segment_of_link[k]]), 0.0])
                         for k in range(1, n)])
        bends = np.cross(axes, np.array([0.0, 0.0, 1.0]))                 # b = a x z
        d = bends[:, :2] @ holes.T                                         # (n_joints, n_cables)
        h = np.sqrt(R * R - d * d)                                         # Eqs. (2), (4)
        # Each link must keep a positive thickness at every cable through it: the top hole (joint above) must
        # lie above the bottom hole (joint below).
        through = np.arange(n - 1)[:, None] < np.asarray(crossed)[None, :]      # (n_joints, n_cables): crosses
        if n > 2:
            thickness = L - 2.0 * R + h[:-1] + h[1:]
            thin = through[1:] & (thickness <= 0.0)
        else:
            thin = through & (L - 2.0 * R + 2.0 * h <= 0.0)
        if np.any(thin):
            j = int(np.flatnonzero(thin.any(axis=0))[0])
            radius = f"cable_radius {radii[j]}" if self.cable_radius is not None else f"cable_radii[{j}] {radii[j]}"
            raise ParameterError(
                f"link_length {L} m is too short for contact_radius {R} m and {radius} m: "
                f"the cable holes of a link would cross (L - 2R + 2 sqrt(R^2 - d^2) > 0 is required)")
        if not through.all():                                              # a cable pulls on no joint past its end
            d, h = np.where(through, d, 0.0), np.where(through, h, 0.0)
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
            masses=np.ascontiguousarray(all_masses, dtype=float), heights=np.ascontiguousarray(h, dtype=float),
            offsets=np.ascontiguousarray(d, dtype=float), crossed=list(crossed)))

    # ------------------------------------------------------------------
    def __reduce__(self) -> tuple[object, ...]:
        """Pickled by its parameters (the derived arrays and the engine's robot are made again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        for name in self.defaulted:
            values[name] = None
        return (_rebuild, (values,))

    def replace(self, **changes: object) -> "RobotParams":
        """A copy with some parameters changed (validated again). What was left at its default is derived
        again (the paper's cable layout follows a new ``orientation_angle``); a common value changed
        (``orientation_angle``, ``cable_radius``, ``link_mass``) replaces its list where the list was derived
        or is uniform, and is refused where the list's values differ."""
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        unknown = set(changes) - set(values)
        if unknown:
            raise ParameterError(f"unknown robot parameter(s): {', '.join(sorted(unknown))}")
        for name in self.defaulted:
            values[name] = None
        for scalar, every in PAIRED_KEYS:
            if scalar in changes and every not in changes:
                if every not in self.defaulted and len(set(values[every])) > 1:
                    raise ParameterError(f"{scalar}: this robot gives {every} with different values; change "
                                         f"{every} instead")
                values[every] = None
            elif every in changes and scalar not in changes:
                values[scalar] = None
        values.update(changes)
        return RobotParams(**values)


#: The optional keys whose value is derived where not given.
_OPTIONAL = ("cable_angles", "tension_gain", "tension_bias", "segment_links", "segment_orientation_angle",
             "cable_radii", "cable_segment", "link_masses")
#: A common value and the list of every item's it stands for.
PAIRED_KEYS = (("orientation_angle", "segment_orientation_angle"), ("cable_radius", "cable_radii"),
               ("link_mass", "link_masses"))
#: The list holding every item's value of a parameter given as one (its range is checked on every item).
_EVERY = {"cable_radius": "cable_radii", "link_mass": "link_masses"}


def _integers(name: str, value: object) -> tuple[int, ...]:
    """A list of integers, or ParameterError naming ``name``."""
    try:
        items = list(value)                                   # type: ignore[call-overload]
    except TypeError:
        raise ParameterError(f"{name} must be a list of integers, got {value!r}") from None
    if not items:
        raise ParameterError(f"{name} must not be empty")
    for i, v in enumerate(items):
        if isinstance(v, bool) or not isinstance(v, Integral):
            raise ParameterError(f"{name}[{i}] must be an integer, got {v!r}")
    return tuple(int(v) for v in items)


def _uniform(scalar: str, value: object, every: str, values: object, count: int, what: str) -> tuple[float, ...]:
    """``count`` reals: ``values`` (one per ``what``), or ``value`` for each; ParameterError naming the key where
    neither is given, the lengths differ, or both are given and disagree."""
    if values is None:
        if value is None:
            raise ParameterError(f"{scalar} (or {every}, one per {what}) must be given")
        return (_real(scalar, value),) * count
    try:
        items = tuple(_real(f"{every}[{i}]", v) for i, v in enumerate(values))   # type: ignore[arg-type]
    except TypeError:
        raise ParameterError(f"{every} must be a list of one number per {what}, got {values!r}") from None
    if len(items) != count:
        raise ParameterError(f"{every} must have one value per {what} ({count}), got {len(items)}")
    if value is not None and any(v != _real(scalar, value) for v in items):
        raise ParameterError(f"give {scalar} or {every}, not both with different values ({scalar} = {value!r}, "
                             f"{every} = {list(items)})")
    return items


def _rebuild(values: dict[str, object]) -> RobotParams:
    """A pickled RobotParams (see RobotParams.__reduce__)."""
    return RobotParams(**values)
