"""Newton's method on the joint residuals with the analytic Jacobian, for one sample or a batch of them.

Notation:

==========  ==================================================  ======
symbol      name                                                unit
==========  ==================================================  ======
tau         joint residuals dV/dtheta (Eq. (16) for every joint)  N m
H           d tau / d theta, analytic (Hessian of V)            N m/rad
p           Newton step, H p = -tau                             rad
phi         merit 0.5 |tau|^2 for the backtracking line search  (N m)^2
V           the potential (cable work and gravity)              J
==========  ==================================================  ======

Independent of the paper's Gauss-Seidel scheme: all joints are solved at once.
The Newton step is a descent direction of phi whatever the definiteness of H
(grad phi . p = -|tau|^2), so backtracking on phi (Armijo) globalises it; where
phi has a local minimum that is no root, a step on the potential V with a
convexified H takes over. Steps are shortened to keep every angle inside
(-pi/2, pi/2). A sample that ends without an equilibrium, or on an unstable
one, is solved again from its start with the step on V wherever H is not
positive definite, which descends toward a stable equilibrium. A cold start is
the paper's first iterate: the shape without gravity and one gravity update
from it (Algorithm 4's first pass, the backward sweep compiled once for both
solvers): on 400 samples of a 24-link robot of two segments at any
orientation it halved the iterations of the slowest tenth of the rows and
the batch's time (benchmarks/solvers.py).

The iteration is compiled (``native/newton.c``, ``solve_one``: its one
implementation, for one sample and for every row of a batch alike); this
module is its typed wrapper (:class:`NewtonBatch`, the settings resolved once
for a robot): it forms the whole tip loads, the settings and the start, and reads the outcome (statuses :class:`~snake_statics_core.native.SolveStatus`,
messages formed when read).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import numpy.typing as npt

from .. import native
from ..errors import InputError
from ..model.equations import JointTerms, backbone_of, field_view
from ..model.loads import Load, total_tip_load
from ..model.params import RobotParams
from ..native import SolveStatus
from .options import DEFAULT_OPTIONS, SolverOptions
from .result import BatchSolveResult, LazyMessages, SolveResult
from ..records import make_record

__all__ = ["solve_newton", "solve_newton_batch", "NewtonBatch", "is_unstable", "final_step", "LIMIT"]

FloatArray = npt.NDArray[np.float64]

#: [rad] every joint angle stays inside (-LIMIT, LIMIT).
LIMIT = math.pi / 2.0

#: A Newton step of at most this times sqrt(xtol) [rad] (1e-7 rad for the default) is the last: taken
#: without a line search, it leaves the angles within about C step^2 of the root. Measured on 20,000 random
#: 12-link samples: at most 1e-14 rad from the previous answers (with 1e-6 rad it was 1e-12: C can reach 1).
_FINAL_STEP = 0.01


@functools.lru_cache(maxsize=16)
def final_step(xtol: float) -> float:
    """[rad] the longest Newton step that ends a solve (see _FINAL_STEP)."""
    return max(xtol, _FINAL_STEP * math.sqrt(xtol))


#: Rows per compiled call; a larger batch is solved in slices of this many. Their temporaries (about 3.6 kB a
#: row for 12 links) then stay in cache: measured on 16,384 random 12-link rows, 30.5 us a row at 2048 against
#: 33.0 at 8192. A larger robot gets fewer rows a slice (:func:`batch_rows`).
BATCH_ROWS = 2048
#: [bytes] the Jacobians (n_joints^2 doubles a row) of one slice at the most: 1000 links would need 16 GB for
#: 2048 rows.
BATCH_BYTES = 64 << 20


def batch_rows(n_joints: int) -> int:
    """Rows per compiled Newton call for a robot of ``n_joints``: BATCH_ROWS, fewer where their Jacobians would
    take more than BATCH_BYTES.

    Examples
    --------
    >>> batch_rows(11), batch_rows(999)
    (2048, 8)
    """
    return max(1, min(BATCH_ROWS, BATCH_BYTES // (8 * n_joints * n_joints)))


def _converged_message(step: float, xtol: float) -> str:
    if step <= xtol:
        return f"next Newton step {step:.3g} rad <= {xtol:g} rad"
    return (f"last Newton step {step:.3g} rad <= {final_step(xtol):.3g} rad, taken (quadratic convergence "
            f"ends it far within {xtol:g} rad of the root)")


_UNSTABLE = "; unstable equilibrium (d tau/d theta has a negative eigenvalue)"
_FAILED = {
    SolveStatus.STUCK: "line search failed: neither the residual nor the potential can be reduced; "
                       "no equilibrium found in (-pi/2, pi/2)",
    SolveStatus.DEGENERATE: "no tension, no gravity and no tip load: the shape is undetermined",
    SolveStatus.BAD_START: "theta0 must be finite and inside (-pi/2, pi/2) rad",
    SolveStatus.AT_LIMIT: "the iteration converged onto a joint limit (|theta| >= pi/2): no equilibrium inside "
                          "(-pi/2, pi/2)",
}


def _message(outcome: np.void, xtol: float, max_iterations: int) -> str:
    """The message of one sample's outcome (a record of :data:`~snake_statics_core.native.OUTCOME`)."""
    status = SolveStatus(int(outcome["status"]))
    if status is SolveStatus.CONVERGED:
        return _converged_message(float(outcome["last_step"]), xtol) + (_UNSTABLE if outcome["unstable"] else "")
    if status is SolveStatus.NOT_CONVERGED:
        return f"no convergence in {max_iterations} iterations: no equilibrium found"
    return _FAILED[status]


