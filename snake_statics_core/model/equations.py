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
tests, as an independent check. The residual, its chain and the Jacobian are
computed in compiled loops over the joints (``kernel.c``, built with the
package): for one sample numpy's per-call overhead, not the arithmetic, set
the cost of the array form it replaced, which the tests' independent checks
held it to (rounding: 2e-16 relative). The cable term is s (h T) - c (d T)
with the sums h T, d T fixed for the sample (Eqs. (1)-(4)). Leading
dimensions of the angles are samples (rows).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from . import kernel
from .geometry import cross
from .kinematics import ChainFrames, chain_coefficients, chain_frames
from .loads import Load, total_tip_load
from .params import RobotParams

__all__ = ["JointEquations", "JointTerms", "SampleSolution", "friction_factors", "joint_torques",
           "joint_torque_jacobian", "newton_sample", "SampleNewton", "tip_jacobian"]

FloatArray = npt.NDArray[np.float64]


#: _constants by the robot object's identity (with the robot, so that the id stays its own): a robot's
#: dataclass hash, which the lru_cache below computes on every call, cost more than the rest of the lookup
_CONSTANTS_BY_ID: dict[int, tuple[RobotParams, tuple[object, ...]]] = {}


def _constants(params: RobotParams) -> tuple[object, ...]:
    """Per-robot constants of :class:`JointEquations` beyond the chain's (cached per robot)."""
    hit = _CONSTANTS_BY_ID.get(id(params))
    if hit is not None and hit[0] is params:
        return hit[1]
    out = _constants_of(params)
    if len(_CONSTANTS_BY_ID) >= 64:
        _CONSTANTS_BY_ID.clear()
    _CONSTANTS_BY_ID[id(params)] = (params, out)
    return out


@functools.lru_cache(maxsize=64)
def _constants_of(params: RobotParams) -> tuple[object, ...]:
    """:func:`_constants`, by the robot's value."""
    nj = params.n_joints
    masses = np.ascontiguousarray(params.link_masses, dtype=float)
    distal_mass = np.cumsum(masses[:0:-1])[::-1] + params.tip_mass               # sum_{i>k} m_i (+ the tip's)
    coefficients = chain_coefficients(params)
    chain_scalars = coefficients.scalars
    scalars = np.array([chain_scalars[0], chain_scalars[1], chain_scalars[2], params.tip_mass, params.mu])
    distal_mass = np.ascontiguousarray(distal_mass)
    # one sample's compiled solve takes the robot as one array (kernel.c, newton_sample, lists the order)
    robot = np.concatenate([coefficients.axes.ravel(), coefficients.bends.ravel(), scalars[:4], coefficients.base,
                            masses, distal_mass, np.ascontiguousarray(params.hole_heights, dtype=float).ravel(),
                            np.ascontiguousarray(params.hole_offsets, dtype=float).ravel()])
    for arr in (masses, distal_mass, scalars, robot):
        arr.setflags(write=False)
    # scalars: the kernel's, with the robot's own mu
    return coefficients, masses, distal_mass, nj, scalars, robot


def _tip_total(constant: tuple[float, ...], extra: FloatArray | None, shape: tuple[int, ...]) -> FloatArray | None:
    """The whole tip force (or moment), broadcast to the samples' shape (contiguous); None if zero."""
    if extra is None and not any(constant):                  # the usual case, without numpy
        return None
    total = total_tip_load(constant, extra)
    if not np.any(total):
        return None
    return np.ascontiguousarray(np.broadcast_to(total, shape), dtype=float)


def _rows(value: FloatArray | None, lead: tuple[int, ...], tail: tuple[int, ...]) -> FloatArray | None:
    """A per-sample input (..., *tail) as C-contiguous rows for angles of leading shape ``lead``."""
    if value is None:
        return None
    if value.shape[:-len(tail)] != lead:
        value = np.broadcast_to(value, lead + tail)
    return np.ascontiguousarray(value, dtype=float)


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


