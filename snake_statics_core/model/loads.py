"""What acts on the robot: cable tensions, gravity and tip loads, and their potential.

Notation (the paper's Section 2; docs/CONVENTIONS.md):

===========  =====================================================  ======
symbol       name                                                   unit
===========  =====================================================  ======
T_j          tension of cable j at the base, T_{0,j}                N
g            gravity acceleration vector in base_link,              m/s^2
             R(q_wb)^T (0, 0, -g)
F_i          gravity force on link i, m_i g (Eq. (11))              N
F_tip        external force on the tip point (base_link)            N
M_tip        external moment on the distal link (base_link)         N m
V            potential: sum_jk T_j l_jk - sum_i F_i . p_i           J
             - F_tip . p_tip
===========  =====================================================  ======

The tip load is the robot's constant ``tip_force``/``tip_moment``
(:class:`~snake_statics_core.model.params.RobotParams`) plus the sample's own
(:class:`Load`). A constant force is conservative and keeps d tau/d theta
symmetric; a moment fixed in base_link is not (finite rotations do not
commute), so with a moment, as with cable friction, the loads have no
potential and the Jacobian is not symmetric. The equilibrium equations of a
load are :mod:`snake_statics_core.model.equations`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..records import make_record
from .. import native
from .geometry import normalize_quaternion
from .limits import MAX_TIP_FORCE, MAX_TIP_MOMENT, MAX_TENSION
from .params import RobotParams

__all__ = [
    "Load",
    "make_load",
    "load_of",
    "load_in_base",
    "gravity_in_base",
    "base_gravity",
    "true_tensions",
    "batch_inputs",
    "potential_energy",
    "torque_scale",
    "tip_loads",
    "total_tip_load",
]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Load:
    """What acts on the robot in one static sample (or a batch: leading dims).

    Attributes
    ----------
    tensions : (..., n_cables) [N] cable tensions T_j at the base.
    gravity : (..., 3) [m/s^2] gravity acceleration in base_link (zero = off).
    friction : float [1/rad]
        mu of the cable-friction extension: at joint k a cable carries
        T_j exp(-mu sum_{m<k} |theta_m|) (0 = frictionless, the paper's model).
    tip_force : (..., 3) [N] or None
        External force on the tip point in base_link, on top of the robot's
        constant ``tip_force`` (None = nothing more).
    tip_moment : (..., 3) [N m] or None
        External moment on the distal link in base_link, on top of the
        robot's constant ``tip_moment``.
    """

    tensions: FloatArray
    gravity: FloatArray
    friction: float = 0.0
    tip_force: FloatArray | None = None
    tip_moment: FloatArray | None = None


def tip_loads(params: RobotParams, load: Load) -> tuple[FloatArray, FloatArray]:
    """The whole tip force [N] and moment [N m] in base_link, each (..., 3): the robot's plus the load's."""
    return (total_tip_load(params.tip_force, load.tip_force),
            total_tip_load(params.tip_moment, load.tip_moment))


def total_tip_load(constant: npt.ArrayLike, extra: npt.ArrayLike | None) -> FloatArray:
    """A tip force or moment (..., 3) in base_link: the robot's ``constant`` (3,) plus a sample's ``extra``."""
    total = np.asarray(constant, dtype=float)
    return total if extra is None else total + np.asarray(extra, dtype=float)


def _vector_input(value: npt.ArrayLike | None, name: str, limit: float, unit: str) -> FloatArray | None:
    if value is None:
        return None
    v = np.asarray(value, dtype=float)
    if v.shape != (3,):
        raise InputError(f"{name} must have 3 values (x, y, z in base_link), got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"{name} must be finite, got {v.tolist()}")
    if np.any(np.abs(v) > limit):
        raise InputError(f"{name} must be within +-{limit:g} {unit} per component, got {v.tolist()}")
    v.setflags(write=False)
    return v


def gravity_in_base(orientation: npt.ArrayLike, g: float) -> FloatArray:
    """Gravity acceleration in base_link, R(q_wb)^T (0, 0, -g) [m/s^2].

    ``orientation`` is q_wb (..., 4) as (x, y, z, w), unit.

    Examples
    --------
    >>> gravity_in_base([1.0, 0.0, 0.0, 0.0], 9.8).round(12) + 0.0  # ceiling-mounted
    array([0. , 0. , 9.8])
    """
    q = np.asarray(orientation, dtype=float)
    if q.shape == (4,):                                  # one sample: the same arithmetic on floats
        x, y, z, w = q.tolist()
        return np.array([-g * (2 * (x * z - y * w)), -g * (2 * (y * z + x * w)), -g * (1 - 2 * (x * x + y * y))])
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    row = np.empty(q.shape[:-1] + (3,))                  # R^T e_z = the third row of R(q)
    row[..., 0], row[..., 1], row[..., 2] = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    return -g * row


def base_gravity(params: RobotParams, orientation: npt.ArrayLike) -> FloatArray:
    """Gravity in base_link [m/s^2] (..., 3) of reported q_wb (..., 4), the robot's ``base_tilt`` applied.

    R_true = R(q_wb) Rot(v), so g_base = Rot(v)^T R(q_wb)^T (0, 0, -g)
    (docs/CONVENTIONS.md, "Calibrated parameters").
    """
    g = gravity_in_base(orientation, params.gravity)
    return g if params.tilt_matrix is None else g @ params.tilt_matrix


def true_tensions(params: RobotParams, measured: npt.ArrayLike) -> FloatArray:
    """The tensions [N] (..., n_cables) the cables carry: max(gain x measured + bias, 0).

    The robot's ``tension_gain`` and ``tension_bias`` correct the load cells'
    readings (identity by default); a cable cannot push, hence the floor.
    """
    t = np.asarray(measured, dtype=float)
    if not params.calibrated_tensions:
        return t
    return np.maximum(t * np.asarray(params.tension_gain) + np.asarray(params.tension_bias), 0.0)


def batch_inputs(params: RobotParams, tensions: npt.ArrayLike, orientations: npt.ArrayLike, *,
                 gravity: bool = True) -> tuple[FloatArray, FloatArray]:
    """The solvers' (true tensions (n, n_cables) [N], gravity in base_link (n, 3) [m/s^2]) of measured
    samples: the batch twin of :func:`make_load` (no validation), calibration applied."""
    q = np.atleast_2d(np.asarray(orientations, dtype=float))
    g = base_gravity(params, q) if gravity else np.zeros((len(q), 3))
    return true_tensions(params, np.atleast_2d(tensions)), g


def make_load(params: RobotParams, tensions: npt.ArrayLike,
              orientation: npt.ArrayLike | None = None, *, gravity: bool = True,
              tip_force: npt.ArrayLike | None = None, tip_moment: npt.ArrayLike | None = None) -> Load:
    """Validate one sample's inputs and build its :class:`Load`.

    Parameters
    ----------
    params : RobotParams
    tensions : (n_cables,) [N], finite and >= 0, in cable order, as measured: the load holds
        them calibrated (:func:`true_tensions`); its gravity has the base tilt and its friction is mu.
    orientation : (4,) q_wb as (x, y, z, w), or None for ground-mounted
        (0, 0, 0, 1). Any finite non-zero quaternion is normalised.
    gravity : bool
        False gives the model without gravity (the paper's Est.*).
    tip_force : (3,) [N] or None
        External force on the tip point, base_link, added to the robot's own.
    tip_moment : (3,) [N m] or None
        External moment on the distal link, base_link, added to the robot's own.

    Raises
    ------
    InputError
        A wrong number of tensions, a non-finite or negative tension, a
        quaternion that cannot be normalised, or a tip load that is not 3
        finite numbers.
    """
    t = np.asarray(tensions, dtype=float)
    if t.shape != (params.n_cables,):
        raise InputError(f"tensions must have {params.n_cables} values (one per cable), "
                         f"got {t.size} (shape {t.shape})")
    if not np.all(np.isfinite(t)):
        raise InputError(f"tensions must be finite, got {t.tolist()}")
    if np.any(t < 0.0):
        bad = [int(j) + 1 for j in np.flatnonzero(t < 0.0)]
        raise InputError(f"tensions must be >= 0 N (a cable can only pull); cable(s) {bad} "
                         f"have {t[t < 0.0].tolist()}")
    if np.any(t > MAX_TENSION):
        raise InputError(f"tensions must be at most {MAX_TENSION:g} N, got {t.tolist()}")
    q = np.array([0.0, 0.0, 0.0, 1.0]) if orientation is None else \
        normalize_quaternion(orientation, name="orientation")
    return load_of(params, t, q, gravity=gravity,
                   tip_force=_vector_input(tip_force, "tip_force", MAX_TIP_FORCE, "N"),
                   tip_moment=_vector_input(tip_moment, "tip_moment", MAX_TIP_MOMENT, "N m"))


def load_of(params: RobotParams, tensions: FloatArray, orientation: FloatArray, *, gravity: bool = True,
            tip_force: FloatArray | None = None, tip_moment: FloatArray | None = None) -> Load:
    """The :class:`Load` of one sample's inputs already checked (:func:`make_load` checks them): measured
    tensions (n_cables,) [N] >= 0, a unit q_wb (4,), tip loads (3,) or None; calibrated as make_load does."""
    g = base_gravity(params, orientation) if gravity else np.zeros(3)
    g.setflags(write=False)
    t = true_tensions(params, tensions)
    return load_in_base(params, t.copy() if t is tensions else t, g, tip_force=tip_force, tip_moment=tip_moment)


def load_in_base(params: RobotParams, tensions: FloatArray, gravity: FloatArray, *,
                 tip_force: FloatArray | None = None, tip_moment: FloatArray | None = None) -> Load:
    """The :class:`Load` of the tensions the cables carry (n_cables,) [N] (calibrated: :func:`true_tensions`;
    the array becomes the load's, read-only) and gravity in base_link (3,) [m/s^2] (read-only, as
    :func:`base_gravity` gives it), with the robot's cable friction."""
    tensions.setflags(write=False)
    return make_record(Load, {"tensions": tensions, "gravity": gravity, "friction": params.mu, "tip_force": tip_force,
                              "tip_moment": tip_moment})


def potential_energy(params: RobotParams, load: Load, theta: FloatArray) -> FloatArray:
    """V(theta) [J] (...,): cable work plus gravity potential; its stationary points are equilibria.

    V = sum_j T_j sum_k l_jk(theta_k) - sum_i m_i g . p_i - m_tip g . p_tip - F_tip . p_tip over the gaps k each
    cable crosses, l_jk = 2 (R - d_jk sin(theta_k/2) - h_jk cos(theta_k/2)) (Eqs. (1)-(4)); computed by the
    engine (``native/model.c``, ``potential_one``), which Newton's method descends where the residual stalls.
    """
    if load.friction:
        raise InputError("with cable friction the loads have no potential (friction is not conservative)")
    force, moment = tip_loads(params, load)
    if np.any(moment):
        raise InputError("with a tip moment the loads have no potential (a moment fixed in base_link "
                         "is not conservative)")
    theta = np.ascontiguousarray(theta, dtype=float)
    lead = theta.shape[:-1]
    rows = int(np.prod(lead, dtype=np.int64))
    out = np.empty(rows)
    F = None if not np.any(force) else np.ascontiguousarray(np.broadcast_to(force, lead + (3,)).reshape(rows, 3))
    native.potential(params.engine, theta.reshape(rows, params.n_joints),
                     np.ascontiguousarray(np.broadcast_to(np.asarray(load.tensions, dtype=float),
                                                          lead + (params.n_cables,)).reshape(rows, params.n_cables)),
                     np.ascontiguousarray(np.broadcast_to(np.asarray(load.gravity, dtype=float),
                                                          lead + (3,)).reshape(rows, 3)), F, out)
    return out.reshape(lead)


def torque_scale(params: RobotParams, load: Load) -> float:
    """A typical joint torque [N m]: R sum T_j + (g (total mass) + |F_tip|) (robot length) + |M_tip|.

    Residual tolerances are relative to it.
    """
    g = float(np.linalg.norm(np.asarray(load.gravity, dtype=float)))
    mass = float(params.masses.sum()) + params.tip_mass
    length = params.n_links * params.link_length + params.tip_offset
    force, moment = tip_loads(params, load)
    return (params.contact_radius * float(np.sum(load.tensions)) + (g * mass + float(np.linalg.norm(force))) * length
            + float(np.linalg.norm(moment)))