class _Messages(LazyMessages):
    """The per-sample messages of a batch, each formatted when it is read (callers of a large batch mostly read
    those of the samples that failed)."""

    def __init__(self, outcomes: np.ndarray, xtol: float, max_iterations: int) -> None:
        self._outcomes, self._xtol, self._max_iterations = outcomes, xtol, max_iterations

    def __len__(self) -> int:
        return len(self._outcomes)

    def _message(self, i: int) -> str:
        return _message(self._outcomes[i], self._xtol, self._max_iterations)


def solve_newton_batch(params: RobotParams, tensions: npt.ArrayLike, gravity: npt.ArrayLike,
                       options: SolverOptions = DEFAULT_OPTIONS, *, theta0: npt.ArrayLike | None = None,
                       friction: float | None = None, tip_force: npt.ArrayLike | None = None,
                       tip_moment: npt.ArrayLike | None = None) -> BatchSolveResult:
    """Solve many samples (rows), each on its own (in slices of :func:`batch_rows` rows where there are more).

    Each iteration tries the Newton step, backtracked on phi = 0.5 |tau|^2.
    Where that fails (a local minimum of phi that is no root), the step
    p = -(H + lambda I)^-1 tau, with lambda lifting the smallest eigenvalue of
    H above zero, is backtracked on the potential V instead, which descends
    toward a stable equilibrium. Like the paper's solver, Newton's method may
    end on an unstable equilibrium when it starts next to one; where the loads
    have a potential a stable one is then searched for from the same start
    (``stable_search``), and the message says which was found.

    Parameters
    ----------
    params : RobotParams
    tensions : (n_samples, n_cables) [N]
    gravity : (n_samples, 3) [m/s^2] gravity in base_link of each sample.
    options : SolverOptions
        ``xtol`` [rad] (``tolerance``, default 1e-10): converged when the next step,
        estimated after a full Newton step from the same Jacobian, is at most this
        long; that last step is then taken too (Newton's quadratic convergence puts
        the angles within ~1e-15 rad of the root) and the residual is evaluated
        where it ends. A Newton step of at most 0.01 sqrt(xtol) ends the solve too,
        taken without a line search (:func:`final_step`). ``max_iterations``
        (default 100), ``max_backtracks`` (step halvings per line search, 30),
        ``stable_search``: where a row ends on an unstable equilibrium, search for a
        stable one from its start (steps on V); it replaces the unstable root where
        found. A continuation (a fit that follows one branch of equilibria from warm
        starts) turns it off: a jump to another branch would break the fit.
    theta0 : (n_samples, n_joints) or (n_joints,) or None
        Warm start; default (a cold start): the shape without gravity, clipped to 95% of the joint limits, then
        under gravity or a tip load the paper's first gravity update from it (Algorithm 4's first iterate:
        the links' weights where that shape puts them, and Algorithm 2's backward sweep), where every joint has
        its root within those 95%. A row whose start is not finite or not inside (-pi/2, pi/2) is not solved
        (status ``bad_start``).
    friction : float or None
        mu [1/rad] of the cable-friction extension, None = the robot's ``mu`` (see
        :class:`~snake_statics_core.model.loads.Load`); with friction the loads
        have no potential, so the step on V is not available.
    tip_force, tip_moment : (n_samples, 3) or (3,) or None
        [N], [N m] external tip load in base_link on top of the robot's
        constant one. A tip moment, like friction, leaves no potential.

    Returns
    -------
    BatchSolveResult
        With the engine's blocks of every row (the terms, H and, where converged, the backbone's poses at the
        answer).
    """
    return NewtonBatch(params, options, friction)(tensions, gravity, theta0, tip_force, tip_moment)


