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
(grad phi . p = -|tau|^2), so backtracking on phi (Armijo) globalises it; where
phi has a local minimum that is no root, a step on the potential V with a
convexified H takes over. Steps are shortened to keep every angle inside
(-pi/2, pi/2). Samples of a batch (rows) iterate together in vectorised
arrays and drop out as they converge.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..model.params import RobotParams
from ..model.loads import Load, potential_energy, tip_loads
from ..model.equations import JointEquations, SampleNewton, SampleSolution, newton_sample
from .result import BatchSolveResult, LazyMessages, SolveResult

__all__ = ["solve_newton", "solve_newton_batch", "NewtonSampler", "no_gravity_angles", "is_unstable"]

FloatArray = npt.NDArray[np.float64]
_LIMIT = math.pi / 2.0


def no_gravity_angles(params: RobotParams, tensions: FloatArray) -> FloatArray:
    """Shape without gravity, per joint in closed form: tan(theta_k/2) = sum T d / sum T h.

    ``tensions`` (..., n_cables) [N] -> (..., n_joints) [rad]. The paper's Est.*.
    """
    t = np.asarray(tensions, dtype=float)
    return 2.0 * np.arctan2(t @ params.hole_offsets.T, t @ params.hole_heights.T)


class _State:
    """Residual terms of the active samples' current iterate; V on demand."""

    __slots__ = ("theta", "terms", "equations", "_V", "_load", "_params")

    def __init__(self, params: RobotParams, load: Load, theta: FloatArray,
                 equations: JointEquations | None = None) -> None:
        self._params, self._load = params, load
        self.equations = JointEquations(params, load.tensions, load.gravity, load.friction, load.tip_force,
                                        load.tip_moment) if equations is None else equations
        self.theta = theta
        self.terms = self.equations.residual(theta)
        self._V: FloatArray | None = None

    @property
    def tau(self) -> FloatArray:
        return self.terms.tau

    @property
    def V(self) -> FloatArray:
        if self._V is None:
            self._V = potential_energy(self._params, self._load, self.theta)
        return self._V

    def jacobian(self) -> FloatArray:
        return self.equations.jacobian(self.terms, self.theta)

    def take(self, idx: npt.NDArray[np.intp]) -> "_State":
        out = object.__new__(_State)
        out._params, out._load = self._params, _take_load(self._load, idx)
        out.equations = self.equations.take(idx)
        out.theta, out.terms = self.theta[idx], self.terms.take(idx)
        out._V = None if self._V is None else self._V[idx]
        return out

    def put(self, idx: npt.NDArray[np.intp], other: "_State") -> None:
        self.theta[idx] = other.theta
        for mine, theirs in zip(self.terms, other.terms):
            if mine is not None:
                mine[idx] = theirs
        self._V = None


def _take_load(load: Load, idx: npt.NDArray[np.intp]) -> Load:
    """The rows ``idx`` of a batch's loads."""
    return Load(load.tensions[idx], load.gravity[idx], load.friction,
                None if load.tip_force is None else load.tip_force[idx],
                None if load.tip_moment is None else load.tip_moment[idx])


