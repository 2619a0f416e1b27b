"""Newton's method on the joint residuals with the analytic Jacobian (batched).

Notation:

==========  ==================================================  ======
symbol      name                                                unit
==========  ==================================================  ======
tau         joint residuals dV/dtheta (Eq. (16) for every joint)  N m
H           d tau / d theta, analytic (Hessian of V)            N m/rad
p           Newton step, H p = -tau                             rad
phi         merit 0.5 |tau|^2 for the backtracking line search  (N m)^2
==========  ==================================================  ======

Independent of the paper's Gauss-Seidel scheme: all joints are solved at once.
The Newton step is a descent direction of phi whatever the definiteness of H
(grad phi . p = -|tau|^2), so backtracking on phi (Armijo) globalises it; steps
are shortened to keep every angle inside (-pi/2, pi/2). Samples of a batch
(rows) iterate together in vectorised arrays and drop out as they converge.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..kinematics import chain_frames
from ..params import RobotParams
from ..statics import Load, joint_torque_jacobian, joint_torques, potential_energy
from .result import BatchSolveResult, SolveResult

__all__ = ["solve_newton", "solve_newton_batch", "no_gravity_angles"]

FloatArray = npt.NDArray[np.float64]
_LIMIT = math.pi / 2.0


def no_gravity_angles(params: RobotParams, tensions: FloatArray) -> FloatArray:
    """Shape without gravity, per joint in closed form: tan(theta_k/2) = sum T d / sum T h.

    ``tensions`` (..., n_cables) [N] -> (..., n_joints) [rad]. The paper's Est.*.
    """
    t = np.asarray(tensions, dtype=float)
    return 2.0 * np.arctan2(t @ params.hole_offsets.T, t @ params.hole_heights.T)


def _evaluate(params: RobotParams, tensions: FloatArray, gravity: FloatArray, theta: FloatArray):
    """Residuals tau, potential V and the frames they came from."""
    load = Load(tensions, gravity)
    frames = chain_frames(params, theta)
    return joint_torques(params, load, theta, frames), potential_energy(params, load, theta, frames), frames


def solve_newton_batch(params: RobotParams, tensions: npt.ArrayLike, gravity: npt.ArrayLike, *,
                       theta0: npt.ArrayLike | None = None, xtol: float = 1e-12,
                       max_iterations: int = 100, max_backtracks: int = 40) -> BatchSolveResult:
    """Solve many samples at once.

    Where H is positive definite the full Newton step is tried first and
    backtracked on phi = 0.5 |tau|^2; elsewhere (far from a stable equilibrium)
    the step is p = -(H + lambda I)^-1 tau with lambda lifting the smallest
    eigenvalue of H to a positive value, backtracked on the potential V, so the
    iterate descends to a stable equilibrium (a local minimum of V).

    Parameters
    ----------
    params : RobotParams
    tensions : (n_samples, n_cables) [N]
    gravity : (n_samples, 3) [m/s^2] gravity in base_link of each sample.
    theta0 : (n_samples, n_joints) or None
        Warm start; default: the shape without gravity, clipped to 95% of the joint limits.
    xtol : float, default 1e-12
        [rad] converged when a full Newton step is at most this long (the
        iterate is then accurate to about xtol^2 by quadratic convergence).
    max_iterations : int, default 100
    max_backtracks : int, default 40
        Step halvings per iteration before the sample is declared stuck.

    Returns
    -------
    BatchSolveResult
    """
    T = np.atleast_2d(np.asarray(tensions, dtype=float))
    g = np.atleast_2d(np.asarray(gravity, dtype=float))
    n = T.shape[0]
    if theta0 is None:    # without gravity the shape may lie beyond the joint limits: start inside
        theta = np.clip(no_gravity_angles(params, T), -0.95 * _LIMIT, 0.95 * _LIMIT)
    else:
        theta = np.array(np.broadcast_to(np.asarray(theta0, dtype=float), (n, params.n_joints)))
    converged = np.zeros(n, dtype=bool)
    iterations = np.zeros(n, dtype=np.int64)
    messages = [""] * n
    has_gravity = np.any(g != 0.0, axis=1) & (params.link_mass > 0.0 or params.tip_mass > 0.0)
    degenerate = ~has_gravity & ~np.any(T > 0.0, axis=1)
    for i in np.flatnonzero(degenerate):
        messages[i] = "no tension and no gravity: the shape is undetermined"
    active = np.flatnonzero(~degenerate)
    if np.any(~np.isfinite(theta[active])) or np.any(np.abs(theta[active]) >= _LIMIT):
        raise InputError("theta0 must be finite and inside (-pi/2, pi/2) rad")
    eye = np.eye(params.n_joints)
    for _ in range(max_iterations):
        if active.size == 0:
            break
        th, Ta, ga = theta[active], T[active], g[active]
        tau, V0, frames = _evaluate(params, Ta, ga, th)
        H = joint_torque_jacobian(params, Load(Ta, ga), th, frames)
        scale = np.max(np.abs(H), axis=(1, 2)) + 1e-300
        lam_min = np.linalg.eigvalsh(0.5 * (H + np.swapaxes(H, 1, 2)))[:, 0]
        convex = lam_min > 1e-8 * scale
        shift = np.where(convex, 0.0, 1e-3 * scale - lam_min)
        p = -np.linalg.solve(H + shift[:, None, None] * eye, tau[..., None])[..., 0]
        iterations[active] += 1
        done = np.max(np.abs(p), axis=1) <= xtol
        # keep every angle strictly inside (-pi/2, pi/2)
        room = np.where(p > 0, _LIMIT - th, _LIMIT + th) / np.maximum(np.abs(p), 1e-300)
        alpha = np.minimum(1.0, 0.95 * np.min(room, axis=1))
        phi0 = 0.5 * np.sum(tau * tau, axis=1)
        slope_v = np.sum(tau * p, axis=1)                   # dV/dalpha at alpha = 0
        accepted = done.copy()
        trial = th.copy()
        trial[done] = th[done] + p[done]
        pending = np.flatnonzero(~done)
        for _ in range(max_backtracks):
            if pending.size == 0:
                break
            cand = th[pending] + alpha[pending, None] * p[pending]
            tau_c, V_c, _ = _evaluate(params, Ta[pending], ga[pending], cand)
            a = alpha[pending]
            phi_ok = 0.5 * np.sum(tau_c * tau_c, axis=1) <= (1.0 - 1e-4 * a) * phi0[pending]
            v_ok = V_c <= V0[pending] + 1e-4 * a * slope_v[pending]
            ok = np.where(convex[pending], phi_ok | v_ok, v_ok) & np.all(np.isfinite(tau_c), axis=1)
            idx = pending[ok]
            trial[idx] = cand[ok]
            accepted[idx] = True
            pending = pending[~ok]
            alpha[pending] *= 0.5
        stuck_now = ~accepted
        theta[active] = np.where(accepted[:, None], trial, th)
        for j, i in enumerate(active):
            if done[j]:
                converged[i] = True
                messages[i] = f"Newton step {np.max(np.abs(p[j])):.3g} rad <= {xtol:g} rad" + (
                    "" if convex[j] else "; unstable equilibrium (d tau/d theta has a negative eigenvalue)")
            elif stuck_now[j]:
                messages[i] = ("line search failed: neither the residual nor the potential "
                               "can be reduced; no equilibrium found in (-pi/2, pi/2)")
        active = active[~done & ~stuck_now]
    for i in active:
        messages[i] = f"no convergence in {max_iterations} iterations: no equilibrium found"
    residual = np.full(n, math.nan)
    ok = ~degenerate
    if np.any(ok):
        tau, _, _ = _evaluate(params, T[ok], g[ok], theta[ok])
        residual[ok] = np.max(np.abs(tau), axis=1)
    return BatchSolveResult(theta, converged, iterations, residual, tuple(messages), "newton")


def solve_newton(params: RobotParams, load: Load, *, theta0: npt.ArrayLike | None = None,
                 xtol: float = 1e-12, max_iterations: int = 100, max_backtracks: int = 40) -> SolveResult:
    """Solve one sample with Newton's method; see :func:`solve_newton_batch`.

    Examples
    --------
    >>> from snake_statics_core.statics import make_load
    >>> p = RobotParams(n_links=6, link_length=0.012, contact_radius=0.006,
    ...                 cable_radius=0.0035, orientation_angle=0.0, link_mass=7.86 * 0.851e-3)
    >>> res = solve_newton(p, make_load(p, [0.0, 2.4, 0.0, 5.1]))
    >>> round(math.degrees(res.theta[0]), 2), res.converged        # Table 1, steel G-M
    (50.44, True)
    """
    batch = solve_newton_batch(
        params, np.asarray(load.tensions)[None, :], np.asarray(load.gravity)[None, :],
        theta0=None if theta0 is None else np.asarray(theta0, dtype=float)[None, :],
        xtol=xtol, max_iterations=max_iterations, max_backtracks=max_backtracks)
    return batch.sample(0)