def _empty_terms(lead: tuple[int, ...], nj: int, friction: bool, force: bool) -> JointTerms:
    """Uninitialised arrays of every term for angles of leading shape ``lead``, in the order the compiled
    kernel fills them (JointTerms' fields): factors only with friction, the tip arm and F x w only with a
    tip force."""
    joint, vec = lead + (nj,), lead + (nj, 3)
    return JointTerms(np.empty(joint), np.empty(joint), np.empty(joint), np.empty(vec), np.empty(vec), np.empty(vec),
                      np.empty(vec), np.empty(joint), np.empty(joint) if friction else None,
                      np.empty(vec) if force else None, np.empty(vec) if force else None,
                      np.empty(lead + (nj + 1, 3, 3)), np.empty(lead + (nj + 1, 3)), np.empty(vec),
                      np.empty(lead + (3,)))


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

    __slots__ = ("_nj", "_hT", "_dT", "_g", "_mu", "_m_tip", "_const", "_F", "_M", "_hole_heights",
                 "_hole_offsets", "_scalars")

    def __init__(self, params: RobotParams, tensions: FloatArray, gravity: FloatArray,
                 friction: float = 0.0, tip_force: FloatArray | None = None,
                 tip_moment: FloatArray | None = None) -> None:
        T = np.asarray(tensions, dtype=float)
        g = np.ascontiguousarray(gravity, dtype=float)
        self._nj = params.n_joints
        self._hT = T @ params.hole_heights.T                         # sum_j h_jk T_j (..., n_joints)
        self._dT = T @ params.hole_offsets.T                         # (contiguous: a matmul's output)
        self._g = g
        self._mu = float(friction)
        self._m_tip = params.tip_mass
        self._hole_heights, self._hole_offsets = params.hole_heights, params.hole_offsets
        self._const = _constants(params)
        scalars = self._const[4]
        self._scalars = scalars if self._mu == scalars[4] else np.array([*scalars[:4], self._mu])
        self._F = _tip_total(params.tip_force, tip_force, g.shape)
        self._M = _tip_total(params.tip_moment, tip_moment, g.shape)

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
        out._nj, out._mu, out._m_tip, out._const, out._scalars = (self._nj, self._mu, self._m_tip, self._const,
                                                                  self._scalars)
        out._hole_heights, out._hole_offsets = self._hole_heights, self._hole_offsets
        out._hT, out._dT, out._g = self._hT[idx], self._dT[idx], self._g[idx]
        out._F = None if self._F is None else self._F[idx]
        out._M = None if self._M is None else self._M[idx]
        return out

    def residual(self, theta: FloatArray) -> JointTerms:
        """tau(theta) [N m] and the terms at ``theta`` (..., n_joints) [rad].

        tau_k = sum_j T_j dl_jk/dtheta_k a_k - w_k . (Q_k x g) - w_k . ((p_tip - c_k) x F) - w_k . M
        (Eq. (16); a_k the friction factors), with Q_k = sum_{i>k} m_i (p_i - c_k).
        """
        coefficients, masses, _, nj = self._const[:4]
        theta = np.ascontiguousarray(theta, dtype=float)
        lead = theta.shape[:-1]
        rows = theta.size // nj if nj else 0
        hT, dT = _rows(self._hT, lead, (nj,)), _rows(self._dT, lead, (nj,))
        g, F, M = _rows(self._g, lead, (3,)), _rows(self._F, lead, (3,)), _rows(self._M, lead, (3,))
        terms = _empty_terms(lead, nj, bool(self._mu), F is not None)
        kernel.residual(rows, nj, theta, coefficients.axes, coefficients.bends, self._scalars, coefficients.base,
                        masses, hT, dT, g, F, M, *terms, np.empty(lead + (nj, 3)))   # (last: the kernel's scratch)
        return terms

    def newton_batch(self, theta0: FloatArray, *, xtol: float, final_step: float, max_iterations: int,
                     max_backtracks: int, limit: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """:func:`newton_sample`'s iteration on every row of a batch (these equations' rows), in turn, compiled.

        Returns info (n, 5): per row (status, iterations, positive definite, last step, max |tau|) as
        :func:`newton_sample` gives them (status 4: the start is not inside +-``limit``), the angles (n, n_joints)
        at the end, the tip points (n, 3) there and H (n, n_joints, n_joints).
        """
        coefficients, masses, distal_mass, nj = self._const[:4]
        theta = np.array(theta0, dtype=float).reshape(-1, nj)
        n = theta.shape[0]
        info, tips, H = np.empty((n, 5)), np.empty((n, 3)), np.empty((n, nj, nj))
        kernel.newton_batch(n, nj, theta, coefficients.axes, coefficients.bends, self._scalars, coefficients.base,
                            masses, distal_mass, _rows(self._hT, (n,), (nj,)), _rows(self._dT, (n,), (nj,)),
                            _rows(self._g, (n,), (3,)), _rows(self._F, (n,), (3,)), _rows(self._M, (n,), (3,)), xtol,
                            final_step, max_iterations, max_backtracks, float(self.conservative), limit, info, tips,
                            H)
        return info, theta, tips, H

    def jacobian(self, terms: JointTerms, theta: FloatArray) -> FloatArray:
        """d tau/d theta (..., n_joints, n_joints) [N m/rad] at ``theta``, whose ``terms`` these are.

        For l >= k, H_kl = -(w_k . Q_l)(w_l . g) + (w_k . w_l)(Q_l . g) (and the same for the tip force,
        a unit mass at the tip in the field F); the matrix is symmetric without friction and tip moment;
        the diagonal adds the contact point's own motion and the cable curvature; a tip moment adds
        -w_k . (M x w_l) and friction sum_j T_j dl_jk/dtheta_k a_k (-mu sign(theta_l)) below the diagonal.
        """
        _, _, distal_mass, nj = self._const[:4]
        theta = np.ascontiguousarray(theta, dtype=float)
        lead = theta.shape[:-1]
        rows = theta.size // nj if nj else 0
        H = np.empty(lead + (nj, nj))
        kernel.jacobian(rows, nj, theta, _rows(self._g, lead, (3,)), _rows(self._F, lead, (3,)),
                        _rows(self._M, lead, (3,)), self._scalars[4:], distal_mass, _rows(self._hT, lead, (nj,)),
                        _rows(self._dT, lead, (nj,)), terms.s, terms.c, terms.w, terms.Q, terms.gw, terms.e,
                        terms.slope, terms.factors, terms.tip_arm, terms.fw, H)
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


@functools.lru_cache(maxsize=64)
def _sample_layout(nj: int, friction: bool, force: bool) -> np.dtype:
    """The block newton_sample fills, as a structured dtype of float64 fields in the kernel's order: the
    terms are its fields' views (numpy makes one in a quarter of the time of a slice and a reshape)."""
    n, vec = nj + 1, (nj, 3)
    fields: list[tuple[str, tuple[int, ...]]] = [
        ("H", (nj, nj)), ("hT", (nj,)), ("dT", (nj,)), ("backbone", (nj + 3, 3)), ("path", (nj + 3, 4)),
        ("tau", (nj,)), ("s", (nj,)), ("c", (nj,)), ("w", vec), ("Q", vec), ("gw", vec), ("e", vec),
        ("slope", (nj,))]
    fields += [("factors", (nj,))] if friction else []
    fields += [("tip_arm", vec), ("fw", vec)] if force else []
    fields += [("rotations", (n, 3, 3)), ("positions", (n, 3)), ("contacts", vec), ("tip", (3,)), ("first", vec)]
    return np.dtype([(name, np.float64, shape) for name, shape in fields])


class SampleSolution:
    """What :func:`newton_sample` found for one sample: ``status`` (0 converged, 1 no convergence in the
    iterations, 2 stopped where the batched solver's other steps are needed: H singular, a step not finite, no
    descent of phi), ``theta`` (n_joints,) [rad] at the end, ``iterations``, ``positive`` (H positive definite:
    a Cholesky factor exists), ``step`` [rad] the last step, ``residual`` max_k |tau_k| [N m] there,
    ``conservative`` (no friction, no tip moment: H symmetric). The compiled solve wrote the rest into one
    block; :meth:`jacobian`, :meth:`terms` and :meth:`shape` are views of it (formed only when asked for)."""

    __slots__ = ("status", "theta", "iterations", "positive", "step", "residual", "conservative", "_out", "_layout")

    def __init__(self, status: int, theta: FloatArray, iterations: int, positive: bool, step: float,
                 residual: float, conservative: bool, out: FloatArray, layout: np.dtype) -> None:
        self.status, self.theta, self.iterations, self.positive = status, theta, iterations, positive
        self.step, self.residual, self.conservative, self._out, self._layout = step, residual, conservative, out, \
            layout

    def jacobian(self) -> FloatArray:
        """d tau/d theta (n_joints, n_joints) [N m/rad] at ``theta`` (evaluated at the answer when converged)."""
        nj = len(self.theta)
        return self._out[:nj * nj].reshape(nj, nj)

    def shape(self) -> tuple[FloatArray, FloatArray]:
        """(backbone (n_links + 2, 3) [m]: the base origin, the link centres, the tip; its orientations
        (n_links + 2, 4): identity, the links', the tip's) at ``theta``; only where ``status`` is 0."""
        nj = len(self.theta)
        at = nj * nj + 2 * nj
        return (self._out[at:at + 3 * (nj + 3)].reshape(nj + 3, 3),
                self._out[at + 3 * (nj + 3):at + 7 * (nj + 3)].reshape(nj + 3, 4))

    def terms(self) -> JointTerms:
        """The equations' terms at ``theta`` (as :meth:`JointEquations.residual` gives them)."""
        out = self._out.view(self._layout).reshape(())
        names = out.dtype.names
        assert names is not None
        return JointTerms(out["tau"], out["s"], out["c"], out["w"], out["Q"], out["gw"], out["e"], out["slope"],
                          out["factors"] if "factors" in names else None,
                          out["tip_arm"] if "tip_arm" in names else None, out["fw"] if "fw" in names else None,
                          out["rotations"], out["positions"], out["contacts"], out["tip"])


def newton_sample(params: RobotParams, tensions: FloatArray, gravity: FloatArray, friction: float = 0.0,
                  tip_force: FloatArray | None = None, tip_moment: FloatArray | None = None,
                  theta0: FloatArray | None = None, *, xtol: float, final_step: float, max_iterations: int,
                  max_backtracks: int, limit: float) -> SampleSolution:
    """Newton's method on one sample, compiled: the equations of ``params`` under tensions (n_cables,) [N],
    gravity (3,) [m/s^2] in base_link, cable friction mu [1/rad] and tip loads (3,) beyond the robot's own
    (None = none), from ``theta0`` (n_joints,) or, None, from the shape without gravity, 2 atan2(sum T d,
    sum T h) per joint, clipped to +-0.95 ``limit``.

    The iteration of :func:`~snake_statics_core.solvers.newton.solve_newton` (which documents it): Newton
    steps backtracked on phi = |tau|^2 / 2, shortened to stay within +-``limit``; converged when the chord step
    after a full step is within ``xtol`` or a step is within ``final_step``, that last step taken too. The
    sums h T and d T, the chain, the residual, H and, at the answer, the backbone and its quaternions are
    formed in the one compiled call (``kernel.c``, ``newton_sample``; :meth:`JointEquations.newton_batch` runs
    the same iteration on the rows of a batch). :class:`SampleNewton` is this call with the robot and the
    settings fixed.

    Raises
    ------
    InputError
        ``theta0`` not finite or not inside (-``limit``, ``limit``).
    """
    const = _constants(params)
    nj = const[3]
    F = _tip_total(params.tip_force, tip_force, (3,))
    M = _tip_total(params.tip_moment, tip_moment, (3,))
    mu = float(friction)
    return _run_sample(nj, params.n_cables, const[5], _sample_layout(nj, bool(mu), F is not None), tensions,
                       gravity, F, M, mu, theta0, xtol, final_step, max_iterations, max_backtracks, limit)


def _run_sample(nj: int, n_cables: int, robot: FloatArray, layout: np.dtype, tensions: FloatArray,
                gravity: FloatArray, F: FloatArray | None, M: FloatArray | None, mu: float,
                theta0: FloatArray | None, xtol: float, final_step: float, max_iterations: int,
                max_backtracks: int, limit: float) -> SampleSolution:
    """The compiled call of :func:`newton_sample` and :meth:`SampleNewton.solve` (the robot's constants,
    the block's layout and the whole tip loads given)."""
    T = np.ascontiguousarray(tensions, dtype=float)
    g = np.ascontiguousarray(gravity, dtype=float)
    theta = np.empty(nj) if theta0 is None else np.array(theta0, dtype=float).reshape(nj)
    out = np.empty(layout.itemsize // 8)             # (a structured array costs 5 times as much to make)
    status, iterations, positive, step, residual = kernel.newton_sample(
        nj, n_cables, theta0 is None, theta, robot, T, g, F, M, mu, xtol, final_step, max_iterations,
        max_backtracks, limit, out)
    if status == 4:
        bound = "pi/2" if limit == math.pi / 2 else f"{limit:g}"
        raise InputError(f"theta0 must be finite and inside (-{bound}, {bound}) rad")
    return SampleSolution(status, theta, iterations, bool(positive), step, residual, not mu and M is None, out,
                          layout)


class SampleNewton:
    """:func:`newton_sample` of one robot, cable friction and settings: what does not change from sample to
    sample (the robot's constants, the block's layout) looked up once, for a caller that solves one sample
    at a time (the live node, every message). ``force``: the samples have a tip force (the robot's own or
    one passed; None: the robot's own), which sets the block's layout."""

    __slots__ = ("_nj", "_n_cables", "_robot", "_mu", "_settings", "_layout", "_own_force", "_own_moment")

    def __init__(self, params: RobotParams, friction: float, force: bool | None = None, *, xtol: float,
                 final_step: float, max_iterations: int, max_backtracks: int, limit: float) -> None:
        const = _constants(params)
        self._nj, self._robot, self._n_cables = const[3], const[5], params.n_cables
        self._mu = float(friction)
        self._own_force = _tip_total(params.tip_force, None, (3,))
        self._own_moment = _tip_total(params.tip_moment, None, (3,))
        force = self._own_force is not None if force is None else force
        self._settings = (float(xtol), float(final_step), int(max_iterations), int(max_backtracks), float(limit))
        self._layout = _sample_layout(self._nj, bool(self._mu), bool(force))

    def solve(self, tensions: FloatArray, gravity: FloatArray, tip_force: FloatArray | None | bool = False,
              tip_moment: FloatArray | None | bool = False, theta0: FloatArray | None = None) -> SampleSolution:
        """The solve of one sample (see :func:`newton_sample`): the whole tip loads (3,) or None (none);
        False: the robot's own."""
        F = self._own_force if tip_force is False else tip_force
        M = self._own_moment if tip_moment is False else tip_moment
        return _run_sample(self._nj, self._n_cables, self._robot, self._layout, tensions, gravity, F, M,
                           self._mu, theta0, *self._settings)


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