def _line_search(params: RobotParams, load: Load, state: _State, idx: npt.NDArray[np.intp],
                 p: FloatArray, merit: str, max_backtracks: int
                 ) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """Backtrack along p (rows ``idx`` of ``state``); accepted rows are moved in ``state``.

    ``merit`` 'phi' (0.5 |tau|^2, for a Newton step) or 'V' (the potential).
    Returns (accepted, accepted with the full step) over ``idx``.
    """
    th = state.theta[idx]
    room = np.where(p > 0, _LIMIT - th, _LIMIT + th) / np.maximum(np.abs(p), 1e-300)
    alpha = np.minimum(1.0, 0.95 * np.min(room, axis=1))
    tau0 = state.tau[idx]
    phi0 = 0.5 * np.sum(tau0 * tau0, axis=1)
    if merit == "V":
        V0, slope = state.V[idx], np.sum(tau0 * p, axis=1)      # dV/dalpha at 0
    accepted = np.zeros(idx.size, dtype=bool)
    full = np.zeros(idx.size, dtype=bool)
    pending = np.arange(idx.size)
    every = idx.size == state.theta.shape[0]            # idx is every row of state (it is sorted, unique)
    for attempt in range(max_backtracks):
        if pending.size == 0:
            break
        a = alpha[pending]
        rows = idx[pending]
        if attempt == 0 and every:                       # the common case: no copies of the equations
            cand = _State(params, load, th + a[:, None] * p, state.equations)
        else:
            cand = _State(params, _take_load(load, rows), th[pending] + a[:, None] * p[pending],
                          state.equations.take(rows))
        if merit == "phi":
            ok = 0.5 * np.sum(cand.tau * cand.tau, axis=1) <= (1.0 - 1e-4 * a) * phi0[pending]
        else:
            ok = cand.V <= V0[pending] + 1e-4 * a * slope[pending]
        ok &= np.all(np.isfinite(cand.tau), axis=1)
        if attempt == 0 and every and ok.all():          # every row moves: the candidate is the state
            state.theta, state.terms, state._V = cand.theta, cand.terms, None
        else:
            state.put(idx[pending[ok]], cand.take(np.flatnonzero(ok)))
        accepted[pending[ok]] = True
        if attempt == 0:
            full[pending[ok]] = a[ok] == 1.0
        pending = pending[~ok]
        alpha[pending] *= 0.5
    return accepted, full


#: A chord step is tried only after a full step of at most this times sqrt(xtol) [rad] (1e-3 rad for
#: the default 1e-10): chord ~ C step^2. Measured on 20,000 random 12-link samples: every chord step
#: that passed followed a step of at most 5.2e-5 rad (C <= 0.04), and the 1.9 chord solves per sample
#: after longer steps all failed.
_CHORD_STEP = 100.0
#: A Newton step of at most this times sqrt(xtol) [rad] (1e-7 rad for the default) is the last: taken
#: without a line search, it leaves the angles within about C step^2 of the root. Measured on the same
#: 20,000 samples: at most 1e-14 rad from the previous answers (with 1e-6 rad it was 1e-12: C can
#: reach 1). A predicted warm start usually begins there.
_FINAL_STEP = 0.01


def _final_step(xtol: float) -> float:
    """[rad] the longest Newton step that ends a solve (see _FINAL_STEP)."""
    return max(xtol, _FINAL_STEP * math.sqrt(xtol))


def _converged_message(step: float, xtol: float) -> str:
    if step <= xtol:
        return f"next Newton step {step:.3g} rad <= {xtol:g} rad"
    return (f"last Newton step {step:.3g} rad <= {_final_step(xtol):.3g} rad, taken (quadratic convergence "
            f"ends it far within {xtol:g} rad of the root)")

# sample status codes (_MAXED: the compiled iteration ran out of iterations; like _RUNNING once the loop ends)
_RUNNING, _DONE, _STUCK, _DEGENERATE, _MAXED = 0, 1, 2, 3, 4


