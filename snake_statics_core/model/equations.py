"""Joint residuals and their Jacobian in few array operations, for the Newton solvers.

Notation (as in :mod:`snake_statics_core.model.loads`; docs/CONVENTIONS.md frames):

===========  =====================================================  ======
symbol       name                                                   unit
===========  =====================================================  ======
s_k, c_k     sin(theta_k/2), cos(theta_k/2)                         -
R_k          orientation of link k (base_link)                      -
u_k          R_k^T (p_{k+1} - p_k), the step to the next link       m
v_k          R_k^T (c_k - p_k), the contact point from link k       m
e_k          R_k^T dc_k/dtheta_k                                    m/rad
w_k          rolling axis R_k a_k                                   -
Q_k          sum_{i>k} m_i (p_i - c_k), distal first moment         kg m
g            gravity in base_link                                   m/s^2
F, M         tip force and moment in base_link (the robot's         N, N m
             constant plus the sample's)
===========  =====================================================  ======

The one implementation of the joint equilibrium (Eq. (16) for every joint,
the contact forces eliminated link by link as in Eq. (17)): the residuals
tau_k = dV/dtheta_k and their analytic Jacobian, on the chain of
:func:`~snake_statics_core.model.kinematics.chain`. Every solver, the
uncertainty, the compliance, the force estimate and the diagnosis call it;
the paper's per-link wrench balance (Eqs. (13)-(14)) is kept apart, in the
tests, as an independent check. Written so that a Newton iteration pays as
few numpy calls as possible: for one sample the cost is numpy's per-call
overhead, not arithmetic. The cable term is s (h T) - c (d T) with the sums
h T, d T fixed for the sample
(Eqs. (1)-(4)). Leading dimensions of the angles are samples (rows).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from .geometry import cross, skew
from .kinematics import ChainFrames, chain, chain_coefficients, chain_frames
from .loads import Load, total_tip_load
from .params import RobotParams

__all__ = ["JointEquations", "JointTerms", "friction_factors", "joint_torques", "joint_torque_jacobian",
           "tip_jacobian"]

FloatArray = npt.NDArray[np.float64]
_IDENTITY = np.eye(3)
_IDENTITY.setflags(write=False)


@functools.lru_cache(maxsize=64)
def _constants(params: RobotParams) -> tuple[object, ...]:
    """Per-robot constants of :class:`JointEquations` beyond the chain's (cached per robot)."""
    nj = params.n_joints
    m = params.link_masses
    # first moment of the distal masses as one product: sum_{i>k} m_i p_i = U @ p[1:]
    U = np.triu(np.ones((nj, nj))) * m[None, 1:]
    distal_mass = U.sum(axis=1) + params.tip_mass
    upper = np.triu(np.ones((nj, nj), dtype=bool))
    lower = np.tril(np.ones((nj, nj)), -1)
    for arr in (U, distal_mass, upper, lower):
        arr.setflags(write=False)
    return chain_coefficients(params), U, distal_mass, upper, lower


def _tip_vector(constant: tuple[float, ...], extra: FloatArray | None, shape: tuple[int, ...]
                ) -> tuple[FloatArray | None, FloatArray | None]:
    """The whole tip force (or moment), broadcast to the samples' shape, and its [.]_x^T; None if zero."""
    total = total_tip_load(constant, extra)
    if not np.any(total):
        return None, None
    total = np.array(np.broadcast_to(total, shape))
    return total, skew(-total)                      # [F]_x^T = [-F]_x