class NewtonBatch:
    """:func:`solve_newton_batch` for one robot, options and friction, resolved once (the engine's settings, mu,
    whether the robot has a tip load of its own): what a caller solving batch after batch of one robot holds
    (the estimator, through :class:`~snake_statics_core.solvers.SequenceSolver`). Called with the rows and the
    keyword arguments of :func:`solve_newton_batch`; more rows than :func:`batch_rows` are solved in slices of
    that many (their temporaries stay in cache) and joined. :meth:`rows` takes rows already as the engine does
    (the estimator's). The result's outcome fields are read from the engine's records when first read."""

    __slots__ = ("params", "options", "_settings", "_mu", "_own_tip_load", "_nj", "_nc", "_slice", "_tip", "_xtol",
                 "_iterations")

    def __init__(self, params: RobotParams, options: SolverOptions = DEFAULT_OPTIONS,
                 friction: float | None = None) -> None:
        self.params, self.options = params, options
        self._settings = _settings(options)
        self._mu = params.mu if friction is None else float(friction)
        self._own_tip_load = params.tip_force_given or params.tip_moment_given
        self._nj, self._nc = params.n_joints, params.n_cables
        self._slice = batch_rows(params.n_joints)
        self._tip = slice(*_TIP_SPAN[params.n_joints])          # where a block holds the tip point
        self._xtol, self._iterations = options.xtol, options.iterations

    def __call__(self, tensions: npt.ArrayLike, gravity: npt.ArrayLike, theta0: npt.ArrayLike | None = None,
                 tip_force: npt.ArrayLike | None = None, tip_moment: npt.ArrayLike | None = None
                 ) -> BatchSolveResult:
        T = tensions if type(tensions) is np.ndarray and tensions.ndim == 2 and tensions.dtype is _F64 and \
            tensions.flags.c_contiguous else per_row(tensions, self._nc)     # (the engine's rows as they are)
        n = T.shape[0]
        g = gravity if type(gravity) is np.ndarray and gravity.ndim == 2 and gravity.shape[0] == n and \
            gravity.dtype is _F64 and gravity.flags.c_contiguous else per_row(gravity, 3, n)
        if n > self._slice:                                     # in slices (their temporaries stay in cache)
            size = self._slice
            return BatchSolveResult.concatenate([
                self._solve(T[a:a + size], g[a:a + size], _part(theta0, a, size), _part(tip_force, a, size),
                            _part(tip_moment, a, size)) for a in range(0, n, size)])
        return self._solve(T, g, theta0, tip_force, tip_moment)

    def rows(self, T: FloatArray, g: FloatArray) -> BatchSolveResult:
        """:meth:`__call__` of rows a caller formed as the engine takes them: C-contiguous float64 tensions
        (n, n_cables) [N] and gravity (n, 3) [m/s^2] (the engine checks them: ValueError), from the cold start,
        with no tip load beside the robot's own (the estimator's every message)."""
        if T.shape[0] > self._slice:
            return self(T, g)
        return self._solve(T, g, None, None, None)

    def _solve(self, T: FloatArray, g: FloatArray, theta0: npt.ArrayLike | None, tip_force: npt.ArrayLike | None,
               tip_moment: npt.ArrayLike | None) -> BatchSolveResult:
        """One compiled call: the rows T (n, n_cables) and g (n, 3), as the engine takes them."""
        params, mu, nj = self.params, self._mu, self._nj
        n = T.shape[0]
        F, M = _tip_rows(params, tip_force, tip_moment, n) if self._own_tip_load or tip_force is not None or \
            tip_moment is not None else _NO_TIP_LOAD
        cold = theta0 is None
        theta = np.empty((n, nj)) if cold else np.array(np.broadcast_to(np.asarray(theta0, dtype=float), (n, nj)))
        outcomes = np.empty(n, dtype=_OUTCOME)
        blocks = native.new_blocks(n, nj)
        native.solve(params.engine, self._settings, T, g, F, M, mu, theta, outcomes, blocks, cold)
        return make_record(_NewtonResult, {
            "theta": theta, "converged": outcomes["converged"], "solver": "newton", "blocks": blocks,
            "friction": mu != 0.0, "force": F is not None, "_outcomes": outcomes, "_xtol": self._xtol,
            "_max_iterations": self._iterations, "_tip": self._tip})


