"""Static equilibrium of the chain: loads, joint torques, potential and checks.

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
tau_k        joint residual dV/dtheta_k: minus the moment about     N m
             joint k's contact line of every load on links k+1..n
===========  =====================================================  ======

The tip load is the robot's constant ``tip_force``/``tip_moment``
(:class:`~snake_statics_core.params.RobotParams`) plus the sample's own
(:class:`Load`). A constant force is conservative and keeps d tau/d theta
symmetric; a moment fixed in base_link is not (finite rotations do not
commute), so with a moment, as with cable friction, the loads have no
potential and the Jacobian is not symmetric.

The paper writes the balance of every link (Eqs. (13), (14)) and eliminates
the contact forces link by link from the tip (Eq. (17)); what remains for
joint k is the moment balance about its rolling axis (Eq. (16)). The contact
line carries no moment about that axis (M_ty = 0) and rolling does no work, so
the same balance is dV/dtheta_k = 0, which is what :func:`joint_torques`
evaluates. :func:`link_wrench_residuals` checks Eqs. (13)-(14) link by link
from 3-D vectors alone, independently of both forms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .errors import InputError
from .geometry import gap_length_curvatures, gap_length_slopes, gap_lengths, normalize_quaternion
from .kinematics import ChainFrames, chain_frames
from .params import RobotParams

__all__ = [
    "Load",
    "make_load",
    "gravity_in_base",
    "base_gravity",
    "true_tensions",
    "batch_inputs",
    "gravity_in_link_frames",
    "potential_energy",
    "joint_torques",
    "joint_torque_jacobian",
    "link_wrench_residuals",
    "distal_mass_moments",
    "distal_arms",
    "tension_factors",
    "torque_scale",
    "tip_loads",
    "is_conservative",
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
    force = np.asarray(params.tip_force, dtype=float)
    moment = np.asarray(params.tip_moment, dtype=float)
    if load.tip_force is not None:
        force = force + np.asarray(load.tip_force, dtype=float)
    if load.tip_moment is not None:
        moment = moment + np.asarray(load.tip_moment, dtype=float)
    return force, moment


def is_conservative(params: RobotParams, load: Load) -> bool:
    """Whether the loads have a potential (no friction, no tip moment): then d tau/d theta is symmetric."""
    return not load.friction and not np.any(tip_loads(params, load)[1])


def _vector_input(value: npt.ArrayLike | None, name: str) -> FloatArray | None:
    if value is None:
        return None
    v = np.asarray(value, dtype=float)
    if v.shape != (3,):
        raise InputError(f"{name} must have 3 values (x, y, z in base_link), got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"{name} must be finite, got {v.tolist()}")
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
    q = np.array([0.0, 0.0, 0.0, 1.0]) if orientation is None else \
        normalize_quaternion(orientation, name="orientation")
    g = base_gravity(params, q) if gravity else np.zeros(3)
    t = true_tensions(params, t)
    t.setflags(write=False)
    g.setflags(write=False)
    return Load(tensions=t, gravity=g, friction=params.mu, tip_force=_vector_input(tip_force, "tip_force"),
                tip_moment=_vector_input(tip_moment, "tip_moment"))


def _point_masses(params: RobotParams) -> tuple[FloatArray, float]:
    return params.link_masses, params.tip_mass


def gravity_in_link_frames(params: RobotParams, load: Load, theta: FloatArray) -> FloatArray:
    """Gravity force of every link in its own frame, G_i(i) [N], (..., n_links, 3).

    Algorithm 1 / Eq. (15): the base-frame gravity carried through the chain.
    """
    frames = chain_frames(params, theta)
    m = params.link_masses
    g = np.asarray(load.gravity, dtype=float)[..., None, :]        # (..., 1, 3)
    return m[:, None] * np.einsum("...nji,...nj->...ni", frames.rotations, g)   # Eq. (15)


def potential_energy(params: RobotParams, load: Load, theta: FloatArray,
                     frames: ChainFrames | None = None) -> FloatArray:
    """V(theta) [J] (...,): cable work plus gravity potential; its stationary points are equilibria."""
    if load.friction:
        raise InputError("with cable friction the loads have no potential (friction is not conservative)")
    force, moment = tip_loads(params, load)
    if np.any(moment):
        raise InputError("with a tip moment the loads have no potential (a moment fixed in base_link "
                         "is not conservative)")
    theta = np.asarray(theta, dtype=float)
    ell = gap_lengths(theta, params.hole_offsets, params.hole_heights, params.contact_radius)
    cable = _cable_term(ell, load.tensions).sum(-1)
    frames = chain_frames(params, theta) if frames is None else frames
    m, m_tip = _point_masses(params)
    g = np.asarray(load.gravity, dtype=float)
    grav = -(m * _dot(frames.positions, g[..., None, :])).sum(-1) - m_tip * _dot(frames.tip, g)
    return cable + grav - _dot(frames.tip, force)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """a x b over the last axis (cheaper than np.cross for small arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], -1)


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def distal_mass_moments(params: RobotParams, frames: ChainFrames) -> tuple[FloatArray, FloatArray]:
    """Mass and first moment of mass distal of every joint.

    Returns ``mass`` (n_joints,) [kg] and ``first`` (..., n_joints, 3) [kg m]:
    sum over links k+1..n and the tip mass of m_i p_i.
    """
    m, m_tip = _point_masses(params)
    weighted = m[1:, None] * frames.positions[..., 1:, :]            # links 2..n
    first = np.cumsum(weighted[..., ::-1, :], axis=-2)[..., ::-1, :]
    if m_tip:
        first = first + m_tip * frames.tip[..., None, :]
    mass = np.cumsum(m[:0:-1])[::-1] + m_tip
    return mass, first