class JointTerms(NamedTuple):
    """The residuals at some angles and what their Jacobian needs (leading dims: samples).

    tau (..., nj) [N m]; s, c (..., nj) half-angle sine and cosine; w (..., nj, 3)
    rolling axes; Q (..., nj, 3) [kg m]; gw (..., nj, 3) [m/s^2] g x w_k;
    e (..., nj, 3) [m/rad] dc_k/dtheta_k; slope (..., nj) [N m] cable term of tau
    before friction; factors (..., nj) friction factors a_k (None without friction);
    with a tip force: tip_arm (..., nj, 3) [m] p_tip - c_k and fw (..., nj, 3) [N] F x w_k;
    rotations (..., n_links, 3, 3), positions (..., n_links, 3) and contacts (..., nj, 3) of the chain.
    """

    tau: FloatArray
    s: FloatArray
    c: FloatArray
    w: FloatArray
    Q: FloatArray
    gw: FloatArray
    e: FloatArray
    slope: FloatArray
    factors: FloatArray | None
    tip_arm: FloatArray | None = None
    fw: FloatArray | None = None
    rotations: FloatArray | None = None
    positions: FloatArray | None = None
    contacts: FloatArray | None = None
    tip: FloatArray | None = None

    def take(self, idx: npt.NDArray[np.intp]) -> "JointTerms":
        """The rows ``idx`` of a batch; the chain's frames are left behind (the batch never needs them)."""
        return JointTerms(*(None if f is None else f[idx] for f in self[:11]))