def solve_newton_batch(params: RobotParams, tensions: npt.ArrayLike, gravity: npt.ArrayLike, *,
                       theta0: npt.ArrayLike | None = None, xtol: float = 1e-10,
                       max_iterations: int = 100, max_backtracks: int = 30,
                       friction: float | None = None, tip_force: npt.ArrayLike | None = None,
                       tip_moment: npt.ArrayLike | None = None, stable_steps: bool = False,
                       stable_search: bool = True) -> BatchSolveResult:
    """Solve many samples at once.

    Each iteration tries the Newton step, backtracked on phi = 0.5 |tau|^2.
    Where that fails (a local minimum of phi that is no root), the step
    p = -(H + lambda I)^-1 tau, with lambda lifting the smallest eigenvalue of
    H above zero, is backtracked on the potential V instead, which descends
    toward a stable equilibrium. Like the paper's solver, Newton's method may
    end on an unstable equilibrium when it starts next to one; the message
    then says so.

    Parameters
    ----------
    params : RobotParams
    tensions : (n_samples, n_cables) [N]
    gravity : (n_samples, 3) [m/s^2] gravity in base_link of each sample.
    theta0 : (n_samples, n_joints) or None
        Warm start; default: the shape without gravity, clipped to 95% of the joint limits.
    xtol : float, default 1e-10
        [rad] converged when the next step, estimated after a full Newton step
        from the same Jacobian, is at most this long; that last step is then
        taken too (Newton's quadratic convergence puts the angles within
        ~1e-15 rad of the root) and the residual is evaluated where it ends.
        A Newton step of at most 0.01 sqrt(xtol) ends the solve too, taken
        without a line search (``_FINAL_STEP``).
    max_iterations : int, default 100
    max_backtracks : int, default 30
        Step halvings per line search.
    friction : float or None
        mu [1/rad] of the cable-friction extension, None = the robot's ``mu`` (see
        :class:`~snake_statics_core.model.loads.Load`); with friction the loads
        have no potential, so the step on V is not available.
    tip_force, tip_moment : (n_samples, 3) or (3,) or None
        [N], [N m] external tip load in base_link on top of the robot's
        constant one. A tip moment, like friction, leaves no potential.
    stable_search : bool, default True
        Where a row ends on an unstable equilibrium, search for a stable one from its start (steps on V);
        it replaces the unstable root where found. A continuation (a fit that follows one branch of
        equilibria from warm starts) turns it off: a jump to another branch would break the fit.
    stable_steps : bool, default False
        With a potential, take the step on V wherever d tau/d theta is not
        positive definite, instead of the Newton step: it descends toward a
        stable equilibrium. Samples that end without an equilibrium are
        solved again from their start this way (seen with a heavy tip load:
        from the no-gravity start the Newton step jumps to the other side and
        stalls in a local minimum of phi, while a stable equilibrium exists).
        Where plain Newton steps converge they are kept, so an unstable
        equilibrium next to the start is still reported as such.

    Returns
    -------
    BatchSolveResult
    """
    T = np.atleast_2d(np.asarray(tensions, dtype=float))
    g = np.atleast_2d(np.asarray(gravity, dtype=float))
    n, nj = T.shape[0], params.n_joints
    F = None if tip_force is None else np.array(np.broadcast_to(np.asarray(tip_force, dtype=float), (n, 3)))
    M = None if tip_moment is None else np.array(np.broadcast_to(np.asarray(tip_moment, dtype=float), (n, 3)))
    load = Load(T, g, params.mu if friction is None else float(friction), F, M)
    F_all, M_all = tip_loads(params, load)
    loaded = np.broadcast_to(np.any(F_all != 0.0, axis=-1) | np.any(M_all != 0.0, axis=-1), (n,))   # (3,) or (n, 3)
    if theta0 is None:    # without gravity the shape may lie beyond the joint limits: start inside
        theta = np.clip(no_gravity_angles(params, T), -0.95 * _LIMIT, 0.95 * _LIMIT)
    else:
        theta = np.array(np.broadcast_to(np.asarray(theta0, dtype=float), (n, nj)))
    start = theta.copy()
    tips = np.full((n, 3), math.nan)                 # the tip point at the returned angles, where converged
    status = np.full(n, _RUNNING)
    iterations = np.zeros(n, dtype=np.int64)
    last_step = np.zeros(n)
    residual = np.full(n, math.nan)
    has_gravity = np.any(g != 0.0, axis=1) & (params.link_mass > 0.0 or params.tip_mass > 0.0)
    status[~has_gravity & ~loaded & ~np.any(T > 0.0, axis=1)] = _DEGENERATE
    active = np.flatnonzero(status == _RUNNING)
    if not (np.abs(theta if active.size == n else theta[active]) < _LIMIT).all():    # (NaN: False)
        raise InputError("theta0 must be finite and inside (-pi/2, pi/2) rad")
    eye = np.eye(nj)
    final_H = None                                 # d tau/d theta at each root, for the stability flag
    positive = np.zeros(n, dtype=bool)             # d tau/d theta was positive definite at the root: stable
    equations = JointEquations(params, T, g, load.friction, F, M)
    conservative = equations.conservative
    if not stable_steps and active.size:           # every row's iteration compiled, in turn (see solve_newton);
        info, theta_c, tips_c, H_c = (equations if active.size == n else equations.take(active)).newton_batch(   # where one needs the batch's other
            theta[active], xtol=xtol, final_step=_final_step(xtol),      # steps it goes on below
            max_iterations=max_iterations, max_backtracks=max_backtracks, limit=_LIMIT)
        code, used = info[:, 0], info[:, 1].astype(np.int64)
        if active.size == n and not code.any():         # every row converged there (the usual case): its arrays
            theta, tips, final_H = theta_c, tips_c, H_c  # are the batch's, not copied row by row
        else:
            final_H = np.zeros((n, nj, nj))
            theta[active[code == 0]], tips[active[code == 0]] = theta_c[code == 0], tips_c[code == 0]
            final_H[active[code == 0]] = H_c[code == 0]
        ok, handed = active[code == 0], code == 2
        iterations[ok], last_step[ok], residual[ok] = used[code == 0], info[code == 0, 3], info[code == 0, 4]
        positive[ok] = info[code == 0, 2] != 0.0
        status[ok] = _DONE
        theta[active[handed]] = theta_c[handed]                     # the iterate it had
        iterations[active[handed]] = used[handed] - 1
        lost = active[code == 1]                                     # no convergence: as the batch's, retried
        iterations[lost], residual[lost], theta[lost] = max_iterations, info[code == 1, 4], theta_c[code == 1]
        status[lost] = _MAXED
        active = active[handed]
    if final_H is None:
        final_H = np.zeros((n, nj, nj))
    if active.size:                                # the rows the compiled iteration handed on (or all, with stable_steps)
        load_a = _take_load(load, active)
        state = _State(params, load_a, theta[active], equations.take(active))
    for _ in range(max_iterations):
        if active.size == 0:
            break
        H = state.jacobian()
        try:
            p = -np.linalg.solve(H, state.tau[..., None])[..., 0]
        except np.linalg.LinAlgError:                                 # a singular H in the batch
            scale = np.max(np.abs(H), axis=(1, 2)) + 1e-300
            p = -np.linalg.solve(H + 1e-12 * scale[:, None, None] * eye, state.tau[..., None])[..., 0]
        iterations[active] += 1
        step = np.max(np.abs(p), axis=1)
        done = step <= _final_step(xtol)                              # at the root once this step is taken
        newton = ~done & np.all(np.isfinite(p), axis=1)
        if stable_steps and conservative:         # not positive definite: the step on V instead
            newton &= ~_unstable_batch(H)
        rows = np.flatnonzero(newton)
        accepted, full = np.zeros(active.size, dtype=bool), np.zeros(active.size, dtype=bool)
        if rows.size:
            accepted[rows], full[rows] = _line_search(params, load_a, state, rows, p[rows], "phi", max_backtracks)
        # After a full step the next Newton step is about H^-1 tau_new with the same H
        # (a chord step): when that is within xtol the iterate is converged. It is worth a solve
        # only after a small step (quadratic convergence: chord ~ step^2; see _CHORD_STEP).
        final = p                                                     # the last step, once done
        chord = np.flatnonzero(full & (step <= _CHORD_STEP * math.sqrt(xtol)))
        if chord.size:
            final = p.copy()
            final[chord] = -np.linalg.solve(H[chord], state.tau[chord][..., None])[..., 0]
            nxt = np.max(np.abs(final[chord]), axis=1)
            done[chord] |= nxt <= xtol
            step[chord] = np.where(nxt <= xtol, nxt, step[chord])
        rescue = np.flatnonzero(~done & ~accepted)
        if rescue.size and conservative:                                       # descend V with a convexified H
            Hr = H[rescue]
            lam_min = np.linalg.eigvalsh(0.5 * (Hr + np.swapaxes(Hr, 1, 2)))[:, 0]
            shift = np.maximum(0.0, 1e-3 * (np.max(np.abs(Hr), axis=(1, 2)) + 1e-300) - lam_min)
            pr = -np.linalg.solve(Hr + shift[:, None, None] * eye, state.tau[rescue][..., None])[..., 0]
            ok, _ = _line_search(params, load_a, state, rescue, pr, "V", max_backtracks)
            accepted[rescue] = ok
        last_step[active] = step
        residual[active] = np.max(np.abs(state.tau), axis=1)
        theta[active] = state.theta
        fin = np.flatnonzero(done)
        if fin.size:                        # take the last (tiny) step too: its cost is one residual
            theta_f = state.theta[fin] + final[fin]
            theta[active[fin]] = theta_f
            eq_f = state.equations.take(fin)
            terms_f = eq_f.residual(theta_f)
            residual[active[fin]] = np.max(np.abs(terms_f.tau), axis=1)
            tips[active[fin]] = terms_f.tip
        status[active[done]] = _DONE
        final_H[active[done]] = H[done]                # curvature at the root, for the stability flag
        status[active[~done & ~accepted]] = _STUCK
        keep = np.flatnonzero(~done & accepted)
        if keep.size < active.size:                     # some rows are done (or stuck): the rest go on
            active, load_a = active[keep], _take_load(load_a, keep)
            state = state.take(keep)
    status[status == _MAXED] = _RUNNING
    unstable = np.zeros(n, dtype=bool)
    fin = np.flatnonzero((status == _DONE) & ~positive)
    if fin.size:
        unstable[fin] = _unstable_batch(final_H[fin]) if conservative else [_unstable(Hf) for Hf in final_H[fin]]
    retried: dict[int, str] = {}
    # No equilibrium found, or an unstable one (a real robot would not rest there): steps on V from the start
    # descend toward a stable equilibrium. Every path that solves (one sample, a batch, the estimator's cold
    # solve) takes this search, so they agree; an unstable root is kept only where no stable one is found.
    shaky = (status == _DONE) & unstable if stable_search else np.zeros(n, dtype=bool)
    retry = np.flatnonzero((status == _STUCK) | (status == _RUNNING) | shaky)
    if not stable_steps and conservative and retry.size:
        again = solve_newton_batch(params, T[retry], g[retry], theta0=start[retry], xtol=xtol,
                                   max_iterations=max_iterations, max_backtracks=max_backtracks,
                                   friction=friction, tip_force=None if F is None else F[retry],
                                   tip_moment=None if M is None else M[retry], stable_steps=True)
        iterations[retry] += again.iterations
        for j in np.flatnonzero(again.converged):
            i = retry[j]
            if status[i] == _DONE and again.unstable[j]:
                continue                                 # no stable one there either: the first root stands
            theta[i], residual[i], status[i], unstable[i] = again.theta[j], again.residual[j], _DONE, again.unstable[j]
            tips[i] = again.tips[j]
            retried[int(i)] = again.messages[j]
    messages = _Messages(status, last_step, unstable, retried, xtol, max_iterations)
    return BatchSolveResult(theta, status == _DONE, iterations, residual, messages, "newton", unstable, tips)