def _cable_term(slopes: FloatArray, tensions: FloatArray) -> FloatArray:
    return (slopes * np.asarray(tensions, dtype=float)[..., None, :]).sum(-1)


def torque_scale(params: RobotParams, load: Load) -> float:
    """A typical joint torque [N m]: R sum T_j + (g (total mass) + |F_tip|) (robot length) + |M_tip|.

    Residual tolerances are relative to it.
    """
    g = float(np.linalg.norm(np.asarray(load.gravity, dtype=float)))
    mass = float(params.link_masses.sum()) + params.tip_mass
    length = params.n_links * params.link_length + params.tip_offset
    force, moment = tip_loads(params, load)
    return (params.contact_radius * float(np.sum(load.tensions)) + (g * mass + float(np.linalg.norm(force))) * length
            + float(np.linalg.norm(moment)))


def tension_factors(load: Load, theta: FloatArray) -> FloatArray:
    """Fraction of the base tension each joint's cables carry, (..., n_joints).

    a_k = exp(-mu sum_{m<k} |theta_m|): 1 at joint 1; all ones without friction.
    """
    theta = np.asarray(theta, dtype=float)
    if not load.friction:
        return np.ones_like(theta)
    wrap = np.cumsum(np.abs(theta), axis=-1) - np.abs(theta)
    return np.exp(-load.friction * wrap)


def distal_arms(params: RobotParams, frames: ChainFrames) -> tuple[FloatArray, FloatArray]:
    """Distal mass of every joint (n_joints,) [kg] and its first moment about the
    contact point, Q_k = sum_{i>k} m_i (p_i - c_k), (..., n_joints, 3) [kg m]."""
    mass, first = distal_mass_moments(params, frames)
    return mass, first - mass[:, None] * frames.contacts


def joint_torques(params: RobotParams, load: Load, theta: FloatArray,
                  frames: ChainFrames | None = None,
                  arms: tuple[FloatArray, FloatArray] | None = None) -> FloatArray:
    """Joint residuals tau_k = dV/dtheta_k [N m], (..., n_joints); zero at equilibrium.

    tau_k = sum_j T_j dl_jk/dtheta_k - w_k . sum_{i>k} (p_i - c_k) x m_i g   (Eq. (16))

    Examples
    --------
    >>> p = RobotParams(n_links=6, link_length=0.012, contact_radius=0.006,
    ...                 cable_radius=0.0035, orientation_angle=0.0)
    >>> load = make_load(p, [0.0, 2.4, 0.0, 5.1], gravity=False)
    >>> t = 2 * np.arctan(0.0035 * (5.1 - 2.4) / (np.sqrt(0.006**2 - 0.0035**2) * 7.5))
    >>> bool(np.allclose(joint_torques(p, load, np.full(5, t)), 0.0, atol=1e-15))
    True
    """
    theta = np.asarray(theta, dtype=float)
    frames = chain_frames(params, theta) if frames is None else frames
    cable = _cable_term(gap_length_slopes(theta, params.hole_offsets, params.hole_heights), load.tensions)
    if load.friction:
        cable = cable * tension_factors(load, theta)
    _, arm = distal_arms(params, frames) if arms is None else arms   # sum m_i (p_i - c_k)
    g = np.asarray(load.gravity, dtype=float)[..., None, :]
    tau = cable - _dot(frames.axes, _cross(arm, g))
    force, moment = tip_loads(params, load)
    if np.any(force):                                # - w_k . ((p_tip - c_k) x F_tip)
        tau = tau - _dot(frames.axes, _cross(frames.tip[..., None, :] - frames.contacts, force[..., None, :]))
    if np.any(moment):                               # - w_k . M_tip
        tau = tau - _dot(frames.axes, moment[..., None, :])
    return tau