class JointEquations:
    """The equilibrium equations of one robot under one load or a batch of loads (rows).

    Immutable after construction: :meth:`residual` returns the residuals with
    the intermediate terms, and :meth:`jacobian` forms d tau/d theta from them.

    Parameters
    ----------
    params : RobotParams
    tensions : (..., n_cables) [N]
    gravity : (..., 3) [m/s^2] in base_link
    friction : float [1/rad], mu of the cable-friction extension (0 = none)
    tip_force, tip_moment : (..., 3) [N], [N m] in base_link, on top of the
        robot's constant ``tip_force``/``tip_moment`` (None = nothing more)

    Examples
    --------
    >>> from snake_statics_core.model.loads import make_load
    >>> p = RobotParams(n_links=6, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
    ...                 orientation_angle=0.0)
    >>> load = make_load(p, [0.0, 2.4, 0.0, 5.1], gravity=False)
    >>> t = 2 * np.arctan(0.0035 * (5.1 - 2.4) / (np.sqrt(0.006**2 - 0.0035**2) * 7.5))   # Eqs. (1)-(4)
    >>> bool(np.allclose(JointEquations.from_load(p, load).residual(np.full(5, t)).tau, 0.0, atol=1e-15))
    True
    """

    __slots__ = ("_nj", "_hT", "_dT", "_g", "_gxT", "_mu", "_m_tip", "_const", "_F", "_FxT", "_M", "_MxT",
                 "_hole_heights", "_hole_offsets")

    def __init__(self, params: RobotParams, tensions: FloatArray, gravity: FloatArray,
                 friction: float = 0.0, tip_force: FloatArray | None = None,
                 tip_moment: FloatArray | None = None) -> None:
        T = np.asarray(tensions, dtype=float)
        g = np.asarray(gravity, dtype=float)
        self._nj = params.n_joints
        self._hT = T @ params.hole_heights.T           # sum_j h_jk T_j (..., n_joints)
        self._dT = T @ params.hole_offsets.T
        self._g = g
        self._gxT = skew(-g)                           # [g]_x^T: w @ [g]_x^T = g x w
        self._mu = float(friction)
        self._m_tip = params.tip_mass
        self._hole_heights, self._hole_offsets = params.hole_heights, params.hole_offsets
        self._const = _constants(params)
        self._F, self._FxT = _tip_vector(params.tip_force, tip_force, g.shape)
        self._M, self._MxT = _tip_vector(params.tip_moment, tip_moment, g.shape)

    @classmethod
    def from_load(cls, params: RobotParams, load: Load) -> "JointEquations":
        """The equations of ``params`` under ``load`` (one sample or a batch)."""
        return cls(params, load.tensions, load.gravity, load.friction, load.tip_force, load.tip_moment)

    @property
    def conservative(self) -> bool:
        """No friction and no tip moment: the Jacobian is symmetric (the Hessian of V)."""
        return not self._mu and self._M is None

    def take(self, idx: npt.NDArray[np.intp]) -> "JointEquations":
        """The equations of the rows ``idx`` of a batch."""
        out = object.__new__(JointEquations)
        out._nj, out._mu, out._m_tip, out._const = self._nj, self._mu, self._m_tip, self._const
        out._hole_heights, out._hole_offsets = self._hole_heights, self._hole_offsets
        out._hT, out._dT, out._g, out._gxT = self._hT[idx], self._dT[idx], self._g[idx], self._gxT[idx]
        for name in ("_F", "_FxT", "_M", "_MxT"):
            value = getattr(self, name)
            setattr(out, name, None if value is None else value[idx])
        return out

    def residual(self, theta: FloatArray) -> JointTerms:
        """tau(theta) [N m] and the terms at ``theta`` (..., n_joints) [rad]."""
        coefficients, U, distal_mass, _, _ = self._const
        ch = chain(coefficients, theta)
        pos, contacts, w = ch.positions, ch.contacts, ch.axes
        first = U @ pos[..., 1:, :]                                      # sum_{i>k} m_i p_i
        if self._m_tip:
            first += self._m_tip * ch.tip[..., None, :]
        Q = first - distal_mass[:, None] * contacts
        gw = w @ self._gxT                                               # g x w_k
        s, c = ch.half_sin, ch.half_cos
        slope = s * self._hT - c * self._dT              # sum_j T_j dl_jk/dtheta_k, Eqs. (1)-(4)
        factors = None
        if self._mu:
            factors = friction_factors(self._mu, theta)
            tau = slope * factors
        else:
            tau = slope.copy()
        tau -= np.einsum("...ki,...ki->...k", Q, gw)                    # - w_k . (Q_k x g), Eq. (16)
        arm = fw = None
        if self._F is not None:                                          # - w_k . ((p_tip - c_k) x F)
            arm = ch.tip[..., None, :] - contacts
            fw = w @ self._FxT
            tau -= np.einsum("...ki,...ki->...k", arm, fw)
        if self._M is not None:                                          # - w_k . M
            tau -= (w @ self._M[..., :, None])[..., 0]
        return JointTerms(tau, s, c, w, Q, gw, ch.contact_rates, slope, factors, arm, fw, ch.rotations, pos, contacts,
                          ch.tip)

    def jacobian(self, terms: JointTerms, theta: FloatArray) -> FloatArray:
        """d tau/d theta (..., n_joints, n_joints) [N m/rad] at ``theta``, whose ``terms`` these are.

        For l >= k, H_kl = -(w_k . Q_l)(w_l . g) + (w_k . w_l)(Q_l . g); the
        matrix is symmetric without friction; the diagonal adds the contact
        point's own motion and the cable curvature.
        """
        _, _, distal_mass, upper, lower = self._const
        w, Q, g = terms.w, terms.Q, self._g[..., :, None]
        wg, Qg = (w @ g).swapaxes(-1, -2), (Q @ g).swapaxes(-1, -2)            # (..., 1, nj)
        ww = w @ w.swapaxes(-1, -2)
        M = (w @ Q.swapaxes(-1, -2)) * -wg + ww * Qg
        if terms.tip_arm is not None:            # the tip force: a unit mass at the tip in the field F
            F = self._F[..., :, None]
            wF, aF = (w @ F).swapaxes(-1, -2), (terms.tip_arm @ F).swapaxes(-1, -2)
            M += (w @ terms.tip_arm.swapaxes(-1, -2)) * -wF + ww * aF
        H = np.where(upper, M, M.swapaxes(-1, -2))
        if self._M is not None:                  # d w_k/d theta_l = w_l x w_k (l < k): -w_k . (M x w_l)
            H -= lower * (w @ (w @ self._MxT).swapaxes(-1, -2))
        curvature = 0.5 * (terms.s * self._dT + terms.c * self._hT)   # sum_j T_j d^2 l_jk/dtheta_k^2
        if self._mu:
            curvature = curvature * terms.factors
            dfactors = -self._mu * np.sign(theta)            # d a_k/d theta_l = -mu sign(theta_l) a_k, l < k
            H += lower * ((terms.slope * terms.factors)[..., :, None] * dfactors[..., None, :])
        diagonal = np.einsum("...ii->...i", H)                          # a writeable view
        diagonal += distal_mass * np.einsum("...ki,...ki->...k", terms.e, terms.gw) + curvature
        if terms.fw is not None:
            diagonal += np.einsum("...ki,...ki->...k", terms.e, terms.fw)
        return H

    def tension_jacobian(self, terms: JointTerms) -> FloatArray:
        """d tau / d T (..., n_joints, n_cables) [m]: sum_j T_j dl_jk/dtheta_k per cable, friction factors applied."""
        s, c = terms.s[..., :, None], terms.c[..., :, None]
        D = s * self._hole_heights - c * self._hole_offsets                       # dl_jk/dtheta_k, Eqs. (1)-(4)
        return D if terms.factors is None else D * terms.factors[..., :, None]

    @staticmethod
    def gravity_jacobian(terms: JointTerms) -> FloatArray:
        """d tau / d g (..., n_joints, 3) [kg m]: tau_k holds -g . (w_k x Q_k)."""
        return -cross(terms.w, terms.Q)