class _Messages(LazyMessages):
    """The per-sample messages of a batch, each formatted when it is read (callers of a large batch
    mostly read those of the samples that failed)."""

    def __init__(self, status: npt.NDArray[np.int_], last_step: FloatArray, unstable: npt.NDArray[np.bool_],
                 retried: dict[int, str], xtol: float, max_iterations: int) -> None:
        self._status, self._step, self._unstable = status, last_step, unstable
        self._retried, self._xtol, self._max_iterations = retried, xtol, max_iterations

    def __len__(self) -> int:
        return len(self._status)

    def _message(self, i: int) -> str:
        if i in self._retried:
            return self._retried[i]
        status = self._status[i]
        if status == _DONE:
            return _converged_message(float(self._step[i]), self._xtol) + (
                "; unstable equilibrium (d tau/d theta has a negative eigenvalue)" if self._unstable[i] else "")
        if status == _STUCK:
            return ("line search failed: neither the residual nor the potential can be reduced; "
                    "no equilibrium found in (-pi/2, pi/2)")
        if status == _DEGENERATE:
            return "no tension, no gravity and no tip load: the shape is undetermined"
        return f"no convergence in {self._max_iterations} iterations: no equilibrium found"


def _unstable_batch(H: FloatArray) -> npt.NDArray[np.bool_]:
    """Which symmetric Jacobians (n, nj, nj) have a negative eigenvalue."""
    Hs = 0.5 * (H + np.swapaxes(H, 1, 2))
    try:                                      # all stable (the usual case): one cheap factorisation
        np.linalg.cholesky(Hs)
        return np.zeros(len(H), dtype=bool)
    except np.linalg.LinAlgError:
        return np.linalg.eigvalsh(Hs)[:, 0] < -1e-9 * (np.max(np.abs(Hs), axis=(1, 2)) + 1e-300)


