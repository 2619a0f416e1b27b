"""Rows of a measured-data CSV solved as ``solve --input`` solves them: the equilibria, tips and compliances.

One chunk of rows (a :class:`~snake_statics_core.model.measured.MeasuredSet`: tensions as measured, base
orientations, tip forces) at a time: calibrated and under their gravity (:func:`~snake_statics_core.model.loads.
batch_inputs`), solved by the one dispatch (:func:`~snake_statics_core.solvers.solve_sequence`: a batch, or a
history where the joints have friction, carried from chunk to chunk), the tips read off the solver's own blocks,
the compliances from its terms. The command line reads, checks and writes; this computes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..analysis.compliance import tip_compliance
from ..model.loads import Load, batch_inputs
from ..model.measured import MeasuredSet
from ..model.params import RobotParams
from ..solvers import BatchSolveResult, HistoryState, SolverOptions, solve_sequence

__all__ = ["SolvedRows", "solve_rows"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class SolvedRows:
    """One chunk's answers: ``result`` (the solves), ``tips`` (n, 3) [m] and ``compliance`` (n, 3, 3) [m/N] or
    None (NaN where a row did not converge), ``state`` where a history stands after it (joint friction)."""

    result: BatchSolveResult
    tips: FloatArray
    compliance: FloatArray | None
    state: HistoryState | None


def solve_rows(params: RobotParams, data: MeasuredSet, options: SolverOptions, *, gravity: bool = True,
               compliance: bool = False, state: HistoryState | None = None,
               repeats: npt.ArrayLike | None = None) -> SolvedRows:
    """Solve one chunk of rows (see the module notes); ``state`` is where the history stood after the chunk
    before, ``repeats`` the rows of the previous row's stamp (one instant, joint friction)."""
    T, g = batch_inputs(params, data.tensions, data.orientations, gravity=gravity)
    batch, state = solve_sequence(params, T, g, options, tip_force=data.tip_forces, state=state, repeats=repeats)
    n = len(data)
    out = np.full((n, 3, 3), np.nan) if compliance else None
    ok = np.flatnonzero(batch.converged)
    if ok.size and out is not None:
        F = None if data.tip_forces is None else data.tip_forces[ok]
        out[ok] = tip_compliance(params, Load(T[ok], g[ok], params.mu, F), batch.theta[ok], terms=batch.terms(ok))
    return SolvedRows(batch, batch.tip_points(params), out, state)
