"""Coulomb friction in the rolling joints: equilibria that depend on the path (hysteresis).

Notation:

==============  ===================================================  ========
symbol          name                                                 unit
==============  ===================================================  ========
tau_c           Coulomb friction torque of every rolling joint        N m
tau(theta)      joint residual of the frictionless model (dV/dtheta)  N m
theta_prev      the previous sample's state                          rad
x               theta - theta_prev, the step                         rad
F(x)            V(theta_prev + x) + tau_c sum_j |x_j|                 J
e_j             the band's violation at joint j (below)              N m
gamma           step length of the proximal step                     rad/(N m)
==============  ===================================================  ========

The samples of a history are one quasi-static motion: the first starts at
rest at the frictionless equilibrium of its inputs (:func:`history_step`
without a previous state); each later one is reached from the previous
state in one incremental step,

    theta_k = argmin V(theta; loads_k) + tau_c sum_j |theta_j - theta_{k-1,j}|,

that is (the force balance with the friction band, which holds without a
potential too: cable friction, a tip moment) 0 in tau(theta) + tau_c
d|x|: a moving joint j (x_j != 0) has tau_j + tau_c sign(x_j) = 0, a
stuck joint keeps theta_prev_j and |tau_j| <= tau_c. The step is solved
when every joint's violation e_j (|tau_j + tau_c sign(x_j)| moving,
max(|tau_j| - tau_c, 0) stuck) is within ``rtol`` times the load's
torque scale (:func:`~snake_statics_core.model.loads.torque_scale`).

The method (:func:`incremental_step`), which cannot cycle:

- With a potential: a descent on F from x = 0. Each iteration forms the
  proximal-gradient point x+ = clip(shrink(x - gamma tau, gamma tau_c)) in
  the joints' range, whose decrease of F is at least sure = |x+ - x|^2 /
  (2 gamma) once F lies under its quadratic model, and takes the Newton
  step on the joints x+ moves (their balance with the signs x+ gives, the
  stuck ones back at theta_prev, the reduced Hessian made positive
  definite, a joint that would cross theta_prev stopped there) where it
  lowers F by at least sure, else x+ itself with gamma halved until the
  model holds. F falls by more than its own rounding at every iteration and
  is bounded below on the range, so no state comes back (the active set
  cannot cycle) and the descent ends: solved, at a minimum of F on the
  joints' limit (none reached: the robot falls to its joint stops), or so
  close to a minimum that F's decrease is rounding, from where the Newton
  iteration below finishes.
- Without a potential, and to finish: semismooth Newton on the natural
  residual r(x) = (x - shrink(x - gamma tau, gamma tau_c)) / gamma (zero
  exactly at a solution): the joints with |x_j - gamma tau_j| > gamma tau_c
  move with that sign, the others go back to theta_prev; backtracked on
  |r|^2. Where no step cut at most ``NEWTON_BACKTRACKS`` times lowers |r|
  (a fold of the moving joints' balance: there an active set that follows
  Newton's answers cycles), ``FLOW_STEPS`` steps of the damped motion with
  friction (the proximal step at the fixed gamma = 1/|H(theta_prev)|_F) move
  on, twice as many after each such stall; at most ``max_iterations`` steps.

The result's :class:`~snake_statics_core.solvers.result.SolveStatus` tells
a state (CONVERGED) from none reached (NO_EQUILIBRIUM: at a minimum of F on
the joints' limit +-pi/2, or, without a potential, the iteration stopped
there) and from a step that did not settle (FAILED: an equilibrium may
exist; benchmarks/joint_friction.py counts them).

Stability of a state held by friction: a joint strictly inside its band
is held by it (a small motion costs tau_c - |tau_j| > 0 to first order);
the joints at the band's edge (|tau_j| >= tau_c - tol, every joint that
moved among them) can move at no first-order cost, so their reduced d
tau/d theta must have no eigenvalue with a negative real part (positive
definite with a potential). The state is flagged unstable otherwise. The
rule reads the state and its load only, so the same state under the same
load gets the same flag in every row of a history, the first (at rest, no
joint at the edge unless tau_c is within tol of 0) included; with tau_c = 0
every joint is at the edge: the frictionless rule.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..model.equations import JointEquations, JointTerms
from ..model.loads import Load, potential_energy, tip_loads, torque_scale
from ..model.params import RobotParams
from .newton import is_unstable
from .options import DEFAULT_OPTIONS, SolverOptions, SolveStatus
from .result import SolveResult

__all__ = ["incremental_step", "history_step", "band_violation", "held_unstable"]

FloatArray = npt.NDArray[np.float64]

_LIMIT = np.pi / 2                   # the joints' range (-pi/2, pi/2), as the frictionless solvers'
_EPS = np.finfo(float).eps
#: [-] the band's tolerance, relative to the load's torque scale: every joint's violation e_j within it
RTOL = 1e-12
#: flow steps after the first stall of the semismooth Newton (near a fold of the moving joints' balance)
FLOW_STEPS = 8
#: halvings of a semismooth Newton step before it counts as stalled (a step cut below 1/64 creeps along a fold)
NEWTON_BACKTRACKS = 7
#: halvings of the descent's Newton step before the proximal point is taken instead
CANDIDATE_BACKTRACKS = 4


def band_violation(x: FloatArray, tau: FloatArray, tau_c: float) -> FloatArray:
    """e (n_joints,) [N m]: how far each joint is from the friction band's balance at the step ``x`` [rad]
    with torques ``tau`` [N m]: |tau_j + tau_c sign(x_j)| where it moved, max(|tau_j| - tau_c, 0) where not.

    Examples
    --------
    >>> band_violation(np.array([0.0, 0.0, 0.1]), np.array([0.5e-3, 3e-3, -2e-3]), 2e-3).tolist()
    [0.0, 0.001, 0.0]
    """
    return np.where(x != 0.0, np.abs(tau + tau_c * np.sign(x)), np.maximum(np.abs(tau) - tau_c, 0.0))


def held_unstable(jacobian: FloatArray, x: FloatArray, tau: FloatArray, tau_c: float, tol: float) -> bool:
    """Whether a state held by joint friction is unstable (module notes): the joints at the band's edge
    (``x`` != 0, or |tau_j| >= ``tau_c`` - ``tol``) have a reduced ``jacobian`` (n_joints, n_joints) [N m/rad]
    with an eigenvalue of negative real part.

    Examples
    --------
    >>> H = np.diag([1.0, -1.0])                       # joint 2 alone would fall
    >>> held_unstable(H, np.zeros(2), np.zeros(2), 2e-3, 1e-12)     # at rest, both held by the band
    False
    >>> held_unstable(H, np.array([0.0, 0.1]), np.array([0.0, -2e-3]), 2e-3, 1e-12)   # joint 2 moved
    True
    """
    edge = (x != 0.0) | (np.abs(tau) >= tau_c - tol)
    if not edge.any():
        return False
    H = jacobian[np.ix_(edge, edge)]
    try:                                  # a positive definite symmetric part: every eigenvalue's real part > 0
        np.linalg.cholesky(0.5 * (H + H.T))
        return False
    except np.linalg.LinAlgError:
        return is_unstable(H)


def _shrink(z: FloatArray, t: float) -> FloatArray:
    """The proximal map of t |.|: sign(z) max(|z| - t, 0) (exactly 0 inside the band)."""
    return np.sign(z) * np.maximum(np.abs(z) - t, 0.0)


def _natural(x: FloatArray, tau: FloatArray, gamma: float, tau_c: float) -> FloatArray:
    """The natural residual r(x) [N m] (module notes), zero exactly at a solution."""
    return (x - _shrink(x - gamma * tau, gamma * tau_c)) / gamma


class _Step:
    """One incremental step's problem and its bookkeeping (private to :func:`incremental_step`)."""

    def __init__(self, params: RobotParams, load: Load, prev: FloatArray, tau_c: float, tol: float) -> None:
        self.params, self.load, self.prev, self.tau_c, self.tol = params, load, prev, tau_c, tol
        self.eq = JointEquations.from_load(params, load)
        self.lo, self.hi = -_LIMIT - prev, _LIMIT - prev           # the range of x
        self.potential = not load.friction and not np.any(tip_loads(params, load)[1])
        self.iterations = 0

    def F(self, x: FloatArray) -> float:
        """F(x) [J] (with a potential only)."""
        return float(potential_energy(self.params, self.load, self.prev + x)) + self.tau_c * float(np.abs(x).sum())

    def at_limit(self, x: FloatArray) -> bool:
        return bool(np.any((x <= self.lo) | (x >= self.hi)))

    def solved(self, x: FloatArray, tau: FloatArray) -> bool:
        return float(band_violation(x, tau, self.tau_c).max(initial=0.0)) <= self.tol

    def prox(self, x: FloatArray, tau: FloatArray, gamma: float) -> FloatArray:
        """The proximal-gradient step from ``x`` (exact zeros where a joint sticks), in the joints' range."""
        return np.clip(_shrink(x - gamma * tau, gamma * self.tau_c), self.lo, self.hi)

    def descend(self, x: FloatArray, terms: JointTerms, gamma: float, max_iterations: int, max_backtracks: int
                ) -> tuple[FloatArray, SolveStatus | None]:
        """The descent on F from ``x`` with its ``terms`` (module notes): (x, CONVERGED) solved,
        (x, NO_EQUILIBRIUM) at a minimum of F on the joints' limit, (x, None) where the semismooth Newton is
        to finish.

        Every iteration lowers F by at least sure = |x+ - x|^2 / (2 gamma), x+ the proximal point: the
        Newton step where it does so (tried first: F once), else x+ with gamma halved until F lies under its
        model (which then guarantees it). It stops where sure is within F's own rounding.
        """
        tau_c = self.tau_c
        Fx = self.F(x)
        resolution = 64.0 * _EPS * (abs(Fx) + torque_scale(self.params, self.load))   # [J] F's own rounding
        for _ in range(max_iterations):
            tau = terms.tau
            if self.solved(x, tau):
                return x, SolveStatus.CONVERGED
            self.iterations += 1
            xp = self.prox(x, tau, gamma)
            dx = xp - x
            sure = float(dx @ dx) / (2.0 * gamma)            # [J]
            if sure <= resolution:                           # stationary to within F's rounding
                return x, (SolveStatus.AT_LIMIT if self.at_limit(x) else None)
            H = self.eq.jacobian(terms, self.prev + x)
            step = self._newton(x, tau, 0.5 * (H + H.T), xp, Fx - sure)
            if step is None:                                 # the proximal point, gamma backtracked
                for _ in range(max_backtracks):
                    Fp = self.F(xp)
                    if Fp <= Fx + float(tau @ dx) + tau_c * float(np.abs(xp).sum() - np.abs(x).sum()) + sure:
                        break
                    gamma *= 0.5
                    xp = self.prox(x, tau, gamma)
                    dx = xp - x
                    sure = float(dx @ dx) / (2.0 * gamma)
                    if sure <= resolution:
                        return x, (SolveStatus.AT_LIMIT if self.at_limit(x) else None)
                else:
                    return x, None                           # (F's model never held: rounding; Newton finishes)
                step = xp, Fp
            decrease = Fx - step[1]
            x, Fx = step
            if decrease <= resolution:
                return x, (SolveStatus.AT_LIMIT if self.at_limit(x) else None)
            terms = self.eq.residual(self.prev + x)
        return x, None

    def _newton(self, x: FloatArray, tau: FloatArray, H: FloatArray, xp: FloatArray, bound: float
                ) -> tuple[FloatArray, float] | None:
        """The Newton step on the joints the proximal point ``xp`` moves inside the range (those it stops
        go back to theta_prev, those it puts on the limit go there), (x, F) where F <= ``bound`` at a step
        cut at most CANDIDATE_BACKTRACKS times, else None."""
        fixed = (xp == 0.0) | (xp <= self.lo) | (xp >= self.hi)
        free = ~fixed
        if not free.any():
            return None
        sign = np.sign(xp)
        d = np.where(fixed, xp - x, 0.0)                   # stuck: back to theta_prev; on the limit: there
        g = tau[free] + self.tau_c * sign[free] + H[np.ix_(free, fixed)] @ d[fixed]
        B = H[np.ix_(free, free)]
        try:                                                # positive definite (the usual case)
            C = np.linalg.cholesky(B)
            d[free] = -np.linalg.solve(C.T, np.linalg.solve(C, g))
        except np.linalg.LinAlgError:                       # made positive definite: |eigenvalues|
            w, V = np.linalg.eigh(B)
            w = np.maximum(np.abs(w), 1e-10 * max(float(np.abs(w).max()), 1e-300))
            d[free] = -(V @ ((V.T @ g) / w))
        alpha = 1.0
        for _ in range(CANDIDATE_BACKTRACKS):
            xn = x + alpha * d
            if alpha == 1.0:
                xn[fixed] = xp[fixed]                        # (exactly theta_prev, exactly the limit)
            xn[free & (xn * sign < 0.0)] = 0.0               # a joint that would cross theta_prev stops there
            xn = np.clip(xn, self.lo, self.hi)
            Fn = self.F(xn)
            if Fn <= bound:
                return xn, Fn
            alpha *= 0.5
        return None

    def newton(self, x: FloatArray, terms: JointTerms, gamma: float, max_iterations: int
               ) -> tuple[FloatArray, SolveStatus, str]:
        """Semismooth Newton on the natural residual from ``x`` with its ``terms``, the flow where it stalls
        (module notes): (x, status, why)."""
        tau_c = self.tau_c
        flow, stalls = 0, 0                                  # flow steps left to take, Newton's stalls so far
        for _ in range(max_iterations):
            tau = terms.tau
            if self.solved(x, tau):
                return x, SolveStatus.CONVERGED, ""
            self.iterations += 1
            if flow:                                         # a step of the damped motion with friction
                x = self.prox(x, tau, gamma)
                flow -= 1
                terms = self.eq.residual(self.prev + x)
                continue
            r = _natural(x, tau, gamma, tau_c)
            z = x - gamma * tau
            moving = np.abs(z) > gamma * tau_c
            stuck = ~moving
            H = self.eq.jacobian(terms, self.prev + x)
            d = np.where(stuck, -x, 0.0)
            rhs = -(tau[moving] + tau_c * np.sign(z[moving])) - H[np.ix_(moving, stuck)] @ d[stuck]
            try:
                d[moving] = np.linalg.solve(H[np.ix_(moving, moving)], rhs)
            except np.linalg.LinAlgError:
                d[:] = np.nan
            phi, alpha = float(r @ r), 1.0
            for _ in range(NEWTON_BACKTRACKS if np.all(np.isfinite(d)) else 0):
                xn = x + alpha * d
                xn[stuck] = (1.0 - alpha) * x[stuck]
                xn = np.clip(xn, self.lo, self.hi)
                tn = self.eq.residual(self.prev + xn)
                rn = _natural(xn, tn.tau, gamma, tau_c)
                if float(rn @ rn) <= (1.0 - 1e-4 * alpha) * phi:
                    x, terms = xn, tn
                    break
                alpha *= 0.5
            else:                                            # no Newton step lowers |r|: the flow moves on,
                flow = FLOW_STEPS << stalls                      # twice as long as the time before
                stalls += 1
        if self.solved(x, terms.tau):
            return x, SolveStatus.CONVERGED, ""
        return x, self._stopped(x), f"no convergence in {max_iterations} iterations"

    def _stopped(self, x: FloatArray) -> SolveStatus:
        """A step that ended without a state: none reached where the joints are at their limit."""
        return SolveStatus.AT_LIMIT if self.at_limit(x) else SolveStatus.FAILED