def is_unstable(H: FloatArray) -> bool:
    """Whether the equilibrium with Jacobian ``H`` (n_joints, n_joints) is unstable."""
    return _unstable(H)


def _unstable(H: FloatArray) -> bool:
    """A negative eigenvalue (real part, for the non-symmetric Jacobian with friction)."""
    if np.allclose(H, H.T, rtol=0.0, atol=1e-14 * (np.max(np.abs(H)) + 1e-300)):
        return bool(_unstable_batch(H[None])[0])
    return bool(np.min(np.linalg.eigvals(H).real) < -1e-9 * (np.max(np.abs(H)) + 1e-300))


def solve_newton(params: RobotParams, load: Load, *, theta0: npt.ArrayLike | None = None,
                 xtol: float = 1e-10, max_iterations: int = 100, max_backtracks: int = 30,
                 terms: bool = True) -> SolveResult:
    """Solve one sample with Newton's method; see :func:`solve_newton_batch`.

    The same iteration as the batched solver, written for one sample: Newton
    steps backtracked on phi, converged when the chord step after a full
    step is within ``xtol`` or a Newton step is within 0.01 sqrt(xtol) (then
    taken), compiled in one call with the model's equations
    (:func:`~snake_statics_core.model.equations.newton_sample`). Where the
    residual stalls or the Jacobian is singular, the batched solver (with its
    step on the potential, and its retry with ``stable_steps``) carries on
    from the current iterate. ``terms`` False leaves the result's ``terms``
    (and so its ``frames``) None where they are not needed: its ``shape``
    holds the backbone and its orientations either way.

    Examples
    --------
    >>> from snake_statics_core.model.loads import make_load
    >>> p = RobotParams(n_links=6, link_length=0.012, contact_radius=0.006,
    ...                 cable_radius=0.0035, orientation_angle=0.0, link_mass=7.86 * 0.851e-3)
    >>> res = solve_newton(p, make_load(p, [0.0, 2.4, 0.0, 5.1]))
    >>> round(math.degrees(res.theta[0]), 2), res.converged        # Table 1, steel G-M
    (50.44, True)
    """
    T = np.asarray(load.tensions, dtype=float)
    g = np.asarray(load.gravity, dtype=float)
    F, M = load.tip_force, load.tip_moment
    if not max(T.tolist(), default=0.0) > 0.0:         # no tension: degenerate without gravity or a tip load?
        has_gravity = bool(g.any()) and (params.link_mass > 0.0 or params.tip_mass > 0.0)
        F_all, M_all = tip_loads(params, load)
        if not has_gravity and not F_all.any() and not M_all.any():    # degenerate: the batched solver says why
            return _batch_single(params, load, None, max_iterations, 0, xtol, max_backtracks)
    # the start: theta0 (checked inside (-pi/2, pi/2) by the compiled solve), or None, the shape without
    # gravity clipped to +-0.95 pi/2, which the compiled solve forms from the equations' sums (as the batch does)
    start = None if theta0 is None else np.asarray(theta0, dtype=float).reshape(params.n_joints)
    sol = newton_sample(params, T, g, load.friction, F, M, start, xtol=xtol,
                        final_step=_FINAL_STEPS.get(xtol) or _final_step(xtol), max_iterations=max_iterations,
                        max_backtracks=max_backtracks, limit=_LIMIT)
    status, it, positive = sol.status, sol.iterations, sol.positive
    if status == 2:                                    # singular, not finite or no descent: the batched solver
        return _batch_single(params, load, sol.theta, max_iterations - it + 1, it - 1, xtol, max_backtracks)
    if status == 1:                                    # the batched solver's other steps may still find it:
        return _batch_single(params, load, start, max_iterations, 0, xtol, max_backtracks)   # as the batch
    unstable = False
    if not positive:                                   # a Cholesky factor exists only for a positive definite H
        H = sol.jacobian()
        unstable = bool(_unstable_batch(H[None])[0]) if sol.conservative else _unstable(H)
    if unstable and sol.conservative:                 # the search for a stable one, as in the batch
        stable = solve_newton_batch(params, T[None, :], g[None, :], theta0=None if start is None else start[None, :],
                                    xtol=xtol,
                                    max_iterations=max_iterations, max_backtracks=max_backtracks,
                                    friction=load.friction, tip_force=None if F is None else F[None, :],
                                    tip_moment=None if M is None else M[None, :], stable_steps=True).sample(0)
        if stable.converged and not stable.unstable:
            return SolveResult(stable.theta, True, it + stable.iterations, stable.residual, stable.message,
                               "newton", False)
    return _converged(sol, xtol, unstable, terms)


