"""The equilibrium solvers: ``newton`` (default; Newton's method on all joints at once, compiled, for one
sample or a batch) and ``gauss_seidel`` (the paper's Algorithm 4), chosen and set by one options type.

Modules: ``options`` (:class:`SolverOptions`, the statuses), ``newton`` (the wrapper of the engine's
iteration), ``gauss_seidel`` (the paper's solver), ``joint_friction`` (the incremental step of a history with
Coulomb friction in the joints), ``result`` (:class:`SolveResult`, :class:`BatchSolveResult`). This module
dispatches by name: :func:`solve` (one sample), :func:`solve_batch` (rows), :func:`solve_sequence` (rows in
their order: a history where the joints have friction; :class:`SequenceSolver` is it resolved once for one
robot and options, what the estimator holds). Every solver takes its settings as one
:class:`SolverOptions` and reports a :class:`SolveStatus`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..model.params import RobotParams
from ..model.loads import Load
from .gauss_seidel import DEFAULT_TOLERANCE, solve_gauss_seidel
from .joint_friction import history_step, incremental_step
from .newton import (BATCH_BYTES, BATCH_ROWS, NewtonBatch, batch_rows, is_unstable, per_row, solve_newton,
                     solve_newton_batch)
from .options import DEFAULT_OPTIONS, DEFAULT_SOLVER, SOLVERS, SolverOptions, SolveStatus
from .result import BatchSolveResult, SolveResult

FloatArray = npt.NDArray[np.float64]

__all__ = [
    "SOLVERS",
    "DEFAULT_SOLVER",
    "DEFAULT_OPTIONS",
    "DEFAULT_TOLERANCE",
    "SolverOptions",
    "SolveStatus",
    "solve",
    "solve_batch",
    "solve_sequence",
    "SequenceSolver",
    "HistoryState",
    "solve_gauss_seidel",
    "solve_newton",
    "solve_newton_batch",
    "NewtonBatch",
    "is_unstable",
    "incremental_step",
    "history_step",
    "SolveResult",
    "BatchSolveResult",
    "BATCH_ROWS",
    "BATCH_BYTES",
    "batch_rows",
]


def solve(params: RobotParams, load: Load, options: SolverOptions = DEFAULT_OPTIONS, *,
          theta0: npt.ArrayLike | None = None) -> SolveResult:
    """Solve one sample with the solver ``options`` name, from ``theta0`` (n_joints,) [rad] or its default
    start."""
    if options.solver == "newton":
        return solve_newton(params, load, options, theta0=theta0)
    return solve_gauss_seidel(params, load, options, theta0=theta0)


def solve_batch(params: RobotParams, tensions: npt.ArrayLike, gravity: npt.ArrayLike,
                options: SolverOptions = DEFAULT_OPTIONS, *, theta0: npt.ArrayLike | None = None,
                friction: float | None = None, tip_force: npt.ArrayLike | None = None,
                tip_moment: npt.ArrayLike | None = None) -> BatchSolveResult:
    """Solve many samples (rows): tensions (n, n_cables) [N], gravity (n, 3) [m/s^2].

    The tensions are those the cables carry (calibrated: see
    :func:`~snake_statics_core.model.loads.batch_inputs`). ``friction`` is mu
    [1/rad] of the cable-friction extension (None = the robot's ``mu``);
    ``tip_force`` (n, 3) [N] and ``tip_moment`` (n, 3) [N m] are external tip
    loads in base_link on top of the robot's constant ones (None = none).
    """
    if options.solver == "newton":
        return NewtonBatch(params, options, friction)(tensions, gravity, theta0, tip_force, tip_moment)
    T = np.atleast_2d(np.asarray(tensions, dtype=float))
    n = T.shape[0]
    g = per_row(gravity, 3, n)
    F = None if tip_force is None else np.broadcast_to(np.asarray(tip_force, dtype=float), (n, 3))
    M = None if tip_moment is None else np.broadcast_to(np.asarray(tip_moment, dtype=float), (n, 3))
    th0 = None if theta0 is None else np.atleast_2d(np.asarray(theta0, dtype=float))
    mu = params.mu if friction is None else float(friction)
    results = [solve_gauss_seidel(params, Load(T[i], g[i], mu, None if F is None else F[i],
                                               None if M is None else M[i]), options,
                                  theta0=None if th0 is None else th0[i])
               for i in range(n)]
    return BatchSolveResult.of_many(results, "gauss_seidel") if results else BatchSolveResult(
        np.empty((0, params.n_joints)), np.zeros(0, dtype=bool), np.zeros(0, dtype=np.int64), np.zeros(0), (),
        "gauss_seidel")


@dataclass(frozen=True)
class HistoryState:
    """Where a history under joint friction stands after some samples: ``theta`` (n_joints,) [rad] the state
    after the last (None: the next starts at rest), ``before`` the state the last instant (its samples of one
    stamp) was reached from, where a further sample of that instant starts (:func:`solve_sequence`)."""

    theta: FloatArray | None
    before: FloatArray | None


def solve_sequence(params: RobotParams, tensions: npt.ArrayLike, gravity: npt.ArrayLike,
                   options: SolverOptions = DEFAULT_OPTIONS, *, tip_force: npt.ArrayLike | None = None,
                   theta0: npt.ArrayLike | None = None, state: HistoryState | None = None,
                   resets: Sequence[bool] | None = None,
                   repeats: Sequence[bool] | None = None) -> tuple[BatchSolveResult, HistoryState | None]:
    """The equilibria of samples in their order (rows: tensions (n, n_cables) [N], calibrated; gravity (n, 3)
    [m/s^2]; tip_force (n, 3) [N] or None), and the state after the last: the one dispatch of every caller.

    Without joint friction every sample is solved from the cold start (or from its row of ``theta0``), batched
    (:func:`solve_batch`; the state is None). With ``joint_friction`` > 0 the samples are one quasi-static history: each is reached from the state
    before it (:func:`~snake_statics_core.solvers.joint_friction.history_step`), the first from ``state`` (where
    the history stood, as the call before returned it) or, where there is none, at rest at its equilibrium
    without joint friction; a
    sample whose ``resets`` entry is True (time went back) and a sample after one without a state start at rest
    again.
    """
    return SequenceSolver(params, options)(tensions, gravity, tip_force=tip_force, theta0=theta0, state=state,
                                           resets=resets, repeats=repeats)


class SequenceSolver:
    """:func:`solve_sequence` for one robot and options, resolved once (Newton's batch): what a caller solving
    sample after sample holds (the estimator: the node's every message, the replay's every chunk). Called with
    the rows and the keyword arguments of :func:`solve_sequence`."""

    __slots__ = ("params", "options", "_newton")

    def __init__(self, params: RobotParams, options: SolverOptions = DEFAULT_OPTIONS) -> None:
        self.params, self.options = params, options
        # without joint friction, Newton's batch: what solve_batch makes on every call, made once
        self._newton = NewtonBatch(params, options) if options.solver == "newton" and params.joint_friction <= 0.0 \
            else None

    def rows(self, tensions: FloatArray, gravity: FloatArray, *, state: HistoryState | None = None,
             resets: Sequence[bool] | None = None) -> tuple[BatchSolveResult, HistoryState | None]:
        """The call of rows a caller formed as the engine takes them (C-contiguous float64 tensions (n, n_cables)
        and gravity (n, 3), checked there), with no tip force or start of their own: the estimator's."""
        if self._newton is not None:
            return self._newton.rows(tensions, gravity), None
        return self(tensions, gravity, state=state, resets=resets)

    def __call__(self, tensions: npt.ArrayLike, gravity: npt.ArrayLike, *, tip_force: npt.ArrayLike | None = None,
                 theta0: npt.ArrayLike | None = None, state: HistoryState | None = None,
                 resets: Sequence[bool] | None = None, repeats: Sequence[bool] | None = None
                 ) -> tuple[BatchSolveResult, HistoryState | None]:
        params, options = self.params, self.options
        if self._newton is not None:
            return self._newton(tensions, gravity, theta0, tip_force), None
        tau_c = params.joint_friction
        if tau_c <= 0.0:
            return solve_batch(params, tensions, gravity, options, theta0=theta0, tip_force=tip_force), None
        T = np.atleast_2d(np.asarray(tensions, dtype=float))
        n = T.shape[0]
        g = per_row(gravity, 3, n)
        F = None if tip_force is None else np.broadcast_to(np.asarray(tip_force, dtype=float), (n, 3))
        prev = None if state is None else state.theta
        before = None if state is None else state.before      # the state the current instant was reached from
        results = []
        for i in range(n):
            load = Load(T[i], g[i], params.mu, None if F is None else F[i])
            if resets is not None and resets[i]:
                prev = before = None
            repeat = repeats is not None and bool(repeats[i]) and (i > 0 or state is not None)
            if repeat:                             # the same instant as the sample before: from where it started
                res = history_step(params, load, before, tau_c, options)
                results.append(res)
                continue
            before = prev
            res = history_step(params, load, prev, tau_c, options)
            results.append(res)
            prev = res.theta.copy() if res.converged else None
        return BatchSolveResult.of_many(results, options.solver), HistoryState(prev, before)