class _NewtonResult(BatchSolveResult):
    """The :class:`BatchSolveResult` of one compiled call: the outcome fields (``iterations``, ``residual``,
    ``unstable``, ``status``, ``messages``) and ``tips`` are read from the engine's records and blocks when first
    read (a caller of one row, the live node, mostly reads none of them), then kept. Equal, field by field, to
    the result the constructor would make of them (tests/test_warm_start.py)."""

    @functools.cached_property
    def iterations(self) -> npt.NDArray[np.int64]:             # type: ignore[override]
        return self._outcomes["iterations"]

    @functools.cached_property
    def residual(self) -> FloatArray:                            # type: ignore[override]
        return self._outcomes["residual"]

    @functools.cached_property
    def unstable(self) -> npt.NDArray[np.bool_]:                # type: ignore[override]
        return self._outcomes["unstable"]

    @functools.cached_property
    def status(self) -> npt.NDArray[np.int64]:                  # type: ignore[override]
        return self._outcomes["status"]

    @functools.cached_property
    def messages(self) -> _Messages:                             # type: ignore[override]
        return _Messages(self._outcomes, self._xtol, self._max_iterations)

    @functools.cached_property
    def tips(self) -> FloatArray:                                # type: ignore[override]
        """The tip points the engine left in the blocks (views of them), NaN where a row did not converge."""
        converged, span = self.converged, self._tip
        if converged.all():
            return self.blocks[:, span]
        tips = np.full((len(converged), 3), math.nan)
        tips[converged] = self.blocks[converged, span]
        return tips


def _part(value: npt.ArrayLike | None, start: int, size: int) -> npt.ArrayLike | None:
    """Rows start..start + size of a per-row input (2-D); None or one row for every sample (1-D) as it is."""
    return value if value is None or np.ndim(value) < 2 else np.asarray(value)[start:start + size]


#: the engine's outcome records (read once: a module's attribute costs a lookup a call)
_OUTCOME = native.OUTCOME

#: no tip force and no tip moment (the engine's None, None)
_NO_TIP_LOAD = (None, None)


#: float64 (numpy's own descriptor: an array made as float64 holds this object)
_F64 = np.dtype(np.float64)

#: the engine's settings of the options objects seen, by id (the entry holds its options, so the id stays theirs)
_SETTINGS: dict[int, tuple[SolverOptions, native.Settings]] = {}


def _settings(options: SolverOptions) -> native.Settings:
    """The engine's settings of Newton's method for ``options`` (made once for each options object: looked up by
    identity, not by the options' hash, on every solve)."""
    hit = _SETTINGS.get(id(options))
    if hit is not None and hit[0] is options:
        return hit[1]
    if len(_SETTINGS) >= 64:
        _SETTINGS.clear()
    xtol = options.xtol
    made = native.Settings(xtol=xtol, final_step=final_step(xtol), max_iterations=options.iterations,
                           max_backtracks=options.max_backtracks, limit=LIMIT, stable_search=options.stable_search)
    _SETTINGS[id(options)] = (options, made)
    return made


def per_row(value: npt.ArrayLike, width: int, n: int | None = None) -> FloatArray:
    """Per-row inputs (n, width) as the engine takes them (C-contiguous float64; a single row (width,) is one
    row, or every row's where ``n`` is given): how every solver reads a per-row input."""
    if type(value) is np.ndarray and value.ndim == 2 and (value.dtype is _F64 or value.dtype == _F64) \
            and value.flags.c_contiguous and (n is None or value.shape[0] == n):
        return value
    v = np.asarray(value, dtype=float)
    if v.ndim == 1:
        v = v[None, :] if n is None else np.broadcast_to(v, (n, width))
    return np.ascontiguousarray(v)


def _loaded(total: FloatArray, n: int) -> FloatArray | None:
    """A whole tip force or moment (3,) or (n, 3) as rows, None where it is zero everywhere."""
    return per_row(total, 3, n) if np.any(total) else None


def _tip_rows(params: RobotParams, tip_force: npt.ArrayLike | None, tip_moment: npt.ArrayLike | None, n: int
              ) -> tuple[FloatArray | None, FloatArray | None]:
    """The whole tip force and moment of ``n`` rows as the engine takes them (the robot's constant ones plus the
    samples'), each None where it is zero everywhere."""
    F = None if tip_force is None and not params.tip_force_given else \
        _loaded(total_tip_load(params.tip_force, tip_force), n)
    M = None if tip_moment is None and not params.tip_moment_given else \
        _loaded(total_tip_load(params.tip_moment, tip_moment), n)
    return F, M