def _converged(sol: SampleSolution, xtol: float, unstable: bool, terms: bool) -> SolveResult:
    """The result of a single solve that converged (its message formed when read)."""
    return SolveResult(sol.theta, True, sol.iterations, sol.residual,
                       functools.partial(_single_message, sol.step, xtol, unstable), "newton", unstable,
                       sol.jacobian(), sol.terms if terms else None, sol.shape())


class NewtonSampler:
    """:func:`solve_newton` of one robot and its settings, sample after sample (the live node's, every
    message): the robot's constants looked up once (:class:`~snake_statics_core.model.equations.SampleNewton`).

    :meth:`first` is the compiled solve alone, for the usual sample: its answer where it converged at once
    to a stable equilibrium (H positive definite), else None, where :func:`solve_newton` (its other steps)
    is the answer; :meth:`result` is then what :func:`solve_newton` returns for it.
    """

    __slots__ = ("params", "xtol", "_sample")

    def __init__(self, params: RobotParams, *, xtol: float = 1e-10, max_iterations: int = 100,
                 max_backtracks: int = 30) -> None:
        self.params, self.xtol = params, xtol
        self._sample = SampleNewton(params, params.mu, xtol=xtol,
                                    final_step=_FINAL_STEPS.get(xtol) or _final_step(xtol),
                                    max_iterations=max_iterations, max_backtracks=max_backtracks, limit=_LIMIT)

    def first(self, tensions: FloatArray, gravity: FloatArray) -> SampleSolution | None:
        """The compiled solve of one sample (tensions (n_cables,) [N], calibrated; gravity (3,)
        [m/s^2] in base_link; the robot's cable friction and tip loads) from the cold start, where it
        converged to a stable equilibrium; None otherwise, and where no tension is > 0 (:func:`solve_newton`
        may then take the batched solver's way at once)."""
        if not max(tensions.tolist(), default=0.0) > 0.0:
            return None
        sol = self._sample.solve(tensions, gravity)
        return sol if sol.status == 0 and sol.positive else None

    def result(self, sol: SampleSolution, *, terms: bool = True) -> SolveResult:
        """:func:`solve_newton`'s result of a sample :meth:`first` solved."""
        return _converged(sol, self.xtol, False, terms)