def _checked(params: RobotParams, theta_prev: npt.ArrayLike, tau_c: float) -> tuple[FloatArray, float]:
    prev = np.array(theta_prev, dtype=float)
    if prev.shape != (params.n_joints,):
        raise InputError(f"theta_prev must have {params.n_joints} angles, got shape {prev.shape}")
    if not np.all(np.abs(prev) < _LIMIT):                     # (NaN: refused)
        raise InputError(f"theta_prev must be finite and inside (-pi/2, pi/2) rad, got {prev.tolist()}")
    tau_c = float(tau_c)
    if not (np.isfinite(tau_c) and tau_c >= 0.0):
        raise InputError(f"tau_c must be a finite friction torque >= 0 N m, got {tau_c!r}")
    return prev, tau_c


def incremental_step(params: RobotParams, load: Load, theta_prev: npt.ArrayLike, tau_c: float, *,
                     rtol: float = RTOL, max_iterations: int = 200, max_backtracks: int = 40) -> SolveResult:
    """The state reached from ``theta_prev`` (n_joints,) [rad] under ``load`` with friction ``tau_c`` [N m].

    The module notes give the problem, the method and the stability flag. ``rtol`` [-]: every joint's
    band violation e_j within ``rtol`` times the load's torque scale; ``max_iterations`` per phase (the
    descent, the semismooth Newton); ``max_backtracks``: halvings of gamma for the proximal step. The
    result's ``residual`` is max e_j [N m], ``iterations`` counts both phases' steps, ``jacobian`` and
    ``terms`` are the frictionless model's at the state (its ``unstable`` flag: the joints at the band's
    edge), ``status`` tells NO_EQUILIBRIUM from FAILED. ``tau_c`` = 0 is a descent to a minimum of V (with
    a potential; without, Newton) from ``theta_prev``.

    Examples
    --------
    >>> from snake_statics_core.model.loads import make_load
    >>> from snake_statics_core.solvers import solve
    >>> p = RobotParams(n_links=12, link_length=0.012, contact_radius=0.02, cable_radius=0.0075,
    ...                 orientation_angle=np.pi / 2, link_mass=0.0038, base_offset=0.013, tip_offset=0.005)
    >>> prev = solve(p, make_load(p, [0.98, 0.98, 0.98, 1.96])).theta
    >>> res = incremental_step(p, make_load(p, [0.98, 0.98, 0.98, 2.6]), prev, 2e-3)
    >>> res.status.name, res.message
    ('CONVERGED', 'converged: 4 of 11 joints moved')
    """
    prev, tau_c = _checked(params, theta_prev, tau_c)
    tol = rtol * torque_scale(params, load)
    step = _Step(params, load, prev, tau_c, tol)
    x = np.zeros_like(prev)
    terms = step.eq.residual(prev)
    status, why = (SolveStatus.CONVERGED, "") if step.solved(x, terms.tau) else (None, "")   # (all held)
    if status is None:
        H0 = step.eq.jacobian(terms, prev)
        gamma = 1.0 / max(float(np.sqrt(np.sum(H0 * H0))), 1e-300)     # [rad/(N m)] 1/|H| (Frobenius)
        if step.potential:
            x, status = step.descend(x, terms, gamma, max_iterations, max_backtracks)
            terms = step.eq.residual(prev + x)
        if status is None:
            x, status, why = step.newton(x, terms, gamma, max_iterations)
            terms = step.eq.residual(prev + x)
    theta = prev + x
    residual = float(band_violation(x, terms.tau, tau_c).max(initial=0.0))
    if status is not SolveStatus.CONVERGED:
        limit = np.flatnonzero((x <= step.lo) | (x >= step.hi)) + 1
        message = (f"no equilibrium reached from the previous state: joint(s) {', '.join(map(str, limit))} at the "
                   "limit +-pi/2" if status is SolveStatus.AT_LIMIT else
                   f"the joint-friction step did not settle ({why}): a solver failure, not a missing equilibrium")
        return SolveResult(theta, False, step.iterations, residual, message, "joint_friction", status=status)
    H = step.eq.jacobian(terms, theta)
    unstable = held_unstable(H, x, terms.tau, tau_c, tol)
    message = f"converged: {int(np.count_nonzero(x))} of {prev.size} joints moved" + \
        ("; unstable (the joints at the band's edge: d tau/d theta has a negative eigenvalue)" if unstable else "")
    return SolveResult(theta, True, step.iterations, residual, message, "joint_friction", unstable, H, terms)