def joint_torque_jacobian(params: RobotParams, load: Load, theta: FloatArray,
                          frames: ChainFrames | None = None,
                          arms: tuple[FloatArray, FloatArray] | None = None) -> FloatArray:
    """Analytic d tau_k / d theta_l [N m/rad], (..., n_joints, n_joints) (the Hessian of V without friction).

    For l > k the distal links of joint l turn about w_l through c_l:
    d tau_k/d theta_l = -w_k . [(w_l . g) Q_l - w_l (Q_l . g)], Q_l = sum_{i>l} m_i (p_i - c_l);
    on the diagonal the contact point's own motion dc_k/dtheta_k adds in.
    """
    theta = np.asarray(theta, dtype=float)
    frames = chain_frames(params, theta) if frames is None else frames
    R = params.contact_radius
    cable = _cable_term(gap_length_curvatures(theta, params.hole_offsets, params.hole_heights), load.tensions)
    if load.friction:
        factors = tension_factors(load, theta)
        cable = cable * factors
    mass, Q = distal_arms(params, frames) if arms is None else arms
    g = np.asarray(load.gravity, dtype=float)[..., None, :]
    w = frames.axes                                                 # (..., nj, 3)
    # dc_k/dtheta_k = (R/2) (cos(theta/2) R_k b_k - sin(theta/2) R_k z), R_k b_k = w_k x R_k z.
    half = theta[..., None] / 2.0
    z_w = frames.rotations[..., :-1, :, 2]
    dc = 0.5 * R * (np.cos(half) * _cross(w, z_w) - np.sin(half) * z_w)
    H = _field_jacobian(w, Q, mass, dc, g)
    force, moment = tip_loads(params, load)
    if np.any(force):        # the tip force acts like a unit mass at the tip in the field F_tip
        H = H + _field_jacobian(w, frames.tip[..., None, :] - frames.contacts, 1.0, dc,
                                np.asarray(force, dtype=float)[..., None, :])
    idx = np.arange(params.n_joints)
    H[..., idx, idx] += cable
    if np.any(moment):       # d w_k/d theta_l = w_l x w_k for l < k: -(w_l x w_k) . M, not symmetric
        mw = _cross(np.broadcast_to(np.asarray(moment, dtype=float)[..., None, :], w.shape), w)   # M x w_l
        H = H - np.tril(w @ np.swapaxes(mw, -1, -2), -1)
    if load.friction:     # d a_k / d theta_l = -mu sign(theta_l) a_k for l < k: not symmetric
        slope_term = _cable_term(gap_length_slopes(theta, params.hole_offsets, params.hole_heights), load.tensions)
        lower = np.tril(np.ones((params.n_joints, params.n_joints)), -1)
        H = H + lower * ((slope_term * factors)[..., :, None] * (-load.friction * np.sign(theta))[..., None, :])
    return H


def _field_jacobian(w: FloatArray, Q: FloatArray, mass: FloatArray | float, dc: FloatArray,
                    field: FloatArray) -> FloatArray:
    """d/dtheta of -w_k . (Q_k x f) for a uniform field f (gravity, or a tip force on a unit mass).

    For l > k the distal links of joint l turn about w_l through c_l:
    H_kl = -w_k . [(w_l . f) Q_l - w_l (Q_l . f)]; symmetric; the diagonal adds
    the contact point's own motion, mass_k w_k . (dc_k/dtheta_k x f).
    """
    E = _dot(w, field)[..., None] * Q - _dot(Q, field)[..., None] * w     # (..., nj, 3)
    upper = np.triu(-(w @ np.swapaxes(E, -1, -2)), 1)                   # H_kl = -w_k . E_l, l > k
    H = upper + np.swapaxes(upper, -1, -2)
    idx = np.arange(w.shape[-2])
    H[..., idx, idx] = -_dot(w, E) + mass * _dot(w, _cross(dc, field))
    return H