#: where a block's tip point lies, by the robot's n_joints
class _TipSpans(dict):
    def __missing__(self, nj: int) -> tuple[int, int]:
        dtype = native.block_dtype(nj)
        start = dtype.fields["tip"][1] // 8                     # type: ignore[index]
        self[nj] = (start, start + 3)
        return self[nj]


_TIP_SPAN = _TipSpans()
#: (ints: comparing a numpy integer with the enum costs microseconds)
_BAD_START, _CONVERGED = int(SolveStatus.BAD_START), int(SolveStatus.CONVERGED)
_STATUSES = {int(s): s for s in SolveStatus}
#: where an outcome record's fields are in its item() tuple
_STATUS_AT, _ITERATIONS_AT, _RESIDUAL_AT, _UNSTABLE_AT = (native.OUTCOME.names.index(k) for k in
                                                          ("status", "iterations", "residual", "unstable"))


def is_unstable(H: FloatArray) -> bool:
    """Whether the equilibrium with Jacobian ``H`` (n_joints, n_joints) is unstable: an eigenvalue (its real part,
    where H is not symmetric) below -1e-9 max |H| (``native/linalg.c``, ``is_unstable``: the test of every
    solver)."""
    H = np.ascontiguousarray(H, dtype=float)
    out = np.empty(1)
    native.stability(H.reshape((1,) + H.shape), out)
    return bool(out[0])


def solve_newton(params: RobotParams, load: Load, options: SolverOptions = DEFAULT_OPTIONS, *,
                 theta0: npt.ArrayLike | None = None) -> SolveResult:
    """Solve one sample with Newton's method: :func:`solve_newton_batch` of one row.

    The result carries d tau/d theta at the answer (``jacobian``), the equations' terms there (``terms``, and
    so ``frames``) and the backbone with its orientations (``shape``), as the compiled solve wrote them.

    Raises
    ------
    InputError
        ``theta0`` not finite or not inside (-pi/2, pi/2).

    Examples
    --------
    >>> from snake_statics_core.model.loads import make_load
    >>> p = RobotParams(n_links=6, link_length=0.012, contact_radius=0.006,
    ...                 cable_radius=0.0035, orientation_angle=0.0, link_mass=7.86 * 0.851e-3)
    >>> res = solve_newton(p, make_load(p, [0.0, 2.4, 0.0, 5.1]))
    >>> round(math.degrees(res.theta[0]), 2), res.converged        # Table 1, steel G-M
    (50.44, True)
    """
    nj = params.n_joints
    T = np.ascontiguousarray(load.tensions, dtype=float).reshape(1, params.n_cables)
    g = np.ascontiguousarray(load.gravity, dtype=float).reshape(1, 3)
    F, M = _tip_rows(params, None if load.tip_force is None else np.asarray(load.tip_force, dtype=float).reshape(1, 3),
                     None if load.tip_moment is None else np.asarray(load.tip_moment, dtype=float).reshape(1, 3), 1)
    mu = params.mu if load.friction is None else float(load.friction)
    cold = theta0 is None
    theta = np.empty((1, nj)) if cold else np.array(np.asarray(theta0, dtype=float).reshape(1, nj))
    outcomes = np.empty(1, dtype=native.OUTCOME)
    blocks = native.new_blocks(1, nj)
    native.solve(params.engine, _settings(options), T, g, F, M, mu, theta, outcomes, blocks, cold)
    # the one row read as BatchSolveResult.sample reads a row (without forming the batch: this is every single
    # solve's path, where a microsecond counts)
    outcome = outcomes[0]
    record = outcome.item()                                   # (one call: a record's fields cost one each)
    status = record[_STATUS_AT]
    if status == _BAD_START:
        raise InputError(_message(outcome, options.xtol, options.iterations))
    converged = status == _CONVERGED
    terms = jacobian = shape = None
    if converged:
        terms = JointTerms(blocks, nj, (), mu != 0.0, F is not None)
        jacobian, shape = field_view(blocks, nj, (), "H"), backbone_of(blocks, nj, ())
    xtol, most = options.xtol, options.iterations
    return SolveResult(theta[0], converged, record[_ITERATIONS_AT], record[_RESIDUAL_AT],
                       lambda: _message(outcome, xtol, most), "newton", record[_UNSTABLE_AT], jacobian, terms,
                       shape, _STATUSES[status])

