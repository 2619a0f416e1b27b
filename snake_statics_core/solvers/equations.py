"""Joint residuals and their Jacobian in few array operations, for the Newton solvers.

Notation (as in :mod:`snake_statics_core.statics`; docs/CONVENTIONS.md frames):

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

The same model as :func:`~snake_statics_core.statics.joint_torques` and
:func:`~snake_statics_core.statics.joint_torque_jacobian` (which stay the
reference; the tests hold both forms together), written so that a
Newton iteration pays as few numpy calls as possible: for one sample their
cost is numpy's per-call overhead, not arithmetic. The
joint rotations and, in the frame of link k, u_k, v_k, e_k and a_k are
linear in the products of (1, s, c) (Rodrigues' formula with
sin(theta) = 2 s c, 1 - cos(theta) = 2 s^2; Eq. (19) with the contact point
c_k = p_k + (L/2 - R) z + R n_k), so one small matrix product gives them
all; the link orientations follow by a prefix scan (Eq. (20)) and one more
product carries the local vectors into base_link. The cable term is
s (h T) - c (d T) with the sums h T, d T fixed for the sample
(Eqs. (1)-(4)). Leading dimensions of the angles are samples (rows).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from ..kinematics import ChainFrames, _axis_matrices
from ..params import RobotParams

__all__ = ["JointEquations", "JointTerms"]

FloatArray = npt.NDArray[np.float64]
_IDENTITY = np.eye(3)
_IDENTITY.setflags(write=False)


@functools.lru_cache(maxsize=64)
def _constants(params: RobotParams) -> tuple[FloatArray, ...]:
    """Per-robot constant arrays of :class:`JointEquations` (cached per robot)."""
    nj, L, R = params.n_joints, params.link_length, params.contact_radius
    a, b = params.joint_axes, params.bend_directions
    outer, K = _axis_matrices(params)                # a a^T and K = [a]_x, K^2 = a a^T - I
    z = np.array([0.0, 0.0, 1.0])
    # Every theta-dependent matrix below is linear in the products of (1, s, c),
    # the slots of the outer product v v^T, v = (1, s, c):
    #   slot 0: 1, 1: s, 2: c, 4: s^2, 5: s c, 8: c^2.
    # Rot(a, theta) = I + sin(theta) K + (1 - cos(theta)) K^2 (Rodrigues), K = [a]_x,
    # with sin(theta) = 2 s c and 1 - cos(theta) = 2 s^2.
    rot = np.zeros((nj, 9, 3, 3))
    rot[:, 0] = np.eye(3)
    rot[:, 5] = 2.0 * K
    rot[:, 4] = 2.0 * (outer - np.eye(3))
    # Local vectors, columns u, v, e, a:
    #   u = rho n, rho = (L - 2R) c + 2R, n = s b + c z                          Eq. (19)
    #   v = (L/2 - R) z + R n                                                    Eq. (19)
    #   e = dv/dtheta = (R/2) (c b - s z)
    vec = np.zeros((nj, 9, 3, 4))
    vec[:, 1, :, 0] = 2.0 * R * b                  # u: 2R s b
    vec[:, 5, :, 0] = (L - 2.0 * R) * b            #    (L - 2R) s c b
    vec[:, 2, :, 0] = 2.0 * R * z                  #    2R c z
    vec[:, 8, :, 0] = (L - 2.0 * R) * z            #    (L - 2R) c^2 z
    vec[:, 0, :, 1] = (L / 2.0 - R) * z            # v
    vec[:, 1, :, 1] = R * b
    vec[:, 2, :, 1] = R * z
    vec[:, 2, :, 2] = 0.5 * R * b                  # e
    vec[:, 1, :, 2] = -0.5 * R * z
    vec[:, 0, :, 3] = a                            # a
    coef = np.concatenate([rot.reshape(nj, 9, 9), vec.reshape(nj, 9, 12)], axis=2)     # (nj, 9, 21)
    m = params.link_masses
    # first moment of the distal masses as one product: sum_{i>k} m_i p_i = U @ p[1:]
    U = np.triu(np.ones((nj, nj))) * m[None, 1:]
    distal_mass = U.sum(axis=1) + params.tip_mass
    upper = np.triu(np.ones((nj, nj), dtype=bool))
    lower = np.tril(np.ones((nj, nj)), -1)
    p0 = np.array([0.0, 0.0, params.base_offset + L / 2.0])                      # Eq. (18)
    for arr in (coef, U, distal_mass, upper, lower, p0):
        arr.setflags(write=False)
    return coef, U, distal_mass, upper, lower, p0


def _cross_transposed(v: FloatArray) -> FloatArray:
    """[v]_x^T (..., 3, 3), so that w @ [v]_x^T = v x w for rows w."""
    out = np.zeros(v.shape + (3,))
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = -v[..., 2], v[..., 1], -v[..., 0]
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = v[..., 2], -v[..., 1], v[..., 0]
    return out


def _tip_vector(constant: tuple[float, ...], extra: FloatArray | None, shape: tuple[int, ...]
                ) -> tuple[FloatArray | None, FloatArray | None]:
    """The whole tip force (or moment), broadcast to the samples' shape, and its [.]_x^T; None if zero."""
    total = np.asarray(constant, dtype=float)
    if extra is not None:
        total = total + np.asarray(extra, dtype=float)
    if not np.any(total):
        return None, None
    total = np.array(np.broadcast_to(total, shape))
    return total, _cross_transposed(total)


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
    >>> from snake_statics_core.statics import joint_torques, make_load
    >>> p = RobotParams(n_links=4, link_length=0.012, contact_radius=0.02, cable_radius=0.0075,
    ...                 orientation_angle=np.pi / 2, link_mass=0.0038)
    >>> load = make_load(p, [1.0, 2.0, 0.5, 3.0], [0.3, 0.1, 0.0, 0.95])
    >>> th = np.array([0.2, -0.1, 0.3])
    >>> eq = JointEquations(p, load.tensions, load.gravity)
    >>> bool(np.allclose(eq.residual(th).tau, joint_torques(p, load, th), rtol=0, atol=1e-15))
    True
    """

    __slots__ = ("_nj", "_hT", "_dT", "_g", "_gxT", "_mu", "_m_tip", "_tip_arm", "_const", "_F", "_FxT", "_M",
                 "_MxT")

    def __init__(self, params: RobotParams, tensions: FloatArray, gravity: FloatArray,
                 friction: float = 0.0, tip_force: FloatArray | None = None,
                 tip_moment: FloatArray | None = None) -> None:
        T = np.asarray(tensions, dtype=float)
        g = np.asarray(gravity, dtype=float)
        self._nj = params.n_joints
        self._hT = T @ params.hole_heights.T           # sum_j h_jk T_j (..., n_joints)
        self._dT = T @ params.hole_offsets.T
        self._g = g
        self._gxT = _cross_transposed(g)
        self._mu = float(friction)
        self._m_tip = params.tip_mass
        self._tip_arm = params.link_length / 2.0 + params.tip_offset
        self._const = _constants(params)
        self._F, self._FxT = _tip_vector(params.tip_force, tip_force, g.shape)
        self._M, self._MxT = _tip_vector(params.tip_moment, tip_moment, g.shape)

    @property
    def conservative(self) -> bool:
        """No friction and no tip moment: the Jacobian is symmetric (the Hessian of V)."""
        return not self._mu and self._M is None

    def take(self, idx: npt.NDArray[np.intp]) -> "JointEquations":
        """The equations of the rows ``idx`` of a batch."""
        out = object.__new__(JointEquations)
        out._nj, out._mu, out._m_tip, out._tip_arm, out._const = (self._nj, self._mu, self._m_tip,
                                                                  self._tip_arm, self._const)
        out._hT, out._dT, out._g, out._gxT = self._hT[idx], self._dT[idx], self._g[idx], self._gxT[idx]
        for name in ("_F", "_FxT", "_M", "_MxT"):
            value = getattr(self, name)
            setattr(out, name, None if value is None else value[idx])
        return out

    def residual(self, theta: FloatArray) -> JointTerms:
        """tau(theta) [N m] and the terms at ``theta`` (..., n_joints) [rad]."""
        coef, U, distal_mass, _, _, p0 = self._const
        nj, lead = self._nj, theta.shape[:-1]
        half = 0.5 * theta
        v = np.empty(lead + (nj, 3))                                     # (1, s, c) per joint
        v[..., 0] = 1.0
        v[..., 1] = np.sin(half)
        v[..., 2] = np.cos(half)
        mono = (v[..., :, None] * v[..., None, :]).reshape(lead + (nj, 9))
        if lead:                                # joint by joint: (samples x 9) @ (9 x 21), one BLAS call each
            rows = np.swapaxes(mono.reshape(-1, nj, 9), 0, 1)
            out = np.swapaxes(rows @ coef, 0, 1).reshape(lead + (nj, 21))
        else:
            out = (mono[:, None, :] @ coef).reshape(nj, 21)
        rot = np.empty(lead + (nj + 1, 3, 3))
        rot[..., 0, :, :] = _IDENTITY                                    # Eq. (18)
        if lead:                                # R_{k+1} = R_k Rot(a_k, theta_k), Eq. (20)
            local = out[..., :9].reshape(lead + (nj, 3, 3))              # Rot(a_k, theta_k)
            for k in range(1, nj + 1):          # (distinct in- and output: no temporary copy)
                np.matmul(rot[..., k - 1, :, :], local[..., k - 1, :, :], out=rot[..., k, :, :])
        else:                                   # one sample: a prefix scan, fewer calls
            rot[1:] = out[:, :9].reshape(nj, 3, 3)
            d = 1
            while d <= nj:
                rot[d:] = rot[:-d] @ rot[d:]
                d *= 2
        vec = rot[..., :-1, :, :] @ out[..., 9:].reshape(lead + (nj, 3, 4))   # u, v, e, w in base_link
        pos = np.empty(lead + (nj + 1, 3))
        pos[..., 0, :] = p0                                              # Eq. (18)
        pos[..., 1:, :] = vec[..., 0]
        np.cumsum(pos, axis=-2, out=pos)                                 # p_1 .. p_n
        contacts = pos[..., :-1, :] + vec[..., 1]                        # c_k = p_k + R_k v_k
        first = U @ pos[..., 1:, :]                                      # sum_{i>k} m_i p_i
        tip = None
        if self._m_tip or self._F is not None:
            tip = pos[..., -1:, :] + self._tip_arm * rot[..., -1:, :, 2]   # (..., 1, 3)
        if self._m_tip:
            first += self._m_tip * tip
        w = vec[..., 3]
        Q = first - distal_mass[:, None] * contacts
        gw = w @ self._gxT                                               # g x w_k
        s, c = v[..., 1], v[..., 2]
        slope = s * self._hT - c * self._dT              # sum_j T_j dl_jk/dtheta_k, Eqs. (1)-(4)
        factors = None
        if self._mu:
            wrap = np.cumsum(np.abs(theta), axis=-1) - np.abs(theta)
            factors = np.exp(-self._mu * wrap)
            tau = slope * factors
        else:
            tau = slope.copy()
        tau -= np.einsum("...ki,...ki->...k", Q, gw)                    # - w_k . (Q_k x g), Eq. (16)
        arm = fw = None
        if self._F is not None:                                          # - w_k . ((p_tip - c_k) x F)
            arm = tip - contacts
            fw = w @ self._FxT
            tau -= np.einsum("...ki,...ki->...k", arm, fw)
        if self._M is not None:                                          # - w_k . M
            tau -= (w @ self._M[..., :, None])[..., 0]
        return JointTerms(tau, s, c, w, Q, gw, vec[..., 2], slope, factors, arm, fw, rot, pos, contacts)

    def frames(self, terms: JointTerms) -> ChainFrames:
        """The chain's frames at the angles of ``terms`` (Eqs. (18)-(20)), as computed for the residual."""
        rot, pos = terms.rotations, terms.positions
        tip = pos[..., -1, :] + self._tip_arm * rot[..., -1, :, 2]
        return ChainFrames(pos, rot, terms.contacts, terms.w, tip)

    def jacobian(self, terms: JointTerms, theta: FloatArray) -> FloatArray:
        """d tau/d theta (..., n_joints, n_joints) [N m/rad] at ``theta``, whose ``terms`` these are.

        For l >= k, H_kl = -(w_k . Q_l)(w_l . g) + (w_k . w_l)(Q_l . g); the
        matrix is symmetric without friction; the diagonal adds the contact
        point's own motion and the cable curvature.
        """
        _, _, distal_mass, upper, lower, _ = self._const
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