def link_wrench_residuals(params: RobotParams, load: Load, theta: FloatArray
                          ) -> tuple[FloatArray, FloatArray]:
    """Force and moment balance of links 2..n, Eqs. (13)-(14), from 3-D vectors.

    Cable forces act at the holes along the straight segment to the adjacent
    link's hole (computed from the hole positions, not from Eqs. (1)/(3));
    each contact transmits the wrench that balances everything distal of it,
    except the moment about its rolling axis, which a line contact cannot
    carry. At an equilibrium every residual is zero.

    Returns
    -------
    forces : (n_links - 1, 3) [N]  residual force on links 2..n (base frame).
    moments : (n_links - 1, 3) [N m] residual moment about each link centre.
    """
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (params.n_joints,):
        raise InputError(f"theta must have shape ({params.n_joints},), got {theta.shape}")
    fr = chain_frames(params, theta)
    n, L, R = params.n_links, params.link_length, params.contact_radius
    psi = np.asarray(params.cable_angles)
    xy = params.cable_radius * np.stack([np.cos(psi), np.sin(psi)], 1)
    h = params.hole_heights
    T = np.asarray(load.tensions, dtype=float)
    m, m_tip = _point_masses(params)
    g = np.asarray(load.gravity, dtype=float)

    def hole(link: int, joint: int, top: bool) -> np.ndarray:   # (n_cables, 3), base frame
        z = (L / 2.0 - R + h[joint]) * (1.0 if top else -1.0)    # Eqs. (2), (4)
        local = np.column_stack([xy, z])
        return fr.positions[link] + local @ fr.rotations[link].T

    # cable force on link k+1 at its bottom hole, per joint k: toward link k's top hole
    cable_on_distal = []
    factors = tension_factors(load, theta)
    for k in range(n - 1):
        top_k, bot_k1 = hole(k, k, True), hole(k + 1, k, False)
        Tk = T * factors[k]
        u = top_k - bot_k1
        length = np.linalg.norm(u, axis=1, keepdims=True)
        # a closed gap (hole on the contact line) has no chord: use the limit, the
        # normal of the two cylinders' symmetry plane
        half = theta[k] / 2.0
        normal = -fr.rotations[k] @ (np.sin(half) * params.bend_directions[k] + np.array([0.0, 0.0, np.cos(half)]))
        u = np.where(length > 1e-12 * R, u / np.maximum(length, 1e-300), normal)
        cable_on_distal.append((bot_k1, Tk[:, None] * u, top_k))
    # external loads (point, force) on each link, contacts excluded
    loads: list[list[tuple[np.ndarray, np.ndarray]]] = [[] for _ in range(n)]
    for k, (pt_b, f, pt_t) in enumerate(cable_on_distal):
        loads[k + 1].extend(zip(pt_b, f))
        loads[k].extend(zip(pt_t, -f))
    for i in range(1, n):
        loads[i].append((fr.positions[i], m[i] * g))
    force, moment = tip_loads(params, load)
    loads[n - 1].append((fr.tip, m_tip * g + force))
    # contact wrench on link k+1 from link k (about c_k), from the distal balance
    contact_f, contact_m = [], []
    for k in range(n - 1):
        c = fr.contacts[k]
        f = -sum(fv for i in range(k + 1, n) for _, fv in loads[i])
        mom = -sum(np.cross(pt - c, fv) for i in range(k + 1, n) for pt, fv in loads[i]) - moment
        w = fr.axes[k]
        contact_f.append(f)
        contact_m.append(mom - w * (w @ mom))                       # M_ty = 0: nothing about w
    forces, moments = np.zeros((n - 1, 3)), np.zeros((n - 1, 3))
    for i in range(1, n):
        c_i = fr.positions[i]
        fsum = sum(fv for _, fv in loads[i]) + contact_f[i - 1]
        msum = sum(np.cross(pt - c_i, fv) for pt, fv in loads[i]) + (moment if i == n - 1 else 0.0)
        msum = msum + contact_m[i - 1] + np.cross(fr.contacts[i - 1] - c_i, contact_f[i - 1])
        if i < n - 1:                                              # reaction from link i+1
            fsum = fsum - contact_f[i]
            msum = msum - contact_m[i] - np.cross(fr.contacts[i] - c_i, contact_f[i])
        forces[i - 1], moments[i - 1] = fsum, msum
    return forces, moments