def history_step(params: RobotParams, load: Load, theta_prev: npt.ArrayLike | None, tau_c: float,
                 options: SolverOptions = DEFAULT_OPTIONS) -> SolveResult:
    """One sample of a history under joint friction ``tau_c`` [N m]: from ``theta_prev`` (n_joints,) [rad]
    by :func:`incremental_step`; without a previous state (None) at rest at the frictionless equilibrium
    (:func:`~snake_statics_core.solvers.solve`, ``options`` to it), flagged unstable by the same rule as
    every later state (module notes: at rest, a joint is held unless its torque is at the band's edge)."""
    from . import solve
    if theta_prev is not None:
        return incremental_step(params, load, theta_prev, tau_c)
    res = solve(params, load, options)
    if not res.converged or tau_c <= 0.0:
        return res
    terms = res.terms
    if terms is None:
        terms = JointEquations.from_load(params, load).residual(res.theta)
    H = res.jacobian if res.jacobian is not None else \
        JointEquations.from_load(params, load).jacobian(terms, res.theta)
    unstable = held_unstable(H, np.zeros_like(res.theta), terms.tau, tau_c, RTOL * torque_scale(params, load))
    if unstable == res.unstable:
        return res
    message = res.message + ("; held by joint friction" if res.unstable else
                             "; unstable under joint friction (the joints at the band's edge)")
    return SolveResult(res.theta, True, res.iterations, res.residual, message, res.solver, unstable, H, terms,
                       res.shape, res.status)

