"""Independent statics of a cable-driven rolling-joint snake robot, by energy minimisation.

An oracle for the tests: the static equilibrium of the robot of Hu et al.,
"Static Modeling of a Class of Stiffness-Adjustable Snake-Like Robots with
Gravity Compensation", Robotics 2023, written from first principles and from
the project's contract (docs/CONVENTIONS.md) alone, for robots of one or more
segments. It shares no code with the product and is built differently from
the paper's force balance (Eqs. (1)-(17)) and its Gauss-Seidel iteration
(Algorithm 4):

* Link frames are composed as rigid transforms, the way the robot's URDF
  describes a rolling joint: from link k's centre, (L/2 - R) along z to the
  centre of curvature of its top surface (joint k), a rotation theta_k/2 about
  the joint axis, 2R along the rolled axis to the centre of curvature of link
  k+1's bottom surface, another theta_k/2, and (L/2 - R) on to link k+1's
  centre. This is the paper's Eq. (19) written differently (the tests hold
  the two equal).
* A cable's length is the sum, over the gaps it crosses, of the 3-D Euclidean
  distance between its hole on link k's top contact surface and its hole on
  link k+1's bottom contact surface (the runs inside the rigid links are
  constant and left out).
* The equilibria are the local minima of the potential
  V(theta) = sum_j T_j l_j(theta) - sum_i m_i g . p_i - m_tip g . p_tip - F . p_tip
  over theta in (-pi/2, pi/2)^(n-1): L-BFGS-B from several starts, then
  Newton on the analytic gradient with a complex-step Hessian; only minima
  whose Hessian is positive definite are reported.

The gradient is derived here from the rolling contact: a small increase of
theta_k turns every link beyond joint k about the line of contact of the two
cylinders (the instantaneous centre of rolling without slip), c_k, about the
joint axis w_k in base_link. A point X beyond the joint moves by
dX/dtheta_k = w_k x (X - c_k), so dV/dtheta_k is minus the moment about that
line of the cable pulls at the cut, the links' weights beyond it and the tip
load. A gap's length changes with its own joint only, so the cable terms are
computed in link k's frame: d l_jk/dtheta_k = a_k . ((h_jk - c_k) x u_jk), h_jk
the hole on link k+1, u_jk the gap's unit vector. Every expression is
complex-analytic (no abs, no norm), so a complex step differentiates V to
machine precision (the tests hold the gradient to it). The Hessian is central
differences of the gradient (see `potential_hessian`).

Accuracy: Newton stops on a step below 1e-12 rad and its last step is
typically 1e-16 rad; the gradient is exact to rounding except within about
1e-7 rad of an angle where a cable's two holes meet (theta_k = 2 asin(d/R),
e.g. theta_k = 0 for a cable across a straight joint's line of contact),
where the gap's direction is rounding noise and the error of the cable's
term is bounded by T_j times the hole's tiny distance from the contact line
(at most about 3e-10 N m for the paper's robots, at exactly such an angle 0).

Robot description (parameter-file keys of docs/CONVENTIONS.md, plus the
multi-segment extension):

* ``segment_links`` -- links per segment, base to tip (sum = n_links;
  default ``[n_links]``).
* ``segment_orientation_angle`` [rad] -- alpha_s of each segment (default:
  ``orientation_angle`` for every segment). Joint k turns about +y of link k
  when k is odd and about Rz(-alpha_s) y when k is even, s being the segment
  of link k+1.
* ``cable_angles`` [rad] -- psi_j, one per cable (default: the paper's layout
  (0, pi - alpha, pi, 2 pi - alpha) with alpha = ``orientation_angle``);
  ``cable_radii`` [m] -- r_j, one per cable (default ``cable_radius``).
* ``cable_segment`` -- for each cable the segment (1-based) on whose last
  link it ends (default: every cable ends on the distal link).
* ``link_masses`` [kg] -- links 2..n (n-1 values; default ``link_mass``
  each). Link 1 is the fixed base.

Notation
--------
=============  =================================================  =========
symbol         name                                               unit
=============  =================================================  =========
n              number of links (link 1 is the base)               -
L              centre-to-centre distance of two straight links    m
R              radius of both cylindrical contact surfaces        m
h              L/2 - R, a link's centre to the centre of          m
               curvature of its top (or bottom) surface
r_j, psi_j     radius and angle of cable j's holes                m, rad
d_jk           distance of cable j's hole from joint k's axis     m
               in the link's x-y plane
alpha_s        orientation angle of segment s                     rad
a_k            axis of joint k in link k (and link k+1)           -
theta_k        rotation of link k+1 relative to link k about a_k  rad
p_i, R_i       centre and orientation of link i in base_link      m, -
c_k, w_k       contact point and axis of joint k in base_link     m, -
T_j, l_j       tension and length (across the gaps) of cable j    N, m
m_i, m_tip     mass of link i (i >= 2), point mass at the tip     kg
g              gravity in base_link, R(q_wb)^T (0, 0, -g)         m/s^2
F              constant force on the tip point, base_link         N
V              potential                                          J
=============  =================================================  =========

Examples
--------
>>> rob = robot(n_links=6, link_length=0.012, contact_radius=0.006,
...             cable_radius=0.0035, orientation_angle=0.0)
>>> eq = equilibrium(rob, [0.0, 2.4, 0.0, 5.1])   # Table 1, Est.*
>>> np.round(np.degrees(eq.theta), 2)
array([28.99, 28.99, 28.99, 28.99, 28.99])
>>> np.round(eq.tip_position * 1e3, 2) + 0.0
array([47.04,  0.  , 14.85])
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import numpy.typing as npt
from scipy import linalg, optimize

__all__ = [
    "OracleError",
    "Robot",
    "Equilibrium",
    "robot",
    "robot_from_yaml",
    "gravity_in_base",
    "link_frames",
    "contact_frames",
    "gap_lengths",
    "cable_lengths",
    "potential",
    "potential_gradient",
    "potential_hessian",
    "no_gravity_angles",
    "equilibria",
    "equilibrium",
    "tip_pose",
    "rotation_matrix",
    "quaternion_from_matrix",
]

FloatArray = npt.NDArray[np.float64]

_HALF_PI = 0.5 * math.pi
_FD_STEP = 1e-4  # [rad] step of the Hessian's central differences (see _hessian)

# Keys of the node's and estimator's run-time parameters that may share a parameter file: not robot
# geometry or loads, so robot_from_yaml passes over them (docs/CONVENTIONS.md, "The node's parameters").
RUNTIME_KEYS = frozenset({
    "solver", "tolerance", "max_iterations", "base_orientation", "imu_rotation", "max_orientation_age",
    "orientation_timeout", "held_orientation_rate", "tension_stddev", "gravity_compensation", "measured_tip_sigma",
    "measured_theta_sigma", "max_measurement_age", "cable_names", "base_frame", "publish_markers",
    "marker_rate", "compliance_rate", "input_qos_depth", "input_qos_reliable", "executor",
    "use_sim_time", "qos_overrides", "command_tension_range", "command_max_compliance", "frame_prefix",
})

# Documented keys this model does not include: accepted only at the value that means "absent", so that
# nothing a file says is silently dropped. frame_rotation/frame_translation concern measured data only
# and do not change the statics: any value is accepted.
_NEUTRAL_KEYS = {
    "tip_moment": 0.0, "base_tilt": 0.0, "tension_gain": 1.0, "tension_bias": 0.0, "mu": 0.0,
    "joint_friction": 0.0,
}
_STATICS_FREE_KEYS = frozenset({"frame_rotation", "frame_translation"})

_ROBOT_KEYS = frozenset({
    "n_links", "link_length", "contact_radius", "cable_radius", "orientation_angle", "link_mass",
    "base_offset", "tip_offset", "gravity", "cable_angles", "tip_mass", "tip_force",
    "segment_links", "segment_orientation_angle", "cable_radii", "cable_segment", "link_masses",
})


class OracleError(ValueError):
    """A robot description or an argument the oracle cannot take; the message names it."""


# ----------------------------------------------------------------------------------------------------
# Rotations
# ----------------------------------------------------------------------------------------------------
def _skew(v: npt.ArrayLike) -> np.ndarray:
    """[v]_x, (3,) -> (3, 3): the matrix with [v]_x u = v x u."""
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _axis_rotations(axes: tuple[np.ndarray, np.ndarray], angles: np.ndarray) -> np.ndarray:
    """Rot(a_k, phi_k) by Rodrigues' formula, one axis per joint.

    Parameters
    ----------
    axes : ([a_k]_x, a_k a_k^T), each (m, 3, 3), of real unit axes a_k (`Robot.axis_terms`).
    angles : (..., m) angles phi_k [rad], real or complex (complex steps pass through).

    Returns
    -------
    (..., m, 3, 3) rotation matrices I cos phi + [a]_x sin phi + a a^T (1 - cos phi).
    """
    skews, outers = axes
    c = np.cos(angles)[..., None, None]
    s = np.sin(angles)[..., None, None]
    return c * np.eye(3) + s * skews + (1.0 - c) * outers


def rotation_matrix(q: npt.ArrayLike) -> FloatArray:
    """Rotation matrix of a unit quaternion.

    Parameters
    ----------
    q : (4,) quaternion (x, y, z, w); its norm must be 1 within 1e-6.

    Returns
    -------
    (3, 3) R(q), rotating vectors of the quaternion's body frame into its reference frame.

    Examples
    --------
    >>> rotation_matrix([1.0, 0.0, 0.0, 0.0]) @ [0.0, 0.0, 1.0]   # ceiling-mounted: z turns to -z
    array([ 0.,  0., -1.])
    """
    q = _vector(q, 4, "q_wb")
    norm = float(np.sqrt(q @ q))
    if abs(norm - 1.0) > 1e-6:
        raise OracleError(f"q_wb: a unit quaternion (x, y, z, w) is needed, its norm is {norm!r}")
    x, y, z, w = q / norm
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def quaternion_from_matrix(rot: npt.ArrayLike) -> FloatArray:
    """Unit quaternion (x, y, z, w) of a rotation matrix, w >= 0 (Shepperd's method).

    Parameters
    ----------
    rot : (3, 3) rotation matrix.

    Returns
    -------
    (4,) quaternion (x, y, z, w) with w >= 0 (q and -q are the same rotation).

    Examples
    --------
    >>> quaternion_from_matrix(np.diag([1.0, -1.0, -1.0]))
    array([1., 0., 0., 0.])
    """
    m = np.asarray(rot, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    candidates = (trace, m[0, 0], m[1, 1], m[2, 2])
    big = int(np.argmax(candidates))
    if big == 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif big == 1:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif big == 2:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    q = np.array(q)
    q /= math.sqrt(float(q @ q))
    return -q if q[3] < 0.0 else q


# ----------------------------------------------------------------------------------------------------
# Input checks
# ----------------------------------------------------------------------------------------------------
def _vector(value: Any, size: int | None, name: str) -> FloatArray:
    try:
        out = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise OracleError(f"{name}: numbers are needed, got {value!r}") from err
    if out.ndim != 1 or (size is not None and out.shape[0] != size):
        want = f"({size},)" if size is not None else "a list"
        raise OracleError(f"{name}: shape {want} is needed, got shape {out.shape}")
    if not np.all(np.isfinite(out)):
        raise OracleError(f"{name}: finite values are needed, got {out.tolist()}")
    return out


def _scalar(value: Any, name: str, *, minimum: float | None = None, strict: bool = False) -> float:
    if isinstance(value, bool):
        raise OracleError(f"{name}: a number is needed, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError) as err:
        raise OracleError(f"{name}: a number is needed, got {value!r}") from err
    if not math.isfinite(out):
        raise OracleError(f"{name}: a finite number is needed, got {out!r}")
    if minimum is not None and (out <= minimum if strict else out < minimum):
        raise OracleError(f"{name}: {'>' if strict else '>='} {minimum} is needed, got {out!r}")
    return out


def _integers(value: Any, name: str) -> tuple[int, ...]:
    items = list(value) if isinstance(value, (list, tuple, np.ndarray)) else []
    if not items or not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in items):
        raise OracleError(f"{name}: a non-empty list of integers is needed, got {value!r}")
    return tuple(int(v) for v in items)


# ----------------------------------------------------------------------------------------------------
# The robot
# ----------------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Robot:
    """A validated robot of one or more segments (SI units; see the module's notation).

    Attributes
    ----------
    n_links : n, links 1..n; link 1 is the fixed base.
    link_length : L [m].
    contact_radius : R [m].
    segment_links : (S,) links per segment, base to tip, summing to n.
    segment_orientation_angle : (S,) alpha_s [rad].
    cable_angles : (N,) psi_j [rad], counter-clockwise about +z from +x.
    cable_radii : (N,) r_j [m], each below R.
    cable_segment : (N,) the segment (1-based) on whose last link cable j ends.
    link_masses : (n-1,) masses of links 2..n [kg].
    tip_mass : [kg] point mass at the tip.
    tip_force : (3,) [N] constant force on the tip point, base_link.
    gravity : g [m/s^2].
    base_offset : [m] base_link origin to the base link's bottom face, along z.
    tip_offset : [m] tip point beyond the distal link's free end, along its axis.
    """

    n_links: int
    link_length: float
    contact_radius: float
    segment_links: tuple[int, ...]
    segment_orientation_angle: tuple[float, ...]
    cable_angles: FloatArray
    cable_radii: FloatArray
    cable_segment: tuple[int, ...]
    link_masses: FloatArray
    tip_mass: float = 0.0
    tip_force: FloatArray = field(default_factory=lambda: np.zeros(3))
    gravity: float = 9.8
    base_offset: float = 0.0
    tip_offset: float = 0.0

    def __post_init__(self) -> None:
        n = self.n_links
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
            raise OracleError(f"n_links: an integer >= 2 is needed, got {n!r}")
        _scalar(self.link_length, "link_length", minimum=0.0, strict=True)
        R = _scalar(self.contact_radius, "contact_radius", minimum=0.0, strict=True)
        seg = self.segment_links
        if any(s < 1 for s in seg) or sum(seg) != n:
            raise OracleError(f"segment_links: positive counts summing to n_links = {n} are needed, got {list(seg)}")
        if len(self.segment_orientation_angle) != len(seg):
            raise OracleError(
                f"segment_orientation_angle: one angle per segment ({len(seg)}) is needed, "
                f"got {len(self.segment_orientation_angle)}")
        n_cables = self.cable_angles.shape[0]
        if n_cables < 1:
            raise OracleError("cable_angles: at least one cable is needed")
        if self.cable_radii.shape != (n_cables,):
            raise OracleError(f"cable_radii: one radius per cable ({n_cables}) is needed, "
                              f"got shape {self.cable_radii.shape}")
        if np.any(self.cable_radii < 0.0) or np.any(self.cable_radii >= R):
            raise OracleError(
                f"cable_radii: 0 <= r_j < contact_radius = {R} is needed (a hole must lie on the contact "
                f"cylinder), got {self.cable_radii.tolist()}")
        if len(self.cable_segment) != n_cables:
            raise OracleError(f"cable_segment: one segment per cable ({n_cables}) is needed, "
                              f"got {len(self.cable_segment)}")
        for j, s in enumerate(self.cable_segment):
            if not 1 <= s <= len(seg):
                raise OracleError(f"cable_segment: cable {j + 1} ends in segment {s}, not one of 1..{len(seg)}")
            if sum(seg[:s]) < 2:
                raise OracleError(f"cable_segment: cable {j + 1} would end on the base link and cross no joint")
        if self.link_masses.shape != (n - 1,) or np.any(self.link_masses < 0.0):
            raise OracleError(f"link_masses: {n - 1} masses >= 0 (links 2..n) are needed, "
                              f"got {self.link_masses.tolist()}")
        _scalar(self.tip_mass, "tip_mass", minimum=0.0)
        _scalar(self.gravity, "gravity", minimum=0.0)
        _scalar(self.base_offset, "base_offset")
        _scalar(self.tip_offset, "tip_offset")
        if self.tip_force.shape != (3,):
            raise OracleError(f"tip_force: shape (3,) is needed, got {self.tip_force.shape}")
        for name in ("cable_angles", "cable_radii", "link_masses", "tip_force"):
            getattr(self, name).setflags(write=False)

    @property
    def n_joints(self) -> int:
        """n - 1."""
        return self.n_links - 1

    @property
    def n_cables(self) -> int:
        """N."""
        return int(self.cable_angles.shape[0])

    @cached_property
    def link_segment(self) -> np.ndarray:
        """(n,) the segment (1-based) of every link."""
        return np.repeat(np.arange(1, len(self.segment_links) + 1), self.segment_links)

    @cached_property
    def joint_axes(self) -> FloatArray:
        """(n-1, 3) a_k in link k: +y for odd k, Rz(-alpha_s) y for even k (s: segment of link k+1)."""
        axes = np.zeros((self.n_joints, 3))
        for k in range(1, self.n_links):  # joint k, 1-based
            if k % 2 == 1:
                axes[k - 1] = (0.0, 1.0, 0.0)
            else:
                alpha = self.segment_orientation_angle[self.link_segment[k] - 1]  # link k+1 is index k
                axes[k - 1] = (math.sin(alpha), math.cos(alpha), 0.0)  # Rz(-alpha) (0, 1, 0)
        axes.setflags(write=False)
        return axes

    @cached_property
    def axis_terms(self) -> tuple[FloatArray, FloatArray]:
        """([a_k]_x, a_k a_k^T), each (n-1, 3, 3): the constant parts of Rodrigues' formula."""
        skews = np.stack([_skew(a) for a in self.joint_axes])
        outers = np.einsum("ka,kb->kab", self.joint_axes, self.joint_axes)
        return skews, outers

    @cached_property
    def cable_end_link(self) -> np.ndarray:
        """(N,) the link (1-based) each cable is fixed to: the last link of its segment."""
        ends = np.cumsum(self.segment_links)
        return np.array([ends[s - 1] for s in self.cable_segment])

    @cached_property
    def crossing(self) -> FloatArray:
        """(N, n-1) 1 where cable j crosses the gap of joint k (k < its end link), else 0."""
        k = np.arange(1, self.n_links)
        out = (k[None, :] < self.cable_end_link[:, None]).astype(float)
        out.setflags(write=False)
        return out

    @cached_property
    def holes(self) -> tuple[FloatArray, FloatArray]:
        """Cable holes at every gap: (top, bottom), each (N, n-1, 3) [m].

        top[j, k-1] is cable j's hole on link k's top surface, in link k; bottom[j, k-1] its hole on link
        k+1's bottom surface, in link k+1. Both surfaces are cylinders of radius R about a_k, their axes
        at z = +h (link k) and z = -h (link k+1), h = L/2 - R. A hole at q = r_j (cos psi_j, sin psi_j)
        lies d = |q - (q . a_k) a_k| from the axis, hence sqrt(R^2 - d^2) from it along z (the paper's
        Eqs. (2), (4) for the axes +y and Rz(alpha) y).
        """
        h = 0.5 * self.link_length - self.contact_radius
        q = self.cable_radii[:, None] * np.stack([np.cos(self.cable_angles), np.sin(self.cable_angles)], axis=1)
        along = q @ self.joint_axes[:, :2].T                     # (N, n-1): q . a_k
        d2 = np.einsum("ja,ja->j", q, q)[:, None] - along ** 2   # squared distance from the axis
        rise = np.sqrt(self.contact_radius ** 2 - d2)
        top = np.empty((self.n_cables, self.n_joints, 3))
        top[..., 0] = q[:, None, 0]
        top[..., 1] = q[:, None, 1]
        bottom = top.copy()
        top[..., 2] = h + rise
        bottom[..., 2] = -h - rise
        top.setflags(write=False)
        bottom.setflags(write=False)
        return top, bottom


def robot(**keys: Any) -> Robot:
    """Build a Robot from parameter-file keys (docs/CONVENTIONS.md) and the multi-segment ones.

    Parameters
    ----------
    **keys
        n_links, link_length [m], contact_radius [m], cable_radius [m], orientation_angle [rad]
        (required unless both segment_orientation_angle and cable_angles are given; cable_radius
        unless cable_radii is), link_mass [kg] (0), base_offset [m] (0), tip_offset [m] (0),
        gravity [m/s^2] (9.8), cable_angles [rad] (the paper's layout), tip_mass [kg] (0),
        tip_force [N] (0, 0, 0), segment_links, segment_orientation_angle [rad], cable_radii [m],
        cable_segment, link_masses [kg]. The documented keys this model leaves out (tip_moment,
        base_tilt, tension_gain, tension_bias, mu, joint_friction) are accepted only at their
        neutral values; frame_rotation and frame_translation do not change the statics.

    Returns
    -------
    Robot

    Raises
    ------
    OracleError
        Naming the key that is unknown, missing or wrong.

    Examples
    --------
    >>> rob = robot(n_links=4, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
    ...             orientation_angle=math.pi / 2)
    >>> rob.joint_axes.round(12) + 0.0
    array([[0., 1., 0.],
           [1., 0., 0.],
           [0., 1., 0.]])
    """
    unknown = sorted(set(keys) - _ROBOT_KEYS - set(_NEUTRAL_KEYS) - _STATICS_FREE_KEYS)
    if unknown:
        raise OracleError(f"unknown robot key {unknown[0]!r}")
    for name, neutral in _NEUTRAL_KEYS.items():
        if name in keys:
            values = np.atleast_1d(np.array(keys[name], dtype=float))
            if not np.all(values == neutral):
                raise OracleError(f"{name}: not modelled by the independent statics; only {neutral} is accepted, "
                                  f"got {keys[name]!r}")

    def need(name: str) -> Any:
        if name not in keys:
            raise OracleError(f"missing robot key {name!r}")
        return keys[name]

    n = need("n_links")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise OracleError(f"n_links: an integer is needed, got {n!r}")
    n = int(n)
    segments = _integers(keys.get("segment_links", [n]), "segment_links")
    if "segment_orientation_angle" in keys:
        alphas = tuple(float(a) for a in _vector(keys["segment_orientation_angle"], len(segments),
                                                 "segment_orientation_angle"))
    else:
        alpha = _scalar(need("orientation_angle"), "orientation_angle")
        alphas = (alpha,) * len(segments)
    if "cable_angles" in keys:
        psi = _vector(keys["cable_angles"], None, "cable_angles")
    else:
        alpha = _scalar(need("orientation_angle"), "orientation_angle")
        psi = np.array([0.0, math.pi - alpha, math.pi, 2.0 * math.pi - alpha])  # docs: default layout
    n_cables = psi.shape[0]
    if "cable_radii" in keys:
        radii = _vector(keys["cable_radii"], n_cables, "cable_radii")
    else:
        radii = np.full(n_cables, _scalar(need("cable_radius"), "cable_radius", minimum=0.0))
    if "cable_segment" in keys:
        cable_segment = _integers(keys["cable_segment"], "cable_segment")
    else:
        cable_segment = (len(segments),) * n_cables
    if "link_masses" in keys:
        masses = _vector(keys["link_masses"], n - 1 if n >= 2 else None, "link_masses")
    else:
        masses = np.full(max(n - 1, 0), _scalar(keys.get("link_mass", 0.0), "link_mass", minimum=0.0))
    return Robot(
        n_links=n,
        link_length=_scalar(need("link_length"), "link_length"),
        contact_radius=_scalar(need("contact_radius"), "contact_radius"),
        segment_links=segments,
        segment_orientation_angle=alphas,
        cable_angles=psi,
        cable_radii=radii,
        cable_segment=cable_segment,
        link_masses=masses,
        tip_mass=_scalar(keys.get("tip_mass", 0.0), "tip_mass"),
        tip_force=_vector(keys.get("tip_force", [0.0, 0.0, 0.0]), 3, "tip_force"),
        gravity=_scalar(keys.get("gravity", 9.8), "gravity"),
        base_offset=_scalar(keys.get("base_offset", 0.0), "base_offset"),
        tip_offset=_scalar(keys.get("tip_offset", 0.0), "tip_offset"),
    )


_YAML_INT = re.compile(r"[-+]?[0-9]+\Z")
_YAML_FLOAT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?\Z")


def _yaml_scalar(text: str) -> Any:
    text = text.strip()
    if _YAML_INT.match(text):
        return int(text)
    if _YAML_FLOAT.match(text):
        return float(text)
    if text in ("true", "True", "TRUE", "false", "False", "FALSE"):
        return text.lower() == "true"
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "'\"":
        return text[1:-1]
    return text


def robot_from_yaml(path: str | Path) -> Robot:
    """Read a robot from a ROS 2 parameter file: the ``ros__parameters`` of its first node.

    A small reader of the parameter-file form docs/CONVENTIONS.md shows (block mappings, scalars,
    one-line flow lists, comments); the node's run-time parameters are passed over.

    Parameters
    ----------
    path : the YAML file.

    Returns
    -------
    Robot

    Raises
    ------
    OracleError
        The file's form is not read by this reader, or a robot key is wrong (named).
    """
    path = Path(path)
    lines = path.read_text(encoding="utf-8").splitlines()
    params: dict[str, Any] = {}
    stage = 0  # 0: before the node, 1: in the node, 2: in ros__parameters
    param_indent = None
    skip_deeper = None
    for number, raw in enumerate(lines, start=1):
        line = re.sub(r"\s+#.*$|^#.*$", "", raw).rstrip()
        if not line.strip():
            continue
        indent = len(line) - len(line.lstrip(" "))
        body = line.strip()
        if body.startswith("- "):
            raise OracleError(f"{path}:{number}: block sequences are not read; write [a, b, ..]")
        key, sep, value = body.partition(":")
        if not sep:
            raise OracleError(f"{path}:{number}: 'key: value' expected, got {body!r}")
        key = key.strip().strip("'\"")
        if stage == 0:
            stage = 1
            continue
        if stage == 1:
            if key == "ros__parameters":
                stage = 2
            continue
        if param_indent is None:
            param_indent = indent
        if indent < param_indent:
            break  # the next node or the end of this one
        if skip_deeper is not None and indent > skip_deeper:
            continue
        skip_deeper = None
        if indent > param_indent:
            raise OracleError(f"{path}:{number}: unexpected indentation")
        value = value.strip()
        if not value:
            skip_deeper = indent  # a nested mapping (qos_overrides): not a robot key
            if key not in RUNTIME_KEYS:
                raise OracleError(f"{path}:{number}: {key!r} has no value")
            continue
        if key in params:
            raise OracleError(f"{path}:{number}: duplicated key {key!r}")
        if value.startswith("["):
            if not value.endswith("]"):
                raise OracleError(f"{path}:{number}: a list must close on its line")
            inner = value[1:-1].strip()
            params[key] = [_yaml_scalar(v) for v in inner.split(",")] if inner else []
        else:
            params[key] = _yaml_scalar(value)
    if stage < 2:
        raise OracleError(f"{path}: no ros__parameters in the first node")
    return robot(**{k: v for k, v in params.items() if k not in RUNTIME_KEYS})


# ----------------------------------------------------------------------------------------------------
# Kinematics
# ----------------------------------------------------------------------------------------------------
def _theta(rob: Robot, theta: Any, *, batch: bool = False) -> np.ndarray:
    arr = np.asarray(theta)
    if arr.dtype.kind not in "fciu":
        raise OracleError(f"theta: numbers are needed, got dtype {arr.dtype}")
    if arr.dtype.kind in "iu":
        arr = arr.astype(float)
    if arr.shape[-1:] != (rob.n_joints,) or (not batch and arr.ndim != 1):
        raise OracleError(f"theta: shape ({'..., ' if batch else ''}{rob.n_joints},) is needed, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise OracleError("theta: finite angles are needed")
    return arr


@dataclass(frozen=True)
class _Joints:
    """Every rolling joint's rigid transform, link k+1 in link k (batched, no chain)."""

    rotation: np.ndarray      # (..., n-1, 3, 3) Rot(a_k, theta_k): link k+1's axes in link k
    translation: np.ndarray   # (..., n-1, 3) link k+1's centre in link k
    contact: np.ndarray       # (..., n-1, 3) the point of the line of contact on the rolled axis, in link k


def _joints(rob: Robot, theta: np.ndarray) -> _Joints:
    """The URDF's rolling joint (docs/CONVENTIONS.md), composed as rigid transforms.

    From link k's centre: (0, 0, h) to joint k, the centre of curvature of link k's top surface;
    Rot(a_k, theta_k / 2); 2R along the rolled z axis to the centre of curvature of link k+1's bottom
    surface (the line of contact lies halfway, R along it); Rot(a_k, theta_k / 2); (0, 0, h) on to link
    k+1's centre. The tests hold this equal to the paper's Eq. (19).
    """
    h = 0.5 * rob.link_length - rob.contact_radius
    half = _axis_rotations(rob.axis_terms, 0.5 * theta)
    rolled_z = half[..., :, 2]                          # the rolled axis, Rot(a, theta/2) e_z
    rotation = half @ half
    joint = np.array([0.0, 0.0, h])
    translation = joint + 2.0 * rob.contact_radius * rolled_z + h * rotation[..., :, 2]
    contact = joint + rob.contact_radius * rolled_z
    return _Joints(rotation, translation, contact)


@dataclass(frozen=True)
class _Chain:
    joints: _Joints
    positions: np.ndarray   # (..., n, 3) p_i
    rotations: np.ndarray   # (..., n, 3, 3) R_i
    contacts: np.ndarray    # (..., n-1, 3) c_k
    axes: np.ndarray        # (..., n-1, 3) w_k = R_k a_k


def _chain(rob: Robot, theta: np.ndarray) -> _Chain:
    """Link frames in base_link: T_{k+1} = T_k T_joint(theta_k), from link 1 at (0, 0, base_offset + L/2)."""
    joints = _joints(rob, theta)
    batch = theta.shape[:-1]
    dtype = np.result_type(theta.dtype, float)
    n = rob.n_links
    P = np.zeros(batch + (n, 3), dtype=dtype)
    Rm = np.zeros(batch + (n, 3, 3), dtype=dtype)
    P[..., 0, 2] = rob.base_offset + 0.5 * rob.link_length
    Rm[..., 0, :, :] = np.eye(3)
    for k in range(n - 1):
        R_k = Rm[..., k, :, :]
        Rm[..., k + 1, :, :] = R_k @ joints.rotation[..., k, :, :]
        P[..., k + 1, :] = P[..., k, :] + (R_k @ joints.translation[..., k, :, None])[..., 0]
    R_base = Rm[..., :-1, :, :]
    contacts = P[..., :-1, :] + np.einsum("...kab,...kb->...ka", R_base, joints.contact)
    axes = np.einsum("...kab,kb->...ka", R_base, rob.joint_axes)
    return _Chain(joints, P, Rm, contacts, axes)


def link_frames(rob: Robot, theta: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Centres and orientations of every link in base_link.

    Parameters
    ----------
    rob : Robot
    theta : (..., n-1) joint angles [rad] (real; complex for complex steps).

    Returns
    -------
    positions : (..., n, 3) p_i [m], link 1 first.
    rotations : (..., n, 3, 3) R_i, link i's axes in base_link (columns).

    Examples
    --------
    >>> rob = robot(n_links=3, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
    ...             orientation_angle=0.0, base_offset=0.01)
    >>> link_frames(rob, [0.0, 0.0])[0][:, 2]
    array([0.016, 0.028, 0.04 ])
    """
    chain = _chain(rob, _theta(rob, theta, batch=True))
    return chain.positions, chain.rotations


def contact_frames(rob: Robot, theta: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Contact points and joint axes in base_link.

    Parameters
    ----------
    rob : Robot
    theta : (..., n-1) joint angles [rad].

    Returns
    -------
    contacts : (..., n-1, 3) c_k [m], the line of contact of joint k's cylinders (on the axis line
        through it), the instantaneous centre of the rolling.
    axes : (..., n-1, 3) w_k = R_k a_k, unit.
    """
    chain = _chain(rob, _theta(rob, theta, batch=True))
    return chain.contacts, chain.axes


def _tip(rob: Robot, chain: _Chain) -> np.ndarray:
    """Tip point: the distal link's centre + (L/2 + tip_offset) along its z axis."""
    return chain.positions[..., -1, :] + (0.5 * rob.link_length + rob.tip_offset) * chain.rotations[..., -1, :, 2]


def tip_pose(rob: Robot, theta: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Tip position and orientation in base_link.

    Parameters
    ----------
    rob : Robot
    theta : (n-1,) joint angles [rad].

    Returns
    -------
    position : (3,) [m], the distal link's centre + (L/2 + tip_offset) along its axis.
    quaternion : (4,) (x, y, z, w), the distal link's orientation, w >= 0.

    Examples
    --------
    >>> rob = robot_from_yaml(Path(__file__).parents[1] / "msg_examples/config/experiment_12link.yaml")
    >>> tip_pose(rob, np.zeros(11))[0]   # the straight robot is 162 mm tall
    array([0.   , 0.   , 0.162])
    """
    theta = _theta(rob, theta)
    if theta.dtype.kind == "c":
        raise OracleError("theta: real angles are needed for the tip pose")
    chain = _chain(rob, theta)
    return _tip(rob, chain), quaternion_from_matrix(chain.rotations[-1])


def _gaps(rob: Robot, joints: _Joints) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every cable's gap at every joint, in link k's frame.

    Returns
    -------
    gap : (..., N, n-1, 3) from the hole on link k's top surface to the hole on link k+1's bottom.
    length : (..., N, n-1) its Euclidean length (crossed or not).
    lever : (..., N, n-1, 3) from the joint's line of contact to the hole on link k+1.
    """
    top, bottom = rob.holes
    hole_bottom = joints.translation[..., None, :, :] + np.einsum(
        "...kab,jkb->...jka", joints.rotation, bottom)               # link k+1's hole, in link k
    gap = hole_bottom - top
    length = np.sqrt(np.einsum("...a,...a->...", gap, gap))     # no abs: complex steps pass through
    return gap, length, hole_bottom - joints.contact[..., None, :, :]


def gap_lengths(rob: Robot, theta: npt.ArrayLike) -> FloatArray:
    """Length of every cable in every gap it crosses.

    Parameters
    ----------
    rob : Robot
    theta : (..., n-1) joint angles [rad].

    Returns
    -------
    (..., N, n-1) [m]: entry (j, k-1) is the distance from cable j's hole on link k's top surface to
    its hole on link k+1's bottom surface, 0 where the cable does not cross that gap.
    """
    joints = _joints(rob, _theta(rob, theta, batch=True))
    return _gaps(rob, joints)[1] * rob.crossing


def cable_lengths(rob: Robot, theta: npt.ArrayLike) -> FloatArray:
    """Length of every cable across the gaps it crosses, l_j.

    The runs inside the rigid links are constant and left out, so l_j is the part of the length that
    the shape changes (and the whole of the potential's cable term).

    Parameters
    ----------
    rob : Robot
    theta : (..., n-1) joint angles [rad].

    Returns
    -------
    (..., N) [m].

    Examples
    --------
    >>> rob = robot(n_links=2, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
    ...             orientation_angle=0.0)
    >>> cable_lengths(rob, [0.0]) * 1e3   # 2 (R - sqrt(R^2 - r^2)) [mm] for every cable
    array([2.25320566, 2.25320566, 2.25320566, 2.25320566])
    """
    return gap_lengths(rob, theta).sum(axis=-1)


# ----------------------------------------------------------------------------------------------------
# Loads and the potential
# ----------------------------------------------------------------------------------------------------
def gravity_in_base(rob: Robot, q_wb: npt.ArrayLike) -> FloatArray:
    """g in base_link: R(q_wb)^T (0, 0, -g).

    Parameters
    ----------
    rob : Robot
    q_wb : (4,) base orientation (x, y, z, w), rotating base_link vectors into the world.

    Returns
    -------
    (3,) [m/s^2].

    Examples
    --------
    >>> rob = robot(n_links=2, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
    ...             orientation_angle=0.0)
    >>> gravity_in_base(rob, [1.0, 0.0, 0.0, 0.0]) + 0.0   # ceiling-mounted
    array([0. , 0. , 9.8])
    """
    return rotation_matrix(q_wb).T @ np.array([0.0, 0.0, -rob.gravity])


@dataclass(frozen=True)
class _Loads:
    tensions: FloatArray  # (N,) T_j
    gravity: FloatArray   # (3,) g in base_link
    tip: FloatArray       # (3,) m_tip g + F, the whole constant force on the tip point


def _loads(rob: Robot, tensions: Any, q_wb: Any, tip_force: Any) -> _Loads:
    T = _vector(tensions, rob.n_cables, "tensions")
    if np.any(T < 0.0):
        raise OracleError(f"tensions: values >= 0 are needed (a cable cannot push), got {T.tolist()}")
    g = gravity_in_base(rob, q_wb)
    F = rob.tip_force + (np.zeros(3) if tip_force is None else _vector(tip_force, 3, "tip_force"))
    return _Loads(T, g, rob.tip_mass * g + F)


def _potential(rob: Robot, loads: _Loads, theta: np.ndarray) -> np.ndarray:
    chain = _chain(rob, theta)
    lengths = (_gaps(rob, chain.joints)[1] * rob.crossing).sum(axis=-1)
    v = lengths @ loads.tensions                                                  # sum_j T_j l_j
    v = v - np.einsum("i,...ia,a->...", rob.link_masses, chain.positions[..., 1:, :], loads.gravity)
    return v - _tip(rob, chain) @ loads.tip


def _gradient(rob: Robot, loads: _Loads, theta: np.ndarray) -> np.ndarray:
    """dV/dtheta from the rolling contact: dX/dtheta_k = w_k x (X - c_k) for X beyond joint k."""
    chain = _chain(rob, theta)
    gap, length, lever = _gaps(rob, chain.joints)
    closed = length == 0.0
    unit = np.where(closed[..., None], 0.0, gap / np.where(closed, 1.0, length)[..., None])
    # d l_jk / d theta_k = u_jk . (a_k x lever_jk) = a_k . (lever_jk x u_jk), all in link k
    # (a closed gap, where the two holes meet, is a minimum of its length: slope 0)
    dlength = np.einsum("ka,...jka->...jk", rob.joint_axes, np.cross(lever, unit))
    grad = np.einsum("j,jk,...jk->...k", loads.tensions, rob.crossing, dlength)
    # weights beyond joint k: -sum_{i>k} m_i w_k . ((p_i - c_k) x g)
    weighted = rob.link_masses[:, None] * chain.positions[..., 1:, :]            # row k-1: link k+1
    first_moment = np.flip(np.cumsum(np.flip(weighted, axis=-2), axis=-2), axis=-2)
    mass_beyond = np.flip(np.cumsum(np.flip(rob.link_masses)))
    C, W = chain.contacts, chain.axes
    arm = first_moment - mass_beyond[:, None] * C
    grad = grad - np.einsum("...ka,...ka->...k", W, np.cross(arm, loads.gravity))
    tip_arm = _tip(rob, chain)[..., None, :] - C
    return grad - np.einsum("...ka,...ka->...k", W, np.cross(tip_arm, loads.tip))


def _hessian(rob: Robot, loads: _Loads, theta: FloatArray) -> FloatArray:
    """Central differences of the analytic gradient: H[i, k] ~ d^2 V / dtheta_i dtheta_k.

    Not a complex step: where a cable's two holes meet (a closed gap, e.g. a cable crossing the line of
    contact of a straight joint) the Euclidean length sqrt(v . v) has v = 0 and a complex step of it
    is meaningless, while the length itself is smooth there. With the step _FD_STEP the truncation
    (~1e-9 relative) and the rounding of nearly closed gaps (~1e-9) stay far below what Newton and the
    stability test need; the equilibrium's accuracy rests on the gradient alone.
    """
    m = theta.shape[0]
    steps = _FD_STEP * np.eye(m)
    grads = _gradient(rob, loads, np.concatenate([theta + steps, theta - steps]))
    return (grads[:m] - grads[m:]) / (2.0 * _FD_STEP)


def potential(rob: Robot, theta: npt.ArrayLike, tensions: npt.ArrayLike,
              q_wb: npt.ArrayLike = (0.0, 0.0, 0.0, 1.0), tip_force: npt.ArrayLike | None = None) -> Any:
    """The potential V(theta).

    V = sum_j T_j l_j(theta) - sum_{i>=2} m_i g . p_i - m_tip g . p_tip - F . p_tip, up to a constant
    (the cable runs inside the links).

    Parameters
    ----------
    rob : Robot
    theta : (..., n-1) joint angles [rad]; complex values give complex steps.
    tensions : (N,) T_j [N], >= 0.
    q_wb : (4,) base orientation (x, y, z, w); default ground-mounted.
    tip_force : (3,) [N] a force on the tip point in base_link, added to the robot's tip_force.

    Returns
    -------
    (...) V [J].
    """
    return _potential(rob, _loads(rob, tensions, q_wb, tip_force), _theta(rob, theta, batch=True))


def potential_gradient(rob: Robot, theta: npt.ArrayLike, tensions: npt.ArrayLike,
                       q_wb: npt.ArrayLike = (0.0, 0.0, 0.0, 1.0),
                       tip_force: npt.ArrayLike | None = None) -> Any:
    """dV/dtheta, analytic (from the rolling contact; see the module docstring).

    Parameters
    ----------
    As `potential`.

    Returns
    -------
    (..., n-1) [N m]: minus the moment about joint k's line of contact of everything beyond it.
    """
    return _gradient(rob, _loads(rob, tensions, q_wb, tip_force), _theta(rob, theta, batch=True))


def potential_hessian(rob: Robot, theta: npt.ArrayLike, tensions: npt.ArrayLike,
                      q_wb: npt.ArrayLike = (0.0, 0.0, 0.0, 1.0),
                      tip_force: npt.ArrayLike | None = None) -> FloatArray:
    """d^2 V / dtheta^2 by central differences of the analytic gradient (not symmetrised).

    Parameters
    ----------
    As `potential`, with theta real (n-1,).

    Returns
    -------
    (n-1, n-1) [N m / rad]; row i is d(grad V)/dtheta_i.
    """
    theta = _theta(rob, theta)
    if theta.dtype.kind == "c":
        raise OracleError("theta: real angles are needed for the Hessian")
    return _hessian(rob, _loads(rob, tensions, q_wb, tip_force), theta.astype(float))


# ----------------------------------------------------------------------------------------------------
# Equilibria
# ----------------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Equilibrium:
    """A stable static equilibrium: a local minimum of V with a positive definite Hessian.

    Attributes
    ----------
    theta : (n-1,) joint angles [rad].
    potential : V [J].
    gradient : (n-1,) dV/dtheta at theta [N m] (~ 0).
    hessian_eigenvalues : (n-1,) eigenvalues of d^2V/dtheta^2, ascending [N m / rad] (all > 0).
    last_step : [rad] the largest component of the last Newton step taken.
    newton_steps : Newton steps of the polish.
    tip_position : (3,) [m] in base_link.
    tip_quaternion : (4,) (x, y, z, w) of the distal link in base_link, w >= 0.
    starts : indices of the starts that reached this equilibrium.
    """

    theta: FloatArray
    potential: float
    gradient: FloatArray
    hessian_eigenvalues: FloatArray
    last_step: float
    newton_steps: int
    tip_position: FloatArray
    tip_quaternion: FloatArray
    starts: tuple[int, ...]


def _torque_scale(rob: Robot, loads: _Loads) -> float:
    """A typical joint torque [N m], to make the tolerances relative."""
    reach = rob.n_links * rob.link_length + rob.tip_offset + rob.contact_radius
    weight = float(rob.link_masses.sum()) * float(np.sqrt(loads.gravity @ loads.gravity))
    cables = float(loads.tensions @ (rob.contact_radius + rob.cable_radii))
    return max(cables + (weight + float(np.sqrt(loads.tip @ loads.tip))) * reach, 1e-300)


def _descend(rob: Robot, loads: _Loads, start: FloatArray, gtol: float) -> FloatArray:
    """L-BFGS-B on V inside the joint limits, with the analytic gradient."""
    bound = _HALF_PI * (1.0 - 1e-9)

    def fun(x: FloatArray) -> tuple[float, FloatArray]:
        return float(_potential(rob, loads, x)), np.asarray(_gradient(rob, loads, x), dtype=float)

    res = optimize.minimize(fun, np.clip(start, -bound, bound), jac=True, method="L-BFGS-B",
                            bounds=[(-bound, bound)] * rob.n_joints,
                            options={"maxiter": 20000, "maxfun": 40000, "ftol": 1e-15, "gtol": gtol})
    return np.asarray(res.x, dtype=float)


def _newton(rob: Robot, loads: _Loads, theta: FloatArray, xtol: float,
            max_steps: int) -> tuple[FloatArray, float, int, bool]:
    """Newton on grad V = 0 while the Hessian is positive definite, with a backtracking line search.

    Returns theta, the largest component of the last step, the steps taken and whether the last step
    was below xtol.
    """
    last = math.inf
    for step_count in range(1, max_steps + 1):
        grad = np.asarray(_gradient(rob, loads, theta), dtype=float)
        hess = _hessian(rob, loads, theta)
        try:
            factor = linalg.cho_factor(0.5 * (hess + hess.T))
        except linalg.LinAlgError:
            return theta, last, step_count - 1, False
        step = -linalg.cho_solve(factor, grad)
        size = float(np.max(np.abs(step)))
        if size <= xtol:
            return theta + step, size, step_count, True
        v0 = float(_potential(rob, loads, theta))
        t = 1.0
        while True:
            trial = theta + t * step
            inside = bool(np.all(np.abs(trial) < _HALF_PI))
            if inside and (t * size < 1e-7 or float(_potential(rob, loads, trial)) <= v0 + 1e-4 * t * (grad @ step)):
                break
            t *= 0.5
            if t < 1e-6:
                return theta, last, step_count - 1, False
        theta = trial
        last = t * size
    return theta, last, max_steps, False


def no_gravity_angles(rob: Robot, tensions: npt.ArrayLike, *, xtol: float = 1e-12,
                      max_newton: int = 50) -> FloatArray:
    """The shape the cables alone give: the minimum of sum_j T_j l_j(theta), from theta = 0.

    Without weights and tip loads every gap length depends on its own joint only, so the joints are
    independent. A joint that no taut cable crosses has no stiffness and stays at 0.

    Parameters
    ----------
    rob : Robot
    tensions : (N,) T_j [N].
    xtol : [rad] Newton's stopping step.
    max_newton : Newton's step limit.

    Returns
    -------
    (n-1,) theta [rad].
    """
    loads = _Loads(_loads(rob, tensions, (0.0, 0.0, 0.0, 1.0), None).tensions, np.zeros(3), np.zeros(3))
    theta = _descend(rob, loads, np.zeros(rob.n_joints), 1e-10 * _torque_scale(rob, loads))
    stiff = np.diag(_hessian(rob, loads, theta)) > 0.0
    polished, _, _, ok = _newton(rob, loads, theta, xtol, max_newton)
    return polished if ok else np.where(stiff, theta, 0.0)


def _start(rob: Robot, tensions: Any, spec: Any, index: int) -> FloatArray:
    if isinstance(spec, str):
        if spec == "no_gravity":
            return no_gravity_angles(rob, tensions)
        if spec == "zero":
            return np.zeros(rob.n_joints)
        raise OracleError(f"starts[{index}]: 'no_gravity', 'zero' or angles are needed, got {spec!r}")
    start = _vector(spec, rob.n_joints, f"starts[{index}]")
    if np.any(np.abs(start) >= _HALF_PI):
        raise OracleError(f"starts[{index}]: angles inside (-pi/2, pi/2) are needed")
    return start


def equilibria(rob: Robot, tensions: npt.ArrayLike, q_wb: npt.ArrayLike = (0.0, 0.0, 0.0, 1.0), *,
               tip_force: npt.ArrayLike | None = None,
               starts: Sequence[Any] = ("no_gravity", "zero"),
               xtol: float = 1e-12, max_newton: int = 50, stability_rtol: float = 1e-9,
               saddle_escapes: int = 3, same_tol: float = 1e-7) -> tuple[Equilibrium, ...]:
    """The stable equilibria reached from the given starts, lowest potential first.

    From every start: L-BFGS-B on V inside the joint limits, then Newton on grad V = 0 with the
    complex-step Hessian until a step is at most ``xtol``. A point where the Hessian is not positive
    definite (a saddle, as the straight robot under its own weight can be) is left along its most
    negative curvature both ways and descended again, at most ``saddle_escapes`` times deep. Only
    points inside the limits whose Hessian's smallest eigenvalue exceeds ``stability_rtol`` times its
    largest magnitude are reported; a neutral joint (no taut cable, no load) is not stable.

    Parameters
    ----------
    rob : Robot
    tensions : (N,) T_j [N], >= 0.
    q_wb : (4,) base orientation (x, y, z, w).
    tip_force : (3,) [N] a tip force in base_link, added to the robot's tip_force.
    starts : each 'no_gravity' (`no_gravity_angles`), 'zero', or (n-1,) angles [rad].
    xtol : [rad] Newton's stopping step.
    max_newton : Newton's step limit per descent.
    stability_rtol : relative threshold on the Hessian's smallest eigenvalue.
    saddle_escapes : depth of saddle escapes per start.
    same_tol : [rad] two results closer than this (largest component) are one equilibrium.

    Returns
    -------
    tuple of Equilibrium, ascending potential; empty when no start reaches a stable equilibrium.
    """
    loads = _loads(rob, tensions, q_wb, tip_force)
    if isinstance(starts, str):
        starts = (starts,)
    gtol = 1e-10 * _torque_scale(rob, loads)
    found: list[tuple[FloatArray, float, int, set[int]]] = []

    def settle(start: FloatArray, index: int, depth: int) -> None:
        x = _descend(rob, loads, start, gtol)
        theta, last, steps, ok = _newton(rob, loads, x, xtol, max_newton)
        hess = _hessian(rob, loads, theta)
        eig, vec = linalg.eigh(0.5 * (hess + hess.T))
        scale = float(np.max(np.abs(eig)))
        if ok and np.all(np.abs(theta) < _HALF_PI) and eig[0] > stability_rtol * scale:
            for known in found:
                if np.max(np.abs(known[0] - theta)) < same_tol:
                    known[3].add(index)
                    return
            found.append((theta, last, steps, {index}))
            return
        if depth >= saddle_escapes or not eig[0] < -stability_rtol * scale:
            return
        for sign in (1.0, -1.0):
            escape = x + sign * 0.02 * vec[:, 0]
            if np.all(np.abs(escape) < _HALF_PI):
                settle(escape, index, depth + 1)

    for index, spec in enumerate(starts):
        settle(_start(rob, tensions, spec, index), index, 0)

    out = []
    for theta, last, steps, hits in found:
        hess = _hessian(rob, loads, theta)
        chain = _chain(rob, theta)
        out.append(Equilibrium(
            theta=theta,
            potential=float(_potential(rob, loads, theta)),
            gradient=np.asarray(_gradient(rob, loads, theta), dtype=float),
            hessian_eigenvalues=linalg.eigvalsh(0.5 * (hess + hess.T)),
            last_step=last,
            newton_steps=steps,
            tip_position=_tip(rob, chain),
            tip_quaternion=quaternion_from_matrix(chain.rotations[-1]),
            starts=tuple(sorted(hits)),
        ))
    return tuple(sorted(out, key=lambda e: e.potential))


def equilibrium(rob: Robot, tensions: npt.ArrayLike, q_wb: npt.ArrayLike = (0.0, 0.0, 0.0, 1.0), *,
                tip_force: npt.ArrayLike | None = None, start: Any = "no_gravity",
                **options: Any) -> Equilibrium | None:
    """The stable equilibrium reached from one start (by default the no-gravity shape, as the paper's
    Algorithm 4 starts), or None.

    Parameters
    ----------
    As `equilibria`, with one ``start``; ``options`` go to `equilibria`. Where the start descends onto
    a saddle and leaves it both ways, the lower of the two equilibria is returned.

    Returns
    -------
    Equilibrium or None.
    """
    found = equilibria(rob, tensions, q_wb, tip_force=tip_force, starts=(start,), **options)
    return found[0] if found else None