#: _final_step of the default xtol (a single solve's, on every message of the node)
_FINAL_STEPS = {1e-10: _final_step(1e-10)}


def _batch_single(params: RobotParams, load: Load, start: FloatArray | None, iterations: int, used: int,
                  xtol: float, max_backtracks: int) -> SolveResult:
    """One sample's solve continued by the batched solver, from ``start`` (None: the cold start), with
    ``iterations`` left and ``used`` already spent."""
    T = np.asarray(load.tensions, dtype=float)[None, :]
    g = np.asarray(load.gravity, dtype=float)[None, :]
    F, M = load.tip_force, load.tip_moment
    res = solve_newton_batch(params, T, g, theta0=None if start is None else start[None, :], xtol=xtol,
                             max_iterations=iterations, max_backtracks=max_backtracks, friction=load.friction,
                             tip_force=None if F is None else F[None, :],
                             tip_moment=None if M is None else M[None, :]).sample(0)
    return SolveResult(res.theta, res.converged, res.iterations + used, res.residual, res.message, res.solver,
                       res.unstable)


def _single_message(step: float, xtol: float, unstable: bool) -> str:
    """A converged single solve's message (formed when read)."""
    msg = _converged_message(step, xtol)
    return msg + "; unstable equilibrium (d tau/d theta has a negative eigenvalue)" if unstable else msg
