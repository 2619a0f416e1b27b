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
from ..kinematics import ChainFrames, chain_frames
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


class _State:
    """Residuals, potential and frames of the active samples' current iterate."""

    __slots__ = ("theta", "tau", "V", "frames")

    def __init__(self, params: RobotParams, T: FloatArray, g: FloatArray, theta: FloatArray) -> None:
        load = Load(T, g)
        self.theta = theta
        self.frames = chain_frames(params, theta)
        self.tau = joint_torques(params, load, theta, self.frames)
        self.V = potential_energy(params, load, theta, self.frames)

    def take(self, idx: npt.NDArray[np.intp]) -> "_State":
        out = object.__new__(_State)
        out.theta, out.tau, out.V = self.theta[idx], self.tau[idx], self.V[idx]
        f = self.frames
        out.frames = ChainFrames(f.positions[idx], f.rotations[idx], f.contacts[idx], f.axes[idx], f.tip[idx])
        return out

    def put(self, idx: npt.NDArray[np.intp], other: "_State") -> None:
        self.theta[idx], self.tau[idx], self.V[idx] = other.theta, other.tau, other.V
        f, o = self.frames, other.frames
        f.positions[idx], f.rotations[idx], f.contacts[idx] = o.positions, o.rotations, o.contacts
        f.axes[idx], f.tip[idx] = o.axes, o.tip


# message codes
_RUNNING, _DONE, _STUCK, _DEGENERATE = 0, 1, 2, 3