def friction_factors(mu: float, theta: FloatArray) -> FloatArray:
    """Fraction of the base tension each joint's cables carry, a_k = exp(-mu sum_{m<k} |theta_m|), (..., n_joints).

    1 at joint 1; all ones without friction (``mu`` = 0) [1/rad].
    """
    theta = np.asarray(theta, dtype=float)
    if not mu:
        return np.ones_like(theta)
    bend = np.abs(theta)
    return np.exp(-mu * (np.cumsum(bend, axis=-1) - bend))


def joint_torques(params: RobotParams, load: Load, theta: FloatArray) -> FloatArray:
    """Joint residuals tau_k = dV/dtheta_k [N m], (..., n_joints); zero at equilibrium (Eq. (16)).

    tau_k = sum_j T_j dl_jk/dtheta_k - w_k . sum_{i>k} (p_i - c_k) x m_i g, less the tip load's moment.

    Examples
    --------
    >>> from snake_statics_core.model.loads import make_load
    >>> p = RobotParams(n_links=6, link_length=0.012, contact_radius=0.006,
    ...                 cable_radius=0.0035, orientation_angle=0.0)
    >>> load = make_load(p, [0.0, 2.4, 0.0, 5.1], gravity=False)
    >>> t = 2 * np.arctan(0.0035 * (5.1 - 2.4) / (np.sqrt(0.006**2 - 0.0035**2) * 7.5))
    >>> bool(np.allclose(joint_torques(p, load, np.full(5, t)), 0.0, atol=1e-15))
    True
    """
    return JointEquations.from_load(params, load).residual(np.asarray(theta, dtype=float)).tau


def joint_torque_jacobian(params: RobotParams, load: Load, theta: FloatArray) -> FloatArray:
    """Analytic d tau_k / d theta_l [N m/rad], (..., n_joints, n_joints) (the Hessian of V without friction)."""
    theta = np.asarray(theta, dtype=float)
    eq = JointEquations.from_load(params, load)
    return eq.jacobian(eq.residual(theta), theta)


def tip_jacobian(params: RobotParams, theta: FloatArray, frames: ChainFrames | None = None) -> FloatArray:
    """d(tip position, tip rotation)/d theta [m/rad, -], (..., 6, n_joints), in base_link.

    Joint k turns everything distal about w_k through c_k: the tip moves by
    w_k x (tip - c_k) and rotates by w_k. ``frames``: the chain at ``theta``, if known.
    """
    frames = chain_frames(params, np.asarray(theta, dtype=float)) if frames is None else frames
    linear = cross(frames.axes, frames.tip[..., None, :] - frames.contacts)          # (..., nj, 3)
    return np.concatenate([np.swapaxes(linear, -1, -2), np.swapaxes(frames.axes, -1, -2)], axis=-2)
