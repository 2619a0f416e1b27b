"""The paper's solver: nonlinear Gauss-Seidel over gravity update and pose (Algorithm 4).

Notation (the paper's Section 3):

==============  ================================================  ======
symbol          name                                              unit
==============  ================================================  ======
G_i(i)          gravity of link i in its own frame (Eq. (15))     N
theta*          angles of one backward sweep (Algorithm 2)        rad
omega           relaxation parameter (Eq. (23)), in (0, 1]        -
epsilon         stop when the tip moves less than this            m
A, B, C         coefficients of Eq. (16)                          N m
==============  ================================================  ======

One iteration: the gravity of every link is expressed in its own frame with
the previous angles (Algorithm 1); a backward sweep from the distal joint to
the base solves the moment balance about each joint's rolling axis (Eq. (16),
A sin(theta/2) + B cos(theta/2) + C = 0) in closed form, carrying the distal
loads one link down with Eq. (17); the angles are relaxed with omega
(Eq. (23)). A step whose sweep has no root in (-pi/2, pi/2), or whose tip step
grows instead of shrinking, is retried from the last angles with omega halved,
as the paper prescribes.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from .. import native
from ..model.equations import JointEquations, joint_torque_jacobian, joint_torques, no_gravity_angles
from ..model.kinematics import chain_frames
from ..model.loads import Load, tip_loads, torque_scale
from ..model.params import RobotParams
from .newton import is_unstable
from .options import GAUSS_SEIDEL_TOLERANCE, SolverOptions, SolveStatus
from .result import SolveResult

#: The paper's solver with its defaults.
PAPER = SolverOptions(solver="gauss_seidel")

__all__ = ["solve_gauss_seidel", "DEFAULT_TOLERANCE"]

FloatArray = npt.NDArray[np.float64]

#: Default epsilon [m] on the tip step (:data:`~snake_statics_core.solvers.options.GAUSS_SEIDEL_TOLERANCE`).
DEFAULT_TOLERANCE = GAUSS_SEIDEL_TOLERANCE



def gravity_in_link_frames(params: RobotParams, load: Load, theta: FloatArray) -> FloatArray:
    """Gravity force of every link in its own frame, G_i(i) [N], (..., n_links, 3).

    Algorithm 1 / Eq. (15): the base-frame gravity carried through the chain.
    """
    frames = chain_frames(params, theta)
    m = params.masses
    g = np.asarray(load.gravity, dtype=float)[..., None, :]        # (..., 1, 3)
    return m[:, None] * np.einsum("...nji,...nj->...ni", frames.rotations, g)   # Eq. (15)


def _backward_sweep(params: RobotParams, tensions: FloatArray, factors: FloatArray | None, G: FloatArray,
                    tip_force: FloatArray, guess: FloatArray,
                    tip_moment: FloatArray | None = None) -> tuple[FloatArray | None, int]:
    """Algorithm 2: every bending angle from the distal joint to the base, each the root of its Eq. (16) in
    (-pi/2, pi/2) nearest ``guess`` (compiled: native/model.c, ``backward_sweep``, which Newton's cold start
    runs too).

    ``tensions`` (n_cables,) [N], ``factors`` (n_joints,) the cable-friction factor of each joint (a cable
    carries T_j factor_k across joint k; None: 1); ``G`` (n_links, 3) [N] gravity of each link in its own
    frame, ``tip_force`` (3,) [N] the force on the tip point (the tip mass's weight and any external force)
    and ``tip_moment`` (3,) [N m] the external moment, both in the distal link's frame. Returns the angles,
    or None and the failing joint (1-based) when Eq. (16) has no root.
    """
    theta = np.empty(params.n_joints)
    c = np.ascontiguousarray
    failed = native.backward_sweep(params.engine, c(tensions, dtype=float),
                                   None if factors is None else c(factors, dtype=float), c(G, dtype=float),
                                   c(tip_force, dtype=float), None if tip_moment is None else c(tip_moment, dtype=float),
                                   c(guess, dtype=float), theta)
    return (None, failed) if failed else (theta, 0)


def solve_gauss_seidel(params: RobotParams, load: Load, options: SolverOptions = PAPER, *,
                       theta0: npt.ArrayLike | None = None, min_omega: float = 1e-6,
                       ftol: float = 1e-10) -> SolveResult:
    """Equilibrium by the paper's Algorithm 4.

    Parameters
    ----------
    params : RobotParams
    load : Load
        One sample (tensions (n_cables,), gravity (3,)).
    options : SolverOptions
        ``omega`` (default 1.0): initial relaxation parameter, Eq. (23), in (0, 1];
        ``tol`` (``tolerance``, default 1e-12): epsilon [m], stop when the tip moves
        less than ``omega * tol`` in one iteration (the paper's test, Algorithm 4
        line 10, for omega = 1) and the estimated distance still to go
        (step rho / (1 - rho), rho the observed contraction rate) is below ``tol``
        as well; ``max_iterations`` (default 10000): gravity updates before giving up.
    theta0 : (n_joints,) or None
        Angles to start the gravity update from; default: the shape without
        gravity (the paper's initial guess, Algorithm 4 lines 2-4).
    min_omega : float, default 1e-6
        Give up when halving takes omega below this.
    ftol : float, default 1e-10
        Where omega was halved the iteration can crawl and its steps say
        little; converged also needs max |tau| <= ftol x torque_scale (see
        :func:`~snake_statics_core.model.loads.torque_scale`), else it goes on.

    Returns
    -------
    SolveResult

    Examples
    --------
    >>> from snake_statics_core.model.loads import make_load
    >>> p = RobotParams(n_links=6, link_length=0.012, contact_radius=0.006,
    ...                 cable_radius=0.0035, orientation_angle=0.0)
    >>> res = solve_gauss_seidel(p, make_load(p, [0.0, 2.4, 0.0, 5.1], gravity=False))
    >>> round(math.degrees(res.theta[0]), 2), res.converged      # Table 1, Est.*
    (28.99, True)
    """
    omega, tol, max_iterations = float(options.omega), options.tol, options.iterations
    T = np.asarray(load.tensions, dtype=float)
    g = np.asarray(load.gravity, dtype=float)
    name = "gauss_seidel"
    has_gravity = bool(np.any(g != 0.0)) and (bool(params.masses.any()) or params.tip_mass > 0.0)
    F_ext, M_ext = tip_loads(params, load)
    if not has_gravity and not np.any(T > 0.0) and not F_ext.any() and not M_ext.any():
        return SolveResult(np.zeros(params.n_joints), False, 0, math.nan,
                           "no tension, no gravity and no tip load: the shape is undetermined", name,
                           status=SolveStatus.DEGENERATE)
    zeros = np.zeros((params.n_links, 3))
    if theta0 is None and not np.any(T > 0.0):
        theta = np.zeros(params.n_joints)           # nothing pulls: start straight
    elif theta0 is None:
        theta, failed = _backward_sweep(params, T, None, zeros, np.zeros(3), no_gravity_angles(params, T))
        if theta is None:
            return SolveResult(np.zeros(params.n_joints), False, 0, math.nan,
                               f"no root of Eq. (16) in (-pi/2, pi/2) at joint {failed} without gravity", name,
                               status=SolveStatus.STUCK)
    else:
        theta = np.array(theta0, dtype=float)
        if theta.shape != (params.n_joints,) or not np.all(np.abs(theta) < math.pi / 2):
            return SolveResult(np.zeros(params.n_joints), False, 0, math.nan,
                               "theta0 must be finite and inside (-pi/2, pi/2) rad", name, status=SolveStatus.BAD_START)
    tip = chain_frames(params, theta).tip
    last_step = math.inf
    scale = torque_scale(params, load)
    iterations = 0
    while iterations < max_iterations:
        iterations += 1
        G = gravity_in_link_frames(params, load, theta)                       # Algorithm 1
        Rn = chain_frames(params, theta).rotations[-1]
        tip_force = Rn.T @ (params.tip_mass * g + F_ext)                      # in the distal link's frame
        tip_moment = Rn.T @ M_ext if M_ext.any() else None
        factors = (JointEquations.from_load(params, load).residual(theta).factors   # friction: previous angles
                   if load.friction else None)
        star, failed = _backward_sweep(params, T, factors, G, tip_force, theta, tip_moment)   # Algorithm 2
        step_ok = star is not None
        if step_ok:
            new_theta = theta + omega * (star - theta)                        # Eq. (23)
            new_tip = chain_frames(params, new_theta).tip                     # Algorithm 3
            step = float(np.linalg.norm(new_tip - tip))
            step_ok = math.isfinite(step) and step <= last_step
        if not step_ok:
            omega /= 2.0
            if omega < min_omega:
                why = (f"no root of Eq. (16) in (-pi/2, pi/2) at joint {failed}" if star is None
                       else "the iteration does not contract")
                return SolveResult(theta, False, iterations, _residual(params, load, theta),
                                   f"{why} even with omega < {min_omega:g}: no equilibrium found", name,
                                   status=SolveStatus.STUCK)
            continue
        # The paper stops when the relaxed tip step is below epsilon. Scaling epsilon
        # by omega keeps a halved omega from faking convergence, and where the
        # iteration contracts slowly (rate rho close to 1) the distance still to go,
        # about step * rho / (1 - rho), must be below epsilon too.
        rho = step / last_step if 0.0 < last_step < math.inf else 0.0
        remaining = step * rho / (1.0 - rho) if rho < 1.0 else math.inf
        theta, tip, last_step = new_theta, new_tip, step
        if step < omega * tol and remaining < tol and _residual(params, load, theta) <= ftol * scale:
            unstable = is_unstable(joint_torque_jacobian(params, load, theta))
            return SolveResult(theta, True, iterations, _residual(params, load, theta),
                               f"tip step {step:.3g} m < omega {omega:g} x {tol:g} m" + (
                                   "; unstable equilibrium (d tau/d theta has a negative eigenvalue)"
                                   if unstable else ""), name, unstable)
    return SolveResult(theta, False, iterations, _residual(params, load, theta),
                       f"no convergence in {max_iterations} iterations", name)


def _residual(params: RobotParams, load: Load, theta: FloatArray) -> float:
    return float(np.max(np.abs(joint_torques(params, load, theta))))