def solve_newton_batch(params: RobotParams, tensions: npt.ArrayLike, gravity: npt.ArrayLike, *,
                       theta0: npt.ArrayLike | None = None, xtol: float = 1e-10,
                       max_iterations: int = 100, max_backtracks: int = 40) -> BatchSolveResult:
    """Solve many samples at once.

    Where H is positive definite the full Newton step is tried first and
    backtracked on phi = 0.5 |tau|^2; elsewhere (far from a stable equilibrium)
    the step is p = -(H + lambda I)^-1 tau with lambda lifting the smallest
    eigenvalue of H to a positive value, backtracked on the potential V, so the
    iterate descends to a stable equilibrium (a local minimum of V). The
    eigenvalues are computed on the first iteration and after any step that
    was not taken in full; once full steps are taken the test is skipped.

    Parameters
    ----------
    params : RobotParams
    tensions : (n_samples, n_cables) [N]
    gravity : (n_samples, 3) [m/s^2] gravity in base_link of each sample.
    theta0 : (n_samples, n_joints) or None
        Warm start; default: the shape without gravity, clipped to 95% of the joint limits.
    xtol : float, default 1e-10
        [rad] converged when a full Newton step at most this long has been
        taken (by quadratic convergence the iterate is then within about
        xtol^2 of the root, times the problem's curvature ratio).
    max_iterations : int, default 100
    max_backtracks : int, default 40
        Step halvings per iteration before the sample is declared stuck.

    Returns
    -------
    BatchSolveResult
    """
    T = np.atleast_2d(np.asarray(tensions, dtype=float))
    g = np.atleast_2d(np.asarray(gravity, dtype=float))
    n, nj = T.shape[0], params.n_joints
    if theta0 is None:    # without gravity the shape may lie beyond the joint limits: start inside
        theta = np.clip(no_gravity_angles(params, T), -0.95 * _LIMIT, 0.95 * _LIMIT)
    else:
        theta = np.array(np.broadcast_to(np.asarray(theta0, dtype=float), (n, nj)))
    status = np.full(n, _RUNNING)
    iterations = np.zeros(n, dtype=np.int64)
    last_step = np.zeros(n)
    unstable = np.zeros(n, dtype=bool)
    residual = np.full(n, math.nan)
    has_gravity = np.any(g != 0.0, axis=1) & (params.link_mass > 0.0 or params.tip_mass > 0.0)
    status[~has_gravity & ~np.any(T > 0.0, axis=1)] = _DEGENERATE
    active = np.flatnonzero(status == _RUNNING)
    if np.any(~np.isfinite(theta[active])) or np.any(np.abs(theta[active]) >= _LIMIT):
        raise InputError("theta0 must be finite and inside (-pi/2, pi/2) rad")
    eye = np.eye(nj)
    state = _State(params, T[active], g[active], theta[active])
    check = np.ones(active.size, dtype=bool)          # recompute the eigenvalue test
    residual[active] = np.max(np.abs(state.tau), axis=1) if active.size else 0.0
    convex = np.ones(active.size, dtype=bool)
    for _ in range(max_iterations):
        if active.size == 0:
            break
        Ta, ga = T[active], g[active]
        H = joint_torque_jacobian(params, Load(Ta, ga), state.theta, state.frames)
        shift = np.zeros(active.size)
        if np.any(check):
            Hc = H[check]
            scale = np.max(np.abs(Hc), axis=(1, 2)) + 1e-300
            lam_min = np.linalg.eigvalsh(0.5 * (Hc + np.swapaxes(Hc, 1, 2)))[:, 0]
            convex[check] = lam_min > 1e-8 * scale
            shift[check] = np.where(convex[check], 0.0, 1e-3 * scale - lam_min)
        p = -np.linalg.solve(H + shift[:, None, None] * eye, state.tau[..., None])[..., 0]
        iterations[active] += 1
        step = np.max(np.abs(p), axis=1)
        done = step <= xtol
        room = np.where(p > 0, _LIMIT - state.theta, _LIMIT + state.theta) / np.maximum(np.abs(p), 1e-300)
        alpha = np.minimum(1.0, 0.95 * np.min(room, axis=1))
        phi0 = 0.5 * np.sum(state.tau * state.tau, axis=1)
        slope_v = np.sum(state.tau * p, axis=1)            # dV/dalpha at alpha = 0
        accepted = done.copy()
        full = done.copy()
        pending = np.flatnonzero(~done)
        first = True
        for _ in range(max_backtracks):
            if pending.size == 0:
                break
            a = alpha[pending]
            cand = _State(params, Ta[pending], ga[pending], state.theta[pending] + a[:, None] * p[pending])
            phi_ok = 0.5 * np.sum(cand.tau * cand.tau, axis=1) <= (1.0 - 1e-4 * a) * phi0[pending]
            v_ok = cand.V <= state.V[pending] + 1e-4 * a * slope_v[pending]
            ok = np.where(convex[pending], phi_ok | v_ok, v_ok) & np.all(np.isfinite(cand.tau), axis=1)
            state.put(pending[ok], cand.take(np.flatnonzero(ok)))
            accepted[pending[ok]] = True
            if first:
                full[pending[ok]] = a[ok] == 1.0
                # a full step this short lands within ~xtol^2 of the root: done
                done[pending[ok]] = (a[ok] == 1.0) & (step[pending[ok]] <= xtol)
                first = False
            pending = pending[~ok]
            alpha[pending] *= 0.5
        check = ~full
        last_step[active] = step
        unstable[active[done]] = ~convex[done]
        status[active[done]] = _DONE
        status[active[~accepted]] = _STUCK
        keep = ~done & accepted
        theta[active] = state.theta
        residual[active] = np.max(np.abs(state.tau), axis=1) if active.size else residual[active]
        active = active[keep]
        state = state.take(np.flatnonzero(keep))
        check, convex = check[keep], convex[keep]
    if active.size:
        theta[active] = state.theta
        residual[active] = np.max(np.abs(state.tau), axis=1)
    messages = []
    for i in range(n):
        if status[i] == _DONE:
            messages.append(f"Newton step {last_step[i]:.3g} rad <= {xtol:g} rad (full step)" + (
                "; unstable equilibrium (d tau/d theta has a negative eigenvalue)" if unstable[i] else ""))
        elif status[i] == _STUCK:
            messages.append("line search failed: neither the residual nor the potential can be reduced; "
                            "no equilibrium found in (-pi/2, pi/2)")
        elif status[i] == _DEGENERATE:
            messages.append("no tension and no gravity: the shape is undetermined")
        else:
            messages.append(f"no convergence in {max_iterations} iterations: no equilibrium found")
    return BatchSolveResult(theta, status == _DONE, iterations, residual, tuple(messages), "newton")


def solve_newton(params: RobotParams, load: Load, *, theta0: npt.ArrayLike | None = None,
                 xtol: float = 1e-10, max_iterations: int = 100, max_backtracks: int = 40) -> SolveResult:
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
