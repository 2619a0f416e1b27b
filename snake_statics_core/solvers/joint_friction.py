"""Coulomb friction in the rolling joints: equilibria that depend on the path (hysteresis).

Notation:

==============  ===============================================  ======
symbol          name                                             unit
==============  ===============================================  ======
tau_c           Coulomb friction torque of every rolling joint    N m
tau(theta)      joint residual of the frictionless model (dV/dt)  N m
theta_prev      the previous sample's state                      rad
==============  ===============================================  ======

The samples of a history are one quasi-static motion: the first starts at
rest at the frictionless equilibrium of its inputs; each later one is
reached from the previous state in one incremental step,

    theta_k = argmin V(theta; loads_k) + tau_c sum_j |theta_j - theta_{k-1,j}|,

that is (the force balance with the friction band, which holds without a
potential too: cable friction, a tip moment): a moving joint j has
tau_j + tau_c s_j = 0 with s_j = sign(theta_j - theta_prev_j), a stuck
joint keeps theta_prev_j and |tau_j| <= tau_c. :func:`incremental_step`
finds that state by an active set: joints whose torque exceeds the band
move (Newton on the moving joints' balance), a moving joint that would turn
back sticks, a stuck joint whose torque leaves the band moves, until
nothing changes.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..model.equations import JointEquations
from ..model.loads import Load
from ..model.params import RobotParams
from .result import SolveResult, SolveStatus

__all__ = ["incremental_step", "solve_history"]

FloatArray = npt.NDArray[np.float64]

_LIMIT = 0.98 * np.pi / 2


def incremental_step(params: RobotParams, load: Load, theta_prev: npt.ArrayLike, tau_c: float, *,
                     xtol: float = 1e-12, max_iterations: int = 100) -> SolveResult:
    """The state reached from ``theta_prev`` [rad] under ``load`` with friction ``tau_c`` [N m] (module notes).

    ``tau_c`` = 0 is the frictionless Newton step from ``theta_prev``; the result's ``iterations`` counts
    Newton steps over every active set tried.
    """
    eq = JointEquations.from_load(params, load)
    prev = np.array(theta_prev, dtype=float)
    theta = prev.copy()
    nj = prev.size
    terms = eq.residual(theta)
    moving = np.abs(terms.tau) > tau_c
    sign = -np.sign(terms.tau)                       # a joint moves against its torque
    steps = 0
    for _ in range(4 * nj + 8):                      # active sets tried
        for _ in range(max_iterations):
            if not moving.any():
                break
            terms = eq.residual(theta)
            r = terms.tau[moving] + tau_c * sign[moving]
            H = eq.jacobian(terms, theta)[np.ix_(moving, moving)]
            try:
                step = -np.linalg.solve(H, r)
            except np.linalg.LinAlgError:
                return SolveResult(theta, False, steps, float(np.max(np.abs(r))), "singular Jacobian of the moving "
                                   "joints", "newton", False, status=SolveStatus.FAILED)
            alpha, phi0 = 1.0, float(r @ r)
            for _ in range(40):                      # backtracking on the moving joints' balance
                cand = theta.copy()
                cand[moving] += alpha * step
                if np.all(np.abs(cand) < _LIMIT):
                    rc = eq.residual(cand).tau[moving] + tau_c * sign[moving]
                    if float(rc @ rc) <= (1.0 - 1e-4 * alpha) * phi0 or alpha * np.max(np.abs(step)) <= xtol:
                        break
                alpha *= 0.5
            theta = cand
            steps += 1
            if alpha * np.max(np.abs(step)) <= xtol:
                break
        d = theta - prev
        back = moving & (d * sign <= 0.0)            # it would turn back: it sticks where it was
        if back.any():
            theta[back], moving[back] = prev[back], False
            continue
        tau = eq.residual(theta).tau
        excess = np.where(moving, 0.0, np.abs(tau) - tau_c)
        worst = int(np.argmax(excess))
        if excess[worst] > 1e-12 * max(1.0, tau_c):  # a stuck joint the band cannot hold: it moves
            moving[worst], sign[worst] = True, -np.sign(tau[worst])
            continue
        residual = float(np.max(np.abs(np.where(moving, tau + tau_c * sign, 0.0)))) if nj else 0.0
        return SolveResult(theta, True, steps, residual, f"converged: {int(moving.sum())} of {nj} joints moved",
                           "newton", False)
    return SolveResult(theta, False, steps, float("nan"), "the active set did not settle", "newton", False,
                       status=SolveStatus.FAILED)


def solve_history(params: RobotParams, loads: list[Load], tau_c: float, *, start: npt.ArrayLike | None = None,
                  **options: object) -> list[SolveResult]:
    """The states of a quasi-static history under joint friction ``tau_c`` [N m], in order: the first at rest
    at its frictionless equilibrium (or reached from ``start``, the state before it), each later one from
    the one before (:func:`incremental_step`). After a sample without a state the next starts at rest again."""
    from . import solve
    out: list[SolveResult] = []
    prev = None if start is None else np.asarray(start, dtype=float)
    for load in loads:
        res = solve(params, load, **options) if prev is None else incremental_step(params, load, prev, tau_c)
        out.append(res)
        prev = res.theta if res.converged else None
    return out
