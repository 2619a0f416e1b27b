"""Inverse statics: the tensions that put the tip on a target, with the least total tension or a chosen stiffness.

Notation (docs/CONVENTIONS.md, "Inverse statics"; everything in base_link):

===========  ==================================================  ======
symbol       name                                                unit
===========  ==================================================  ======
p*           the target of the tip point                         m
T            tensions the cables carry (the model's)             N
u            tensions as commanded (load-cell readings):          N
             T = max(gain u + bias, 0)
p(T)         tip of the forward model's equilibrium of T          m
D            d tau / d T at the equilibrium                      m
H            d tau / d theta at the equilibrium                  N m/rad
S            d theta / d T = -H^-1 D (implicit-function theorem)  rad/N
A            d p / d T = J_p S                                    m/N
C(T)         tip compliance J_p H^-1 J_p^T                        m/N
lambda(T)    largest eigenvalue of C's symmetric part             m/N
===========  ==================================================  ======

The equilibrium of a tension set is the forward model's own, the cold-started solve of ``solve``, the node and
the replay (:func:`~snake_statics_core.solvers.solve_batch`): the tensions returned put the tip where that solve
puts it, and only stable equilibria count. Warm starts along a trajectory are in the tensions.

Problems (the optimiser works in true tensions; the range and the answer are readings):

* least total tension: min sum_j u_j  s.t.  p(T) = p*, lo <= u <= hi. A generalised reduced-gradient method
  (:func:`_descend`): the iterate stays on the target (a Newton restoration on m basic tensions, the others
  fixed), the superbasic tensions move along the reduced gradient with a BFGS model of the reduced Hessian, a
  bound met stops the step and fixes that tension; a fixed tension is freed where its bound's multiplier has
  the wrong sign. It ends where the KKT conditions hold (:class:`KKT`): stationarity on the free tensions,
  every bound's multiplier of the right sign. Where no step along the reduced gradient lowers the total, the steps
  off each bound that lower it to first order (the free tensions compensating, least-norm) are tried before it
  ends, and the record says why it ended there (:class:`DescentEnd`): at the edge of the branch the cold-started
  forward solve lands on (each such step lands it on another equilibrium while the one continued from the answer
  is stable: the least of the branch is at its edge, not attained, and no KKT point is there), next to a fold, no
  step, or the iteration limit.
* reach: min 0.5 |p(T) - p*|^2 s.t. the range, Levenberg-Marquardt with the box kept exactly (each step a
  box-constrained quadratic program, :func:`box_qp`). Reachable: it ends within ``REACH_TOLERANCE`` (1e-9 m).
  A cold start is seeded by a workspace sample (the nearest of a few hundred random tension sets in range).
* the compliance bound (``max_compliance``): lambda(T) <= C joins the constraints as an inequality, active
  where it binds; unreachable with that stiffness, the objective becomes the distance to the target.

Every answer is checked for its conditioning (:func:`command_displacement`): the forward solves at its commanded
tensions off by the relative ``COMMAND_PRECISION`` (1e-6), in the signs that move the tip most to first order
(from A), both ways, and in those that turn the joint nearest its limit toward it (from S); ``ill_conditioned``
where the tip moves more than ``CONDITION_TOLERANCE`` (1e-5 m) or to no stable equilibrium: next to a fold, at the
edge of the branch the cold-started solve lands on, where no derivative shows the jump, or next to a joint limit.

lambda's gradient: the total derivative along the equilibria, d lambda / d T_j, by central differences of the
compiled model's closed-form C(theta, T) = J_p(theta) H(theta, T)^-1 J_p(theta)^T in the direction
(S e_j, e_j), the exact tangent of the equilibria (no re-solve, so no solver tolerance enters; step h about
eps^(1/3) relative: truncation and rounding both near 1e-10 relative; held to the finite differences of the
full solve by the tests).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

from .. import native
from ..errors import InputError
from ..model.equations import JointEquations, field_view
from ..model.limits import DEFAULT_MIN_TENSION, MAX_POSITION, MAX_TENSION
from ..model.loads import base_gravity, true_tensions
from ..model.params import RobotParams
from ..solvers import DEFAULT_OPTIONS, SolverOptions, solve_batch

__all__ = ["DEFAULT_MIN_TENSION", "REACH_TOLERANCE", "COMMAND_PRECISION", "CONDITION_TOLERANCE", "InverseStatus",
           "InverseOptions", "DescentEnd", "KKT", "InverseResult", "InverseProblem", "InverseSequence",
           "WorkspaceSample", "inverse_problem", "workspace_sample", "solve_inverse", "solve_inverse_sequence",
           "compliance_range", "command_displacement", "box_qp", "check_inverse_defined"]

FloatArray = npt.NDArray[np.float64]

#: [m] a target is reached when the equilibrium's tip is this close to it.
REACH_TOLERANCE = 1e-9
#: [m] the restoration's tolerance on the tip: a tenth of REACH_TOLERANCE, far above the equilibrium's rounding.
_TIP_TOLERANCE = 1e-10
#: relative error of every commanded tension that the conditioning check assumes (``InverseResult.ill_conditioned``):
#: one part in a million, the six significant digits the text output prints (far finer than any load cell).
COMMAND_PRECISION = 1e-6
#: [m] an answer is ill-conditioned when tensions off by COMMAND_PRECISION move the tip farther than this: ten times
#: the inverse's own check of an answer (the forward solve of its tensions within 1e-6 m of the target), above the
#: largest such move of a well-conditioned answer (below 1e-6 m), far below an answer's next to a fold (docs).
CONDITION_TOLERANCE = 1e-5
#: relative tolerance of the reduced gradient (the KKT stationarity) and of a bound's multiplier sign.
_KKT_TOLERANCE = 1e-7
#: relative step of lambda's central differences (about eps^(1/3)).
_FD_STEP = 6e-6
#: [rad] two solves of one tension set are on the same equilibrium when no angle differs by more than this (the
#: solves' own tolerance is 1e-10 rad; two equilibria of a tension set differ by tenths of a radian).
_SAME_EQUILIBRIUM = 1e-6


class InverseStatus(enum.Enum):
    """What an inverse solve answered."""

    REACHED = "reached"                  #: the tip is on the target (within REACH_TOLERANCE)
    CLOSEST = "closest"                  #: no tensions in range (with the bound, if any) reach it: the closest tip
    NO_STIFFNESS = "no_stiffness"        #: no tensions in range make the tip as stiff as max_compliance asks


@dataclass(frozen=True)
class InverseOptions:
    """What to solve for.

    Attributes
    ----------
    tension_range : (low, high) [N] of the commanded tensions (readings); default (DEFAULT_MIN_TENSION,
        MAX_TENSION): a positive minimum and no maximum but the physical range.
    max_compliance : [m/N] or None: the largest tip compliance (largest eigenvalue) allowed.
    gravity : False = the model without gravity.
    solver : the forward solves' options (Newton's method by default).
    max_iterations : int, default 60, iterations of each stage.
    seeds : int, default 512, random tension sets of a cold start's workspace sample.
    """

    tension_range: tuple[float, float] = (DEFAULT_MIN_TENSION, MAX_TENSION)
    max_compliance: float | None = None
    gravity: bool = True
    solver: SolverOptions = DEFAULT_OPTIONS
    max_iterations: int = 60
    seeds: int = 512

    def __post_init__(self) -> None:
        try:
            lo, hi = (float(v) for v in self.tension_range)
        except (TypeError, ValueError):
            raise InputError(f"tension range must be two numbers MIN,MAX [N], got {self.tension_range!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0.0 or hi > MAX_TENSION or lo >= hi:
            raise InputError(f"tension range must be MIN,MAX [N] with 0 <= MIN < MAX <= {MAX_TENSION:g} (the physical "
                             f"range), got {lo:g},{hi:g}")
        object.__setattr__(self, "tension_range", (lo, hi))
        c = self.max_compliance
        if c is not None and (isinstance(c, bool) or not isinstance(c, (int, float)) or not (math.isfinite(c) and c > 0)):
            raise InputError(f"max compliance must be a finite number > 0 m/N, got {c!r}")
        if c is not None:
            object.__setattr__(self, "max_compliance", float(c))
        for name, low in (("max_iterations", 1), ("seeds", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise InputError(f"{name} must be an integer >= {low}, got {v!r}")


class DescentEnd(enum.Enum):
    """Why a descent (the least total tension, or the objective the compliance bound sets) ended where it did."""

    KKT = "kkt"                      #: the KKT conditions hold: a local minimum
    #: every step the descent tried from the answer that lowers the objective to first order (along the reduced
    #: gradient, and off each bound, the free tensions compensating least-norm, where that lowers it) puts the
    #: forward model's cold-started solve on another equilibrium, or on none, while the equilibrium continued from
    #: the answer is stable: the answer is at the edge of the branch that solve lands on, and the least of that
    #: branch is not attained
    BRANCH_EDGE = "branch_edge"
    #: as BRANCH_EDGE, but at least one of those steps leaves the stable equilibria: the branch folds there
    #: (d tau/d theta singular)
    FOLD = "fold"
    #: no step the descent can take lowers the objective, though the equilibrium goes on smoothly (the restoration
    #: onto the target fails, the decrease is below rounding, or the step ends where the free tensions cannot hold
    #: the constraints apart)
    NO_STEP = "no_step"
    ITERATIONS = "iterations"        #: the iteration limit (``InverseOptions.max_iterations``) came first


@dataclass(frozen=True)
class KKT:
    """The first-order optimality of an answer (the least-total-tension problem, or the one the bound sets).

    Attributes
    ----------
    stationarity : float, |reduced gradient| / |objective gradient| on the free tensions (0 when none is free).
    bound_multipliers : (n_cables,) the bounds' multipliers (0 where free): >= 0 at a lower bound, <= 0 at an
        upper one, in the objective's units per N.
    at_lower, at_upper : (n_cables,) bool, the tensions held at a bound.
    constraint_multipliers : the multipliers of the equality constraints (the tip's 3, then the compliance's).
    satisfied : bool, stationarity and every sign within their tolerance.
    end : DescentEnd, why the descent ended there (``KKT`` exactly where ``satisfied``).
    """

    stationarity: float
    bound_multipliers: FloatArray
    at_lower: npt.NDArray[np.bool_]
    at_upper: npt.NDArray[np.bool_]
    constraint_multipliers: FloatArray
    satisfied: bool
    end: DescentEnd

    def not_a_minimum(self) -> str | None:
        """What to tell a user of an answer that is no minimum (these conditions do not hold), saying why the
        descent ended there ("not a minimum (...): why"); None where it is one."""
        if self.satisfied:
            return None
        return (f"not a minimum (the KKT conditions do not hold, relative stationarity {self.stationarity:.3g}): "
                f"{_WHY_NOT_A_MINIMUM[self.end]}")


#: Why a descent that ended without a minimum ended there, for people (:meth:`KKT.not_a_minimum`; ``end`` is
#: ``KKT`` exactly where the conditions hold).
_WHY_NOT_A_MINIMUM = {
    DescentEnd.BRANCH_EDGE: "it is at the edge of the branch of equilibria the forward solve lands on: every step the "
                            "descent tried toward a better answer puts the tip on another equilibrium",
    DescentEnd.FOLD: "it is next to a fold of the equilibria: every step the descent tried toward a better answer "
                     "leaves the stable ones or puts the tip on another equilibrium",
    DescentEnd.NO_STEP: "the descent found no better answer, but the first-order conditions do not hold",
    DescentEnd.ITERATIONS: "the descent reached its iteration limit first",
}


@dataclass(frozen=True)
class InverseResult:
    """The answer for one target.

    Attributes
    ----------
    status : InverseStatus
    tensions : (n_cables,) [N] commanded tensions (readings: what the actuators are sent).
    cable_tensions : (n_cables,) [N] the tensions the cables carry (the calibration applied).
    target : (3,) [m]; tip : (3,) [m] achieved; tip_orientation : (4,) (x, y, z, w); distance : [m].
    reachable : bool, distance <= REACH_TOLERANCE.
    theta : (n_joints,) [rad] the stable equilibrium.
    compliance : (3, 3) [m/N]; largest_compliance : [m/N], its largest eigenvalue (symmetric part).
    iterations : int, iterations of every stage.
    kkt : KKT or None (None: nothing was optimised, e.g. the closest tip of a box-bound distance).
    compliance_met : bool, largest_compliance <= max_compliance (True without a bound).
    gravity : (3,) [m/s^2] in base_link, as solved.
    precision_displacement : [m] how far the tip moves when every commanded tension is off by the relative
        ``COMMAND_PRECISION``, in the signs that move it most to first order (d p/d u), both ways, and in those
        that turn the joint nearest its limit toward it: the forward solves there (:func:`command_displacement`);
        inf where any has no stable equilibrium.
    ill_conditioned : bool, precision_displacement > ``CONDITION_TOLERANCE``: the equilibrium is next to a fold
        (H nearly singular), at the edge of the branch the forward solve lands on or next to a joint limit, and
        tensions as a user can command them do not put the tip where the answer says.
    """

    status: InverseStatus
    tensions: FloatArray
    cable_tensions: FloatArray
    target: FloatArray
    tip: FloatArray
    tip_orientation: FloatArray
    distance: float
    reachable: bool
    theta: FloatArray
    compliance: FloatArray
    largest_compliance: float
    iterations: int
    kkt: KKT | None
    compliance_met: bool
    gravity: FloatArray
    precision_displacement: float
    ill_conditioned: bool
    free: npt.NDArray[np.bool_] = field(repr=False, compare=False, default_factory=lambda: np.zeros(0, dtype=bool))
    point: object = field(repr=False, compare=False, default=None)    #: the answer's point, a warm start's
    model: object = field(repr=False, compare=False, default=None)    #: the descent's end, a warm start's


def check_inverse_defined(params: RobotParams) -> None:
    """InputError where the inverse is not defined: with joint friction the state is a history of the tensions,
    not a function of them."""
    if params.joint_friction > 0.0:
        raise InputError(f"joint_friction {params.joint_friction:g} N m: the inverse is not defined with Coulomb "
                         f"friction in the joints (the shape is a history of the tensions, not a function of them)")


@dataclass(frozen=True)
class InverseProblem:
    """One robot under one gravity, with the range in the optimiser's terms (true tensions).

    ``lo``, ``hi`` (n_cables,) [N] true; ``weights`` (n_cables,) d(sum u)/dT = 1 / gain; ``scale`` [N] a typical
    tension (the loads' moment over the cable radius, at least the range's floor and 1 N).
    """

    params: RobotParams
    gravity: FloatArray
    options: InverseOptions
    lo: FloatArray
    hi: FloatArray
    weights: FloatArray
    scale: float
    tip_force: FloatArray | None
    lo_tol: FloatArray = field(repr=False, default=None)        # type: ignore[assignment]
    hi_tol: FloatArray = field(repr=False, default=None)        # type: ignore[assignment]
    lo_at: FloatArray = field(repr=False, default=None)         # type: ignore[assignment]
    hi_at: FloatArray = field(repr=False, default=None)         # type: ignore[assignment]
    gain: FloatArray = field(repr=False, default=None)          # type: ignore[assignment]
    bias: FloatArray = field(repr=False, default=None)          # type: ignore[assignment]

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "lo_tol", self.lo - 1e-12 * self.scale)    # a restoration may end this far out
        set_(self, "hi_tol", self.hi + 1e-12 * self.scale)
        set_(self, "lo_at", self.lo + 1e-12 * self.scale)     # a tension this close to a bound is at it
        set_(self, "hi_at", self.hi - 1e-12 * self.scale)
        set_(self, "gain", np.array(self.params.tension_gain, dtype=float))
        set_(self, "bias", np.array(self.params.tension_bias, dtype=float))


def inverse_problem(params: RobotParams, orientation: npt.ArrayLike | None = None,
                    options: InverseOptions = InverseOptions(), *, gravity: FloatArray | None = None) -> InverseProblem:
    """The problem of ``params`` under base orientation q_wb (4,) (None: ground-mounted), or under ``gravity`` (3,)
    [m/s^2] in base_link already formed (the node's, the trajectory's rows).

    Raises InputError where the inverse is not defined (:func:`check_inverse_defined`), where the range holds no
    tension once calibrated, or where it has no positive minimum while nothing but the tensions loads the robot
    (the shape then depends on their ratios only, and the least total would be none).
    """
    check_inverse_defined(params)
    if gravity is None:
        q = np.array([0.0, 0.0, 0.0, 1.0]) if orientation is None else np.asarray(orientation, dtype=float)
        g = base_gravity(params, q) if options.gravity else np.zeros(3)
    else:
        g = np.asarray(gravity, dtype=float) if options.gravity else np.zeros(3)
    gain, bias = np.asarray(params.tension_gain), np.asarray(params.tension_bias)
    lo_u, hi_u = options.tension_range
    lo, hi = np.maximum(gain * lo_u + bias, 0.0), gain * hi_u + bias
    if np.any(hi <= lo):
        bad = [int(j) + 1 for j in np.flatnonzero(hi <= lo)]
        raise InputError(f"tension range {lo_u:g},{hi_u:g} N: cable(s) {bad} carry no tension anywhere in it (their "
                         f"load cells' calibration, tension_gain and tension_bias, maps it to 0 N)")
    force = np.asarray(params.tip_force, dtype=float)
    weight = float(np.linalg.norm(g)) * (float(params.masses.sum()) + params.tip_mass) + float(np.linalg.norm(force))
    if weight == 0.0 and not np.any(params.tip_moment) and np.any(lo <= 0.0):
        raise InputError(f"tension range {lo_u:g},{hi_u:g} N: without gravity or a tip load the shape depends on the "
                         f"tensions' ratios only, so the least total tension needs a minimum above 0 N")
    length = params.n_links * params.link_length + params.tip_offset
    scale = max(1.0, float(np.max(lo)), weight * length / min(params.cable_radii))
    g = np.array(g, dtype=float)
    g.setflags(write=False)
    return InverseProblem(params, g, options, lo, hi, 1.0 / gain, scale, None)


# ---- the forward model at a tension set ------------------------------------------------------------------------
class _Point:
    """A tension set (true) at its stable equilibrium: its angles, tip and the engine's block there (the terms and
    H), with the sensitivities the optimiser reads (A, S, C and lambda, one compiled call when first read: a
    restoration's intermediate points need the tip alone) and the independent rows of A (when first read)."""

    __slots__ = ("T", "theta", "tip", "_prob", "_blocks", "_A", "_S", "_C", "_lam", "_grad", "_rows")

    def __init__(self, prob: InverseProblem, T: FloatArray, theta: FloatArray, tip: FloatArray,
                 blocks: FloatArray) -> None:
        self.T, self.theta, self.tip = T, theta, tip
        self._prob, self._blocks = prob, blocks
        self._A = self._S = self._C = None
        self._lam: float | None = None
        self._grad: FloatArray | None = None
        self._rows: npt.NDArray[np.intp] | None = None

    def _form(self) -> None:
        A, S, C, lam = _sensitivities(self._prob, self._blocks)
        self._A, self._S, self._C, self._lam = A[0], S[0], C[0], float(lam[0])

    @property
    def A(self) -> FloatArray:
        """d p / d T (3, nc) [m/N]."""
        if self._A is None:
            self._form()
        return self._A

    @property
    def S(self) -> FloatArray:
        """d theta / d T (nj, nc) [rad/N]."""
        if self._S is None:
            self._form()
        return self._S

    @property
    def C(self) -> FloatArray:
        """The tip compliance (3, 3) [m/N]."""
        if self._C is None:
            self._form()
        return self._C

    @property
    def lam(self) -> float:
        """[m/N] the largest eigenvalue of C's symmetric part."""
        if self._lam is None:
            self._form()
        return self._lam            # type: ignore[return-value]

    @property
    def rows(self) -> npt.NDArray[np.intp]:
        """The independent rows of A (:func:`_independent_rows`)."""
        if self._rows is None:
            self._rows = _independent_rows(self.A)
        return self._rows

    @property
    def quat(self) -> FloatArray:
        """The tip's orientation (4,) (x, y, z, w) in base_link."""
        return field_view(self._blocks, self._prob.params.n_joints, (1,), "path")[0, -1]


def _sensitivities(prob: InverseProblem, blocks: FloatArray) -> tuple[FloatArray, ...]:
    """(A (k, 3, nc), S (k, nj, nc), C (k, 3, 3), lambda (k,)) at the equilibria whose engine blocks (k, size) (the
    terms, H among them) these are: one LU of H for S = -H^-1 D and C = J_p H^-1 J_p^T, A = J_p S, in one compiled
    loop (``native/sensitivity.c``, ``tip_sensitivity_one``)."""
    params = prob.params
    k, nj, nc = blocks.shape[0], params.n_joints, params.n_cables
    A, S, C, lam = np.empty((k, 3, nc)), np.empty((k, nj, nc)), np.empty((k, 3, 3)), np.empty(k)
    if not native.tip_sensitivity(params.engine, blocks, params.mu, A, S, C, lam):
        raise np.linalg.LinAlgError("Singular matrix: d tau/d theta at the equilibrium")
    return A, S, C, lam


def _solved(prob: InverseProblem, T: FloatArray) -> tuple[npt.NDArray[np.bool_], FloatArray, FloatArray, FloatArray]:
    """The forward model's solve of true tensions ``T`` (k, nc): (stable (k,), theta (k, nj), tips (k, 3), the
    engine's blocks (k, size) with the terms and H at each answer). A solver that keeps no blocks (Gauss-Seidel):
    they are formed at its answers."""
    params, k = prob.params, T.shape[0]
    g = prob.gravity[None] if k == 1 else np.broadcast_to(prob.gravity, (k, 3)).copy()
    res = solve_batch(params, T, g, prob.options.solver)
    ok = res.converged & ~res.unstable
    blocks, tips = res.blocks, res.tips
    if blocks is None:
        eq = JointEquations(params, T, g, params.mu)
        terms = eq.residual(res.theta)
        eq.jacobian(terms, res.theta)
        blocks, tips = terms.blocks, terms.tip
    return ok, res.theta, tips, blocks


def _evaluate(prob: InverseProblem, T: FloatArray) -> _Point | None:
    """The forward model's stable equilibrium of true tensions ``T`` (nc,), or None (none, or unstable)."""
    ok, theta, tips, blocks = _solved(prob, T[None])
    if not ok[0]:
        return None
    return _Point(prob, T, theta[0], tips[0], blocks)


def _lam_gradient(prob: InverseProblem, pt: _Point) -> FloatArray:
    """d lambda / d T (nc,) [m/N^2] along the equilibria: central differences of C(theta, T) in the tangent
    directions (S e_j, e_j) (module notes)."""
    if pt._grad is not None:
        return pt._grad
    params = prob.params
    nc = params.n_cables
    h = _FD_STEP * np.maximum(np.abs(pt.T), prob.scale * 1e-3)
    steps = np.concatenate([np.diag(h), -np.diag(h)])                        # (2nc, nc)
    T = pt.T[None, :] + steps
    theta = pt.theta[None, :] + steps @ pt.S.T
    eq = JointEquations(params, T, prob.gravity, params.mu)
    terms = eq.residual(theta)
    eq.jacobian(terms, theta)
    lam = _sensitivities(prob, terms.blocks)[3]
    pt._grad = (lam[:nc] - lam[nc:]) / (2.0 * h)
    return pt._grad


# ---- a small box-constrained QP ----------------------------------------------------------------------------------
def box_qp(G: npt.ArrayLike, g: npt.ArrayLike, lo: npt.ArrayLike, hi: npt.ArrayLike, *,
           max_iterations: int | None = None) -> FloatArray:
    """min 0.5 x^T G x + g^T x  s.t.  lo <= x <= hi, for G (n, n) positive definite and lo <= 0 <= hi: a primal
    active-set method from x = 0 (finite: each iteration fixes a variable at a bound or frees one whose
    multiplier has the wrong sign).

    Examples
    --------
    >>> box_qp(np.eye(2), [-2.0, 1.0], [-1.0, -1.0], [1.0, 1.0]).tolist()
    [1.0, -1.0]
    """
    G, g = np.asarray(G, dtype=float), np.asarray(g, dtype=float)
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    n = g.size
    x = np.clip(np.zeros(n), lo, hi)
    fixed = np.zeros(n, dtype=bool)
    for _ in range(max_iterations or 4 * n + 4):
        free = ~fixed
        target = x.copy()
        if free.any():
            rhs = -(g[free] + G[np.ix_(free, fixed)] @ x[fixed])
            target[free] = np.linalg.solve(G[np.ix_(free, free)], rhs)
        d = target - x
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(d > 0, (hi - x) / d, np.where(d < 0, (lo - x) / d, np.inf))
        room[fixed] = np.inf
        alpha = float(min(1.0, room.min())) if n else 1.0
        x = x + alpha * d
        if alpha < 1.0:
            j = int(np.argmin(room))
            x[j] = hi[j] if d[j] > 0 else lo[j]
            fixed[j] = True
            continue
        grad = G @ x + g
        wrong = np.where(fixed & (x <= lo), -grad, 0.0) + np.where(fixed & (x >= hi), grad, 0.0)
        wrong[~fixed] = 0.0
        if wrong.size == 0 or wrong.max() <= 1e-14 * (1.0 + np.abs(g).max()):
            return x
        fixed[int(np.argmax(wrong))] = False
    return x


# ---- reach: Levenberg-Marquardt on the tip miss, the box kept ---------------------------------------------------
def _reach(prob: InverseProblem, target: FloatArray, pt: _Point, max_iterations: int) -> tuple[_Point, int]:
    """The tension set nearest to ``target`` from ``pt`` (a local minimum of the distance in the range, or the
    target itself within _TIP_TOLERANCE), and the iterations taken: Levenberg-Marquardt, each step the
    box-constrained quadratic program of the linearised miss (:func:`box_qp`), the damping set by how well the
    linearisation predicted the step's gain (Nielsen's rule: it falls fast where the model holds, which a tip
    near a fold of the workspace, moved by large tensions in a weak direction, needs)."""
    r = pt.tip - target
    dist = float(np.linalg.norm(r))
    mu, nu = 0.0, 2.0
    it = 0
    while it < max_iterations and dist > _TIP_TOLERANCE:
        it += 1
        A = pt.A
        AtA, grad = A.T @ A, A.T @ r
        base = float(np.trace(AtA)) / AtA.shape[0]
        trial = None
        while mu <= 1e8:
            G = AtA + (mu + 1e-12) * base * np.eye(AtA.shape[0])
            d = box_qp(G, grad, prob.lo - pt.T, prob.hi - pt.T)
            if not np.any(d):
                break
            trial = _evaluate(prob, np.clip(pt.T + d, prob.lo, prob.hi))
            if trial is not None:
                new = float(np.linalg.norm(trial.tip - target))
                predicted = dist * dist - float(np.sum((r + A @ d) ** 2))
                rho = (dist * dist - new * new) / predicted if predicted > 0 else -1.0
                if new < dist:
                    mu = mu * max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3) if rho > 0 else mu
                    nu = 2.0
                    if mu < 1e-12:
                        mu = 0.0
                    break
            trial = None
            mu, nu = (mu * nu, 2.0 * nu) if mu > 0 else (1e-6, 2.0)
        if trial is None:
            break                                          # no step lowers the miss: a local minimum in the range
        new = float(np.linalg.norm(trial.tip - target))
        pt, r = trial, trial.tip - target
        stalled = dist - new <= 1e-13 + 1e-9 * dist
        dist = new
        if stalled:                                        # away from the target: the closest tip
            break
    return pt, it


# ---- the reduced-gradient descent on the target's family ------------------------------------------------------
class _Objective(enum.Enum):
    TOTAL = "total"              #: sum of the commanded tensions
    LEAST_COMPLIANCE = "least"   #: lambda
    MOST_COMPLIANCE = "most"     #: -lambda
    DISTANCE = "distance"        #: 0.5 |p - p*|^2 (the target given apart)


def _objective(prob: InverseProblem, kind: _Objective, pt: _Point, aim: FloatArray) -> tuple[float, FloatArray]:
    if kind is _Objective.TOTAL:
        return float(prob.weights @ pt.T), prob.weights
    if kind is _Objective.DISTANCE:
        r = pt.tip - aim
        return 0.5 * float(r @ r), pt.A.T @ r
    sign = 1.0 if kind is _Objective.LEAST_COMPLIANCE else -1.0
    return sign * pt.lam, sign * _lam_gradient(prob, pt)


def _constraints(prob: InverseProblem, pt: _Point, target: FloatArray | None, bound: float | None
                 ) -> tuple[FloatArray, FloatArray]:
    """(c (m,), J (m, nc)): the tip on ``target`` (3 rows, if given) and lambda = ``bound`` (1 row, if given)."""
    rows, jac = [], []
    if target is not None:
        rows.append(pt.tip - target)
        jac.append(pt.A)
    if bound is not None:
        rows.append(np.array([pt.lam - bound]))
        jac.append(_lam_gradient(prob, pt)[None, :])
    nc = prob.params.n_cables
    if not rows:
        return np.zeros(0), np.zeros((0, nc))
    return np.concatenate(rows), np.concatenate(jac)


def _feasible(c: FloatArray, target: FloatArray | None, bound: float | None) -> bool:
    tip_ok = target is None or math.sqrt(float(c[:3] @ c[:3])) <= _TIP_TOLERANCE
    comp_ok = bound is None or abs(float(c[-1])) <= 1e-10 * bound
    return tip_ok and comp_ok


def _restore(prob: InverseProblem, T: FloatArray | _Point, basic: npt.NDArray[np.intp], target: FloatArray | None,
             bound: float | None, iterations: int = 12, rows: npt.NDArray[np.intp] | None = None) -> _Point | None:
    """Newton on the constraints by the ``basic`` tensions from ``T`` (or a point already evaluated; the others
    fixed): the point on them, or None (no equilibrium, a basic tension out of range, no convergence). On the tip
    alone (:func:`_restore_tip`) the Jacobian is carried by Broyden's update between exact ones."""
    if bound is None:
        return _restore_tip(prob, T, basic, target, iterations, rows)
    pt = T if isinstance(T, _Point) else _evaluate(prob, T)
    last = math.inf
    for _ in range(iterations):
        if pt is None:
            return None
        c, J = _constraints(prob, pt, target, bound)
        if _feasible(c, target, bound):
            return pt
        if rows is not None:                               # the independent constraints (see _independent_rows)
            c, J = c[rows], J[rows]
        size = float(np.abs(c).max())
        if size >= last:                                   # not converging
            return None
        last = size
        try:
            step = _solve(J[:, basic], -c)
        except np.linalg.LinAlgError:
            return None
        T = pt.T.copy()
        T[basic] += step
        if not np.all((T >= prob.lo_tol) & (T <= prob.hi_tol)):
            return None
        pt = _evaluate(prob, np.minimum(np.maximum(T, prob.lo), prob.hi))
    if pt is None:
        return None
    c, _ = _constraints(prob, pt, target, bound)
    return pt if _feasible(c, target, bound) else None


def _restore_tip(prob: InverseProblem, T: FloatArray | _Point, basic: npt.NDArray[np.intp], target: FloatArray | None,
                 iterations: int, rows: npt.NDArray[np.intp] | None) -> _Point | None:
    """:func:`_restore` on the tip alone: Newton with the Jacobian carried by Broyden's update between exact ones (a
    step that does not cut the miss a thousandfold takes the exact one), so a point that converges fast needs no
    sensitivities of its own. The miss, the basic columns and the step are a few numbers: Python floats (a numpy
    call on three of them costs more than the arithmetic), the update formed only where a step uses it."""
    pt = T if isinstance(T, _Point) else _evaluate(prob, T)
    if target is None:                                     # nothing to hold
        return pt
    keep = None if rows is None or len(rows) == 3 else rows.tolist()
    cols = basic.tolist()
    goal = target.tolist()
    lo, hi, lo_tol, hi_tol = prob.lo.tolist(), prob.hi.tolist(), prob.lo_tol.tolist(), prob.hi_tol.tolist()
    last = math.inf
    JB: list[list[float]] | None = None
    before: tuple[list[float], list[float]] | None = None    # (the last step, the miss it started from)
    for _ in range(iterations):
        if pt is None:
            return None
        x, y, z = pt.tip.tolist()
        miss = [x - goal[0], y - goal[1], z - goal[2]]
        if math.sqrt(miss[0] * miss[0] + miss[1] * miss[1] + miss[2] * miss[2]) <= _TIP_TOLERANCE:
            return pt
        c = miss if keep is None else [miss[i] for i in keep]
        size = max(abs(v) for v in c)
        if size >= last:                                   # not converging
            return None
        if JB is None or size > 1e-3 * last:               # not superlinear: the exact Jacobian
            A = pt.A.tolist()
            JB = [[A[i][j] for j in cols] for i in (range(3) if keep is None else keep)]
        elif before is not None:                           # Broyden's update of the basic columns by the last step
            step, c_old = before
            ss = sum(v * v for v in step)
            for row, ci, co in zip(JB, c, c_old):
                r = (ci - co - sum(a * v for a, v in zip(row, step))) / ss
                for k, v in enumerate(step):
                    row[k] += r * v
        last = size
        try:
            step = _gauss([row[:] for row in JB], [-v for v in c])
        except np.linalg.LinAlgError:
            return None
        Tn = pt.T.tolist()
        for j, v in zip(cols, step):
            Tn[j] += v
        for j, t in enumerate(Tn):
            if not lo_tol[j] <= t <= hi_tol[j]:
                return None
            Tn[j] = min(max(t, lo[j]), hi[j])
        before = (step, c)
        pt = _evaluate(prob, np.array(Tn))
    if pt is None:
        return None
    c = pt.tip - target
    return pt if math.sqrt(float(c @ c)) <= _TIP_TOLERANCE else None


_ALL_ROWS = {m: np.arange(m) for m in range(4)}


def _solve(M: FloatArray, b: FloatArray) -> FloatArray:
    """x with M x = b for a small square M (the basic tensions' systems, m <= 4): :func:`_gauss` (numpy's solve
    costs more in its checks than in the arithmetic here); LinAlgError where M is singular. Larger systems go to
    numpy."""
    if len(b) > 4:
        return np.linalg.solve(M, b)
    return np.array(_gauss(M.tolist(), b.tolist()))


def _gauss(a: list[list[float]], b: list[float]) -> list[float]:
    """x with a x = b (a: n rows of n floats, overwritten): Gaussian elimination with partial pivoting on Python
    floats; LinAlgError where a pivot is below 1e-15 of a's largest entry."""
    n = len(b)
    if n == 3:
        return _gauss3(a, b)
    for row, v in zip(a, b):
        row.append(v)
    scale = 0.0
    for row in a:
        for k in range(n):
            v = abs(row[k])
            if v > scale:
                scale = v
    tiny = 1e-300 + 1e-15 * scale
    for k in range(n):
        piv, best = k, abs(a[k][k])
        for i in range(k + 1, n):
            v = abs(a[i][k])
            if v > best:
                piv, best = i, v
        if best <= tiny:
            raise np.linalg.LinAlgError("singular matrix")
        a[k], a[piv] = a[piv], a[k]
        pk = a[k]
        d = pk[k]
        for i in range(k + 1, n):
            ai = a[i]
            f = ai[k] / d
            if f:
                for j in range(k, n + 1):
                    ai[j] -= f * pk[j]
    x = [0.0] * n
    for k in range(n - 1, -1, -1):
        ak = a[k]
        acc = 0
        for j in range(k + 1, n):
            acc += ak[j] * x[j]
        x[k] = (ak[n] - acc) / ak[k]
    return x


def _gauss3(a: list[list[float]], b: list[float]) -> list[float]:
    """:func:`_gauss` for 3 x 3, unrolled: the same operations in the same order."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    rows = [[a00, a01, a02, b[0]], [a10, a11, a12, b[1]], [a20, a21, a22, b[2]]]
    scale = max(abs(a00), abs(a01), abs(a02), abs(a10), abs(a11), abs(a12), abs(a20), abs(a21), abs(a22))
    tiny = 1e-300 + 1e-15 * scale
    piv, best = 0, abs(a00)                                # column 0: the first of the largest
    if abs(a10) > best:
        piv, best = 1, abs(a10)
    if abs(a20) > best:
        piv, best = 2, abs(a20)
    if best <= tiny:
        raise np.linalg.LinAlgError("singular matrix")
    rows[0], rows[piv] = rows[piv], rows[0]
    r0, r1, r2 = rows
    d = r0[0]
    for r in (r1, r2):
        f = r[0] / d
        if f:
            r[1] -= f * r0[1]
            r[2] -= f * r0[2]
            r[3] -= f * r0[3]
    if abs(r2[1]) > abs(r1[1]):                            # column 1
        r1, r2 = r2, r1
    if abs(r1[1]) <= tiny:
        raise np.linalg.LinAlgError("singular matrix")
    f = r2[1] / r1[1]
    if f:
        r2[2] -= f * r1[2]
        r2[3] -= f * r1[3]
    if abs(r2[2]) <= tiny:
        raise np.linalg.LinAlgError("singular matrix")
    x2 = r2[3] / r2[2]
    x1 = (r1[3] - r1[2] * x2) / r1[1]
    x0 = (r0[3] - (r0[1] * x1 + r0[2] * x2)) / r0[0]
    return [x0, x1, x2]


def _independent_rows(J: FloatArray) -> npt.NDArray[np.intp]:
    """The rows of J (normalised) that are independent (Gram-Schmidt with pivoting, to 1e-9): where the tip can
    move in fewer directions than it has coordinates (no gravity: the paper's robot bends in two planes only, so
    its tip stays on a surface), the dependent rows hold on the family by themselves."""
    m = J.shape[0]
    if m == 0:
        return np.zeros(0, dtype=np.intp)
    if m == 1:
        return _ALL_ROWS[1]
    if m <= 3:                                          # the usual case: the Gram determinant says it at once
        G = (J @ J.T).tolist()                          # of the rows normalised: det(J J^T) / prod |J_i|^2
        norms = [max(math.sqrt(G[i][i]), 1e-300) for i in range(m)]
        if _det([[G[i][j] / (norms[i] * norms[j]) for j in range(m)] for i in range(m)]) > 1e-12:
            return _ALL_ROWS[m]
    R = J / np.maximum(np.sqrt(np.einsum("ij,ij->i", J, J))[:, None], 1e-300)
    first = None
    chosen: list[int] = []
    for _ in range(m):
        norms = np.einsum("ij,ij->i", R, R)
        norms[chosen] = -1.0
        k = int(np.argmax(norms))
        size = math.sqrt(max(float(norms[k]), 0.0))
        first = size if first is None else first
        if size <= 1e-9 * first:
            break
        q = R[k] / size
        R = R - np.outer(R @ q, q)
        chosen.append(k)
    return np.array(sorted(chosen), dtype=np.intp)


def _det(G: list[list[float]]) -> float:
    """The determinant of a 2 x 2 or 3 x 3 matrix of floats."""
    if len(G) == 2:
        (a, b), (c, d) = G
        return a * d - b * c
    (a, b, c), (d, e, f), (g, h, i) = G
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def _basis(J: FloatArray, free: npt.NDArray[np.bool_], room: FloatArray | None = None
           ) -> npt.NDArray[np.intp] | None:
    """m basic tensions among the free ones whose columns of J (rows normalised) are best conditioned (Gram-Schmidt
    with column pivoting: each next the column with the most left beyond the ones taken, weighed by ``room``
    (nc,) in [0, 1], how far each is from its bounds, so that a tension near a bound is left out of the basis where
    another can stand in: the restoration would push it across), or None where the free ones cannot move the
    constraints independently."""
    m = J.shape[0]
    idx = np.flatnonzero(free)
    if idx.size < m:
        return None
    if m == 0:
        return np.zeros(0, dtype=np.intp)
    if idx.size == m:                                   # a vertex: no choice (a singular J_B fails its solve)
        return idx
    R = (J / np.maximum(np.sqrt(np.einsum("ij,ij->i", J, J))[:, None], 1e-300))[:, idx].copy()
    first = None
    chosen = []
    weight = np.ones(idx.size) if room is None else np.maximum(room[idx], 1e-6)
    for _ in range(m):
        norms = np.einsum("ij,ij->j", R, R)
        norms[chosen] = -1.0
        k = int(np.argmax(norms * weight))
        size = math.sqrt(max(float(norms[k]), 0.0))
        first = size if first is None else first
        if size <= 1e-9 * first:
            k = int(np.argmax(norms))                     # the well-placed ones cannot: the best conditioned
            size = math.sqrt(max(float(norms[k]), 0.0))
            if size <= 1e-9 * first:
                return None
        q = R[:, k] / size
        R -= np.outer(q, q @ R)
        chosen.append(k)
    return idx[np.sort(chosen)]


def _kkt(prob: InverseProblem, grad: FloatArray, J: FloatArray, free: npt.NDArray[np.bool_],
         basic: npt.NDArray[np.intp] | None, pt: _Point, bound_active: bool) -> tuple[KKT, FloatArray, float]:
    """The KKT record at ``pt``: multipliers from the basic tensions, the reduced gradient on the other free ones,
    the bounds' multipliers on the fixed ones (and the compliance bound's, last, must be >= 0); with the reduced
    gradient (nc,) and max |grad| (the scale of both tolerances)."""
    m = J.shape[0]
    lam = _solve(J[:, basic].T, -grad[basic]) if m and basic is not None else np.zeros(m)
    reduced = grad + lam @ J                                         # 0 on the basic tensions
    # per tension, on floats (a few of them: numpy's calls cost more than the arithmetic); NaN propagates
    norm = 0.0
    for v in grad.tolist():
        if not abs(v) <= norm:
            norm = abs(v)
    norm = max(norm, 1e-300)                                        # (NaN stays NaN)
    tol = _KKT_TOLERANCE * norm
    free_l = free.tolist()
    lower = [not f and t <= lo for f, t, lo in zip(free_l, pt.T.tolist(), prob.lo_at.tolist())]
    upper = [not f and not low and t >= hi for f, low, t, hi in zip(free_l, lower, pt.T.tolist(), prob.hi_at.tolist())]
    mult = [0.0 if f else r for f, r in zip(free_l, reduced.tolist())]
    worst = wrong = 0.0
    for f, low, up, r in zip(free_l, lower, upper, reduced.tolist()):
        size = abs(r) if f else -r if low else r if up else 0.0      # free: |reduced|; fixed: the wrong sign's
        if f and not size <= worst:
            worst = size
        elif not f and not size <= wrong:
            wrong = size
    held = all(f or low or up for f, low, up in zip(free_l, lower, upper))   # every fixed tension at a bound
    stationarity = worst / norm
    sign_ok = wrong <= tol and held                                  # a tension held anywhere but at a bound: no KKT
    if bound_active and m:
        sign_ok = sign_ok and bool(lam[-1] >= -tol / max(float(np.abs(J[-1]).max()), 1e-300))
    mult, lower, upper = np.array(mult), np.array(lower, dtype=bool), np.array(upper, dtype=bool)
    satisfied = bool(stationarity <= _KKT_TOLERANCE and sign_ok)
    # (``end``: the descent sets it where it ends; this point's own record says only whether the conditions hold)
    kkt = KKT(stationarity, mult, lower, upper, lam, satisfied, DescentEnd.KKT if satisfied else DescentEnd.NO_STEP)
    return kkt, reduced, norm


@dataclass
class _Descent:
    pt: _Point
    free: npt.NDArray[np.bool_]
    bound_active: bool
    kkt: KKT | None
    iterations: int
    model: tuple | None = None          #: (partition, reduced Hessian model) at the end: the next target's start


def _at_bound(prob: InverseProblem, T: FloatArray) -> npt.NDArray[np.bool_]:
    return (T <= prob.lo_at) | (T >= prob.hi_at)


def _descend(prob: InverseProblem, kind: _Objective, pt: _Point, *, target: FloatArray | None,
             aim: FloatArray | None = None, bound: float | None = None, bound_active: bool = False,
             max_iterations: int = 60, model: tuple | None = None) -> _Descent:
    """The generalised reduced-gradient method (module notes) from a point on the constraints: the tip on
    ``target`` (if given) and, where ``bound`` is given, lambda <= bound (an equality while ``bound_active``).
    Tensions at a bound start fixed there; the others are free. ``model``: a previous descent's end (its
    partition and reduced Hessian model), kept where the partition is the same (a trajectory's next target).

    Where no step along the reduced gradient lowers the objective (the forward solve lands on another equilibrium,
    or on none), the steps off each bound that lower it to first order are tried (:func:`_off_bound`) before the
    descent ends; the record says why it ended (:class:`DescentEnd`)."""
    aim = target if aim is None else aim
    free = ~_at_bound(prob, pt.T)
    last_key, B = model if model is not None else (None, None)   # the reduced Hessian's model (superbasic coords)
    prev: tuple[FloatArray, FloatArray] | None = None     # (superbasic step, its reduced gradient) for BFGS
    kkt = None
    end = DescentEnd.ITERATIONS
    last: tuple[_Point, npt.NDArray[np.bool_]] | None = None     # the point before the last step, its free tensions
    it = 0
    while it < max_iterations:
        it += 1
        active_bound = bound if bound_active else None
        face = _face(prob, kind, pt, aim, target, active_bound, free, bound_active)
        if face is None:                                   # the free tensions cannot hold the constraints apart
            kkt = None
            if last is not None:                           # the step that came here is undone: no step from there
                pt, free = last
                face = _face(prob, kind, pt, aim, target, active_bound, free, bound_active)
                kkt = None if face is None else face[5]
                end = DescentEnd.NO_STEP
            break
        f, grad, J, rows, basic, kkt, reduced_all, gnorm = face
        lam = kkt.constraint_multipliers
        nonbasic = free.copy()
        nonbasic[basic] = False
        superbasic = np.flatnonzero(nonbasic)
        reduced = reduced_all[superbasic]
        if float(np.abs(reduced).max(initial=0.0)) <= _KKT_TOLERANCE * gnorm:
            if kkt.satisfied:
                end = DescentEnd.KKT
                break
            mult = kkt.bound_multipliers
            wrong = np.where(kkt.at_lower, -mult, 0.0) + np.where(kkt.at_upper, mult, 0.0)
            if bound_active and lam.size and lam[-1] < 0 and \
                    -lam[-1] * float(np.abs(J[-1]).max()) >= wrong.max(initial=0.0):
                bound_active = False                      # the compliance bound no longer binds
            elif wrong.max(initial=0.0) > 0:
                free[int(np.argmax(wrong))] = True        # free the tension whose bound pushes the wrong way
            else:
                end = DescentEnd.NO_STEP
                break
            B, prev = None, None
            continue
        key = (tuple(basic), tuple(superbasic), bound_active)
        if key != last_key:
            B, prev, last_key = None, None, key
        elif prev is not None and B is not None:           # BFGS on the reduced gradient
            s, y = prev
            sy = float(s @ y)
            if sy > 1e-12 * float(np.linalg.norm(s)) * float(np.linalg.norm(y)):
                Bs = B @ s
                B = B - np.outer(Bs, Bs) / float(s @ Bs) + np.outer(y, y) / sy
        if B is None:
            d_s = -reduced / float(np.abs(reduced).max()) * 0.05 * prob.scale   # a first step of 5 % of the scale
        else:
            d_s = -np.linalg.solve(B, reduced)
        d = np.zeros_like(pt.T)
        d[superbasic] = d_s
        if basic.size:
            d[basic] = -_solve(J[:, basic], J[:, superbasic] @ d_s)
        moved, binds, tried = _line_search(prob, kind, pt, d, float(reduced @ d_s), f, free, basic, target, aim,
                                           bound, bound_active, rows)
        if binds:                                          # from here on lambda = bound (restored onto it)
            _, J4 = _constraints(prob, pt, target, bound)
            rows4 = _independent_rows(J4)
            basic4 = _basis(J4[rows4], free)
            on = None if basic4 is None else _restore(prob, pt.T, basic4, target, bound, rows=rows4)
            if on is None:
                end = DescentEnd.NO_STEP
                break
            pt, bound_active, B, prev = on, True, None, None
            continue
        if moved is None:
            if B is not None:                              # a poor model: restart it with a gradient step
                B, prev, last_key = None, None, None
                continue
            # no step along the reduced gradient: what the step met, then the steps off the bounds (the active set)
            failed = [_failed_step(prob, pt, d, tried)]
            off, j = _off_bound(prob, kind, pt, f, grad, gnorm, J, free, target, aim, bound, bound_active, rows,
                                failed)
            if off is None:
                end = _failed_end(failed)
                break
            last = (pt, free.copy())
            free[j] = True
            free &= ~_at_bound(prob, off.T)
            pt, B, prev, last_key = off, None, None, None
            continue
        last = (pt, free.copy())
        free &= ~_at_bound(prob, moved.T)                  # a tension that met its bound is fixed there
        _, grad_new = _objective(prob, kind, moved, aim)
        _, J_new = _constraints(prob, moved, target, active_bound)
        J_new = J_new[rows]
        try:
            lam_new = _solve(J_new[:, basic].T, -grad_new[basic]) if basic.size else np.zeros(0)
            s = (moved.T - pt.T)[superbasic]
            y = (grad_new + J_new.T @ lam_new)[superbasic] - reduced
            prev = (s, y)
            if B is None:                                  # the first model: the secant's scale
                sy = float(s @ y)
                B = np.eye(superbasic.size) * (sy / float(s @ s) if sy > 0 else gnorm / prob.scale)
                prev = None
        except np.linalg.LinAlgError:
            prev = None
        pt = moved
    else:                                                  # the iteration limit: the record of the point it ends on
        face = _face(prob, kind, pt, aim, target, bound if bound_active else None, free, bound_active)
        kkt = None if face is None else face[5]
    if kkt is not None:
        kkt = replace(kkt, end=DescentEnd.KKT if kkt.satisfied else end)
    return _Descent(pt, free, bound_active, kkt, it, None if B is None else (last_key, B))


def _face(prob: InverseProblem, kind: _Objective, pt: _Point, aim: FloatArray, target: FloatArray | None,
          active_bound: float | None, free: npt.NDArray[np.bool_], bound_active: bool) -> tuple | None:
    """The descent's view of ``pt`` with the ``free`` tensions: (f, its gradient, the independent constraints'
    Jacobian J, their rows, the basic tensions, the KKT record, the reduced gradient, its scale), or None where the
    free tensions cannot hold the constraints apart."""
    f, grad = _objective(prob, kind, pt, aim)
    if target is not None and active_bound is None:        # the tip alone: the point's own rows (kept on it)
        J, rows = pt.A, pt.rows
        if len(rows) < 3:
            J = J[rows]
    else:
        _, J = _constraints(prob, pt, target, active_bound)
        rows = _independent_rows(J)
        J = J[rows]
    slack = np.minimum(pt.T - prob.lo, prob.hi - pt.T) / (0.01 * prob.scale)
    basic = _basis(J, free, np.minimum(np.maximum(slack, 0.0), 1.0))
    if basic is None:
        return None
    kkt, reduced_all, gnorm = _kkt(prob, grad, J, free, basic, pt, bound_active)
    return f, grad, J, rows, basic, kkt, reduced_all, gnorm


def _line_search(prob: InverseProblem, kind: _Objective, pt: _Point, d: FloatArray, slope: float, f: float,
                 free: npt.NDArray[np.bool_], basic: npt.NDArray[np.intp], target: FloatArray | None,
                 aim: FloatArray, bound: float | None, bound_active: bool, rows: npt.NDArray[np.intp]
                 ) -> tuple[_Point | None, bool, list[float]]:
    """The descent's backtracking search along ``d`` (nc,) (``slope``: the objective's first-order change per unit
    step; the ``free`` tensions stop at their bounds), each trial restored onto the constraints by the ``basic``
    tensions: (the point that lowers the objective enough, or None; whether the compliance bound is met first, the
    steps tried)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(d > 0, (prob.hi - pt.T) / d, np.where(d < 0, (prob.lo - pt.T) / d, np.inf))
    room[~free] = np.inf
    alpha_max = float(room.min())
    hit = int(np.argmin(room))
    alpha = min(1.0, alpha_max)
    active_bound = bound if bound_active else None
    tried: list[float] = []
    for _ in range(30):
        tried.append(alpha)
        T = np.clip(pt.T + alpha * d, prob.lo, prob.hi)
        if alpha == alpha_max:
            T[hit] = prob.hi[hit] if d[hit] > 0 else prob.lo[hit]
        trial = _restore(prob, T, basic, target, active_bound, rows=rows)
        if trial is not None and bound is not None and not bound_active and trial.lam > bound:
            # the compliance bound is crossed: shorten the step to land near it (linear in alpha), then bind it
            frac = (bound - pt.lam) / max(trial.lam - pt.lam, 1e-300)
            if frac < 1e-3:
                return None, True, tried
            alpha *= min(frac, 0.999)
            continue
        if trial is not None:
            f_new, _ = _objective(prob, kind, trial, aim)
            if f_new <= f + 1e-4 * alpha * slope or f_new < f - 1e-14 * abs(f):
                return trial, False, tried
        alpha *= 0.5
        if alpha * float(np.abs(d).max()) < 1e-15 * prob.scale:
            break
    return None, False, tried


def _off_bound(prob: InverseProblem, kind: _Objective, pt: _Point, f: float, grad: FloatArray, gnorm: float,
               J: FloatArray, free: npt.NDArray[np.bool_], target: FloatArray | None, aim: FloatArray,
               bound: float | None, bound_active: bool, rows: npt.NDArray[np.intp], failed: list[DescentEnd]
               ) -> tuple[_Point | None, int]:
    """Where the reduced gradient's step failed at ``pt``: the steps off each bound that lower the objective to
    first order, steepest first, each tension moving off its bound with the free ones compensating on the
    constraints (the least-norm change, so that no one of them is held: the failed step is one direction of many),
    each searched by :func:`_line_search`. (The point of the first that lowers the objective, its tension), or
    (None, -1); what each failed step met is appended to ``failed``."""
    idx = np.flatnonzero(free)
    fixed = np.flatnonzero(~free)
    if fixed.size == 0 or idx.size < J.shape[0]:
        return None, -1
    JF = np.linalg.pinv(J[:, idx])
    steps = []
    for j in fixed.tolist():
        sign = 1.0 if pt.T[j] <= prob.lo_at[j] else -1.0          # off the lower bound up, off the upper down
        d = np.zeros_like(pt.T)
        d[j] = sign
        d[idx] = -JF @ (J[:, j] * sign)
        slope = float(grad @ d)
        if slope < -_KKT_TOLERANCE * gnorm:
            steps.append((slope / float(np.abs(d).max()), j, d))
    for _, j, d in sorted(steps, key=lambda s: s[0]):
        d = d * (0.05 * prob.scale / float(np.abs(d).max()))      # a first step of 5 % of the scale
        now_free = free.copy()
        now_free[j] = True
        slack = np.minimum(pt.T - prob.lo, prob.hi - pt.T) / (0.01 * prob.scale)
        basic = _basis(J, now_free, np.minimum(np.maximum(slack, 0.0), 1.0))
        if basic is None:
            continue
        moved, _, tried = _line_search(prob, kind, pt, d, float(grad @ d), f, now_free, basic, target, aim, bound,
                                       bound_active, rows)
        if moved is not None:
            return moved, j
        failed.append(_failed_step(prob, pt, d, tried))
    return None, -1


def _failed_step(prob: InverseProblem, pt: _Point, d: FloatArray, tried: list[float]) -> DescentEnd:
    """What a failed line search from ``pt`` along ``d`` (nc,) met, at the nearest of its steps ``tried`` (every
    fifth, from the smallest) where the forward model is not smooth: the equilibrium continued from ``pt`` (the
    solve warm from its angles, no stable search) unstable or gone (FOLD); the model's own, cold-started solve on
    another equilibrium, or on none, while the continued one is stable (BRANCH_EDGE). NO_STEP where both are the
    same stable equilibrium at every one (the restoration onto the target, or the objective's decrease, failed)."""
    alphas = np.array(tried[::-1][::5])
    T = np.clip(pt.T[None, :] + alphas[:, None] * d[None, :], prob.lo, prob.hi)
    k = len(alphas)
    warm = solve_batch(prob.params, T, np.tile(prob.gravity, (k, 1)),
                       replace(prob.options.solver, stable_search=False), theta0=np.tile(pt.theta, (k, 1)))
    ok, theta, _, _ = _solved(prob, T)
    for i in range(k):
        if not (warm.converged[i] and not warm.unstable[i]):
            return DescentEnd.FOLD
        if not ok[i] or float(np.max(np.abs(theta[i] - warm.theta[i]))) > _SAME_EQUILIBRIUM:
            return DescentEnd.BRANCH_EDGE
    return DescentEnd.NO_STEP


def _failed_end(failed: list[DescentEnd]) -> DescentEnd:
    """The end of a descent whose every step from its last point failed (``failed``: what each met, none: no step
    was tried): BRANCH_EDGE where every one met the edge of the branch, FOLD where every one met a fold or that
    edge, NO_STEP otherwise."""
    if not failed or DescentEnd.NO_STEP in failed:
        return DescentEnd.NO_STEP
    return DescentEnd.FOLD if DescentEnd.FOLD in failed else DescentEnd.BRANCH_EDGE


# ---- seeds ----------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WorkspaceSample:
    """Random tension sets in range (true, (k, nc)) with their stable equilibria's tips (k, 3) [m], under one
    gravity (3,): the seeds of a cold start (reusable while gravity and the range are the same)."""

    tensions: FloatArray
    tips: FloatArray
    gravity: FloatArray
    lo: FloatArray
    hi: FloatArray

    def fits(self, prob: InverseProblem) -> bool:
        return bool(np.array_equal(self.gravity, prob.gravity) and np.array_equal(self.lo, prob.lo)
                    and np.array_equal(self.hi, prob.hi))


def workspace_sample(prob: InverseProblem, n: int | None = None, seed: int = 0) -> WorkspaceSample:
    """``n`` (default the options' ``seeds``) random tension sets in range: half uniform within a few times the
    problem's scale above the floor, half log-uniform up to a hundred times it; their stable equilibria's tips."""
    n = prob.options.seeds if n is None else n
    rng = np.random.default_rng(seed)
    nc = prob.params.n_cables
    top_u = np.minimum(prob.hi, prob.lo + 4.0 * prob.scale)
    top_l = np.minimum(prob.hi, prob.lo + 100.0 * prob.scale)
    half = n // 2
    uni = prob.lo + rng.random((half, nc)) * (top_u - prob.lo)
    low = np.maximum(prob.lo, 1e-3 * prob.scale)
    logu = np.exp(np.log(low) + rng.random((n - half, nc)) * (np.log(np.maximum(top_l, low * 1.0001)) - np.log(low)))
    T = np.clip(np.concatenate([uni, logu]), prob.lo, prob.hi)
    ok, _, tips, _ = _solved(prob, T)
    return WorkspaceSample(T[ok], np.asarray(tips)[ok], prob.gravity.copy(), prob.lo.copy(), prob.hi.copy())


# ---- the answer ---------------------------------------------------------------------------------------------------
def command_displacement(prob: InverseProblem, tensions: npt.ArrayLike, tip: npt.ArrayLike, A: npt.ArrayLike,
                         S: npt.ArrayLike | None = None, theta: npt.ArrayLike | None = None,
                         precision: float = COMMAND_PRECISION) -> float:
    """[m] how far the tip moves from ``tip`` (3,) when the commanded ``tensions`` u (n_cables,) [N] are each off by
    the relative ``precision``, in the signs that move it most to first order, both ways, and (given ``S`` and
    ``theta``) in the signs that move the joint nearest its limit toward it; inf where any of these forward solves
    has no stable equilibrium.

    ``A`` (3, n_cables) [m/N] is d p/d T at the answer, ``S`` (n_joints, n_cables) [rad/N] d theta/d T and ``theta``
    (n_joints,) [rad] its angles. The tip's first-order move per relative error of u_j is column j of
    M = A diag(gain |u| [the cable not floored]); the signs s = sign(M^T w), w the principal direction of M M^T, are
    the corner of the box |delta u_j| <= precision |u_j| that moves the tip most along w. The forward solves at
    u (1 + precision s) and u (1 - precision s) say what the model does there: next to a fold or at the edge of the
    branch the cold-started solve lands on, the tip jumps where no derivative shows it. Next to a joint limit the
    tip corner may keep its equilibrium while tensions off the other way have none inside the limits (a closest tip
    reached by bending a joint to its stop): the third solve, at the corner that turns that joint toward its limit
    (the signs of row k of S diag(gain |u|), times theta_k's), says so.

    Examples
    --------
    >>> from snake_statics_core.model import paper_data
    >>> prob = inverse_problem(paper_data.experiment_robot())
    >>> out = solve_inverse(prob, [-0.082, 0.0, 0.1292])
    >>> out.precision_displacement < 1e-6, out.ill_conditioned
    (True, False)
    """
    u = np.asarray(tensions, dtype=float)
    scale = prob.gain * np.abs(u) * ((prob.gain * u + prob.bias) > 0.0)      # (a floored cable moves nothing)
    M = np.asarray(A, dtype=float) * scale[None, :]
    w = np.linalg.eigh(M @ M.T)[1][:, -1]
    s = np.where(M.T @ w >= 0.0, 1.0, -1.0)
    corners = [s, -s]
    if S is not None and theta is not None:
        th = np.asarray(theta, dtype=float)
        k = int(np.argmax(np.abs(th)))
        turn = np.asarray(S, dtype=float)[k] * scale * (1.0 if th[k] >= 0.0 else -1.0)
        corners.append(np.where(turn >= 0.0, 1.0, -1.0))
    U = u[None, :] * (1.0 + precision * np.array(corners))
    ok, _, tips, _ = _solved(prob, true_tensions(prob.params, U))
    if not ok.all():
        return math.inf
    return float(np.sqrt(np.max(np.sum((np.asarray(tips) - np.asarray(tip, dtype=float)) ** 2, axis=1))))


def _result(prob: InverseProblem, target: FloatArray, pt: _Point, status: InverseStatus, iterations: int,
            kkt: KKT | None, free: npt.NDArray[np.bool_], model: tuple | None = None) -> InverseResult:
    lo_u, hi_u = prob.options.tension_range
    readings = np.clip((pt.T - prob.bias) / prob.gain, lo_u, hi_u)
    miss = pt.tip - target
    distance = math.sqrt(float(miss @ miss))
    bound = prob.options.max_compliance
    lam = pt.lam
    met = bound is None or lam <= bound * (1.0 + 1e-9)
    moved = command_displacement(prob, readings, pt.tip, pt.A, pt.S, pt.theta)
    return InverseResult(status, readings, pt.T.copy(), target.copy(), pt.tip.copy(), pt.quat.copy(), distance,
                         distance <= REACH_TOLERANCE, pt.theta.copy(), pt.C.copy(), lam, iterations, kkt, met,
                         prob.gravity.copy(), moved, not moved <= CONDITION_TOLERANCE, free.copy(), pt, model)


def _check_target(target: npt.ArrayLike) -> FloatArray:
    p = np.array(target, dtype=float)
    if p.shape != (3,) or not all(math.isfinite(v) and abs(v) <= MAX_POSITION for v in p.tolist()):
        raise InputError(f"the target must be 3 finite coordinates within +-{MAX_POSITION:g} m (x, y, z in base_link), "
                         f"got {np.asarray(target).tolist()}")
    return p


def _start_points(prob: InverseProblem, target: FloatArray, start: InverseResult | None,
                  sample: WorkspaceSample | None) -> list[_Point]:
    """Where the reach starts: the previous answer's tensions (a warm start), else the workspace sample's tension
    sets nearest to the target."""
    points = []
    if start is not None and start.cable_tensions.shape == (prob.params.n_cables,):
        pt = _evaluate(prob, np.clip(start.cable_tensions, prob.lo, prob.hi))
        if pt is not None:
            points.append(pt)
    if points:
        return points
    if sample is None or not sample.fits(prob):
        sample = workspace_sample(prob)
    if len(sample.tips) == 0:
        return []
    dist = np.linalg.norm(sample.tips - target, axis=1)
    for i in np.argsort(dist)[:4]:
        pt = _evaluate(prob, sample.tensions[i])
        if pt is not None:
            points.append(pt)
    return points


def _warm(prob: InverseProblem, target: FloatArray, start: InverseResult) -> _Point | None:
    """The previous answer moved onto the new target by its own free tensions (its bounds kept), or None."""
    if not start.reachable:
        return None
    pt = start.point
    if not isinstance(pt, _Point) or not (pt._prob is prob or np.array_equal(start.gravity, prob.gravity) and
                                          np.all(pt.T >= prob.lo) and np.all(pt.T <= prob.hi)):
        pt = _evaluate(prob, np.clip(start.cable_tensions, prob.lo, prob.hi))
    if pt is None:
        return None
    return _restore_on(prob, pt, target)


def _restore_on(prob: InverseProblem, pt: _Point, target: FloatArray) -> _Point | None:
    """``pt`` moved onto ``target`` by its free tensions (those at a bound kept there), or None."""
    rows = pt.rows
    basic = _basis(pt.A if len(rows) == 3 else pt.A[rows], ~_at_bound(prob, pt.T))
    if basic is None:
        return None
    return _restore_tip(prob, pt, basic, target, 12, rows)


def solve_inverse(prob: InverseProblem, target: npt.ArrayLike, *, start: InverseResult | None = None,
                  sample: WorkspaceSample | None = None) -> InverseResult:
    """The tensions of ``prob`` for the tip ``target`` (3,) [m, base_link] (docs/CONVENTIONS.md, "Inverse statics").

    Without a compliance bound: the tensions in range whose stable equilibrium puts the tip on the target with
    the least total commanded tension (status REACHED, KKT checked), or, where none reaches it, the closest
    reachable tip (CLOSEST). With ``max_compliance`` C: among the tensions whose largest tip compliance is at most
    C, those whose tip is closest to the target, the least total among those on it; NO_STIFFNESS where no
    tension set in range (along the target's own, scaled up) is that stiff.

    ``start``: the previous target's answer (a trajectory's warm start); ``sample``: a workspace sample to seed a
    cold start (:func:`workspace_sample`; made here when missing).

    Examples
    --------
    >>> from snake_statics_core.model import paper_data
    >>> prob = inverse_problem(paper_data.experiment_robot())
    >>> out = solve_inverse(prob, [-0.082, 0.0, 0.1292])
    >>> out.status.value, round(float(out.tensions.sum()), 3), out.kkt.satisfied
    ('reached', 11.704, True)
    """
    target = _check_target(target)
    opts = prob.options
    iterations = 0
    best = None if start is None else _warm(prob, target, start)
    if best is None:
        starts = _start_points(prob, target, start, sample)
        seeded = start is None
        while True:
            for pt in starts:
                found, it = _reach(prob, target, pt, opts.max_iterations)
                iterations += it
                if best is None or np.linalg.norm(found.tip - target) < np.linalg.norm(best.tip - target):
                    best = found
                if np.linalg.norm(best.tip - target) <= _TIP_TOLERANCE:
                    break
            if seeded or (best is not None and np.linalg.norm(best.tip - target) <= _TIP_TOLERANCE):
                break
            starts, seeded = _start_points(prob, target, None, sample), True   # the warm start missed: the seeds
    if best is None:
        raise InputError("no tension set in the range has a stable equilibrium")
    miss = best.tip - target
    dist = math.sqrt(float(miss @ miss))
    reached = dist <= REACH_TOLERANCE
    if reached and dist > _TIP_TOLERANCE:                  # onto the target to rounding
        tight = _restore_on(prob, best, target)
        best = best if tight is None else tight
    if reached:
        desc = _descend(prob, _Objective.TOTAL, best, target=target, max_iterations=opts.max_iterations,
                        model=None if start is None else start.model)
        iterations += desc.iterations
        pt, kkt, free = desc.pt, desc.kkt, desc.free
        status = InverseStatus.REACHED
    else:
        pt, kkt, free = best, None, ~_at_bound(prob, best.T)
        status = InverseStatus.CLOSEST
    bound = opts.max_compliance
    if bound is None or pt.lam <= bound:
        return _result(prob, target, pt, status, iterations, kkt, free, desc.model if reached else None)
    return _stiff(prob, target, pt, reached, iterations)


def _stiff(prob: InverseProblem, target: FloatArray, pt: _Point, reached: bool, iterations: int) -> InverseResult:
    """The answer under the compliance bound, where the bound-free answer ``pt`` is too compliant."""
    bound = prob.options.max_compliance
    assert bound is not None
    its = prob.options.max_iterations
    starts = [pt]
    if reached:                                          # the stiffest tensions that hold the target
        stiff = _descend(prob, _Objective.LEAST_COMPLIANCE, pt, target=target, max_iterations=its)
        iterations += stiff.iterations
        if stiff.pt.lam <= bound:                        # the least total of those within the bound
            desc = _descend(prob, _Objective.TOTAL, stiff.pt, target=target, bound=bound, max_iterations=its)
            iterations += desc.iterations
            best = desc if desc.pt.lam <= bound * (1.0 + 1e-9) else stiff
            return _result(prob, target, best.pt, InverseStatus.REACHED, iterations, best.kkt, best.free)
        starts.append(stiff.pt)
    found: list[_Descent] = []
    for start in starts:                                 # from the tensions scaled up until the bound holds
        scaled = _scaled_to(prob, start, bound)
        if scaled is None:
            continue
        desc = _descend(prob, _Objective.DISTANCE, scaled, target=None, aim=target, bound=bound, bound_active=True,
                        max_iterations=its)
        iterations += desc.iterations
        if desc.pt.lam > bound * (1.0 + 1e-9):
            desc = _Descent(scaled, ~_at_bound(prob, scaled.T), True, None, desc.iterations)
        found.append(desc)
    if not found:
        top = _evaluate(prob, np.clip(pt.T * float(np.min(prob.hi / np.maximum(pt.T, 1e-300))), prob.lo, prob.hi))
        out = top if top is not None else pt
        return _result(prob, target, out, InverseStatus.NO_STIFFNESS, iterations, None, ~_at_bound(prob, out.T))
    best = min(found, key=lambda d: float(np.linalg.norm(d.pt.tip - target)))
    status = InverseStatus.REACHED if np.linalg.norm(best.pt.tip - target) <= REACH_TOLERANCE else InverseStatus.CLOSEST
    return _result(prob, target, best.pt, status, iterations, best.kkt, best.free)


def _scaled_to(prob: InverseProblem, pt: _Point, bound: float) -> _Point | None:
    """The tensions of ``pt`` scaled up (s >= 1, within the range) until lambda = ``bound`` (the secant on log s,
    bracketed), or None where even the largest scale in range is too compliant."""
    s_max = float(np.min(prob.hi / np.maximum(pt.T, 1e-300)))
    top = _evaluate(prob, np.clip(pt.T * s_max, prob.lo, prob.hi))
    if top is None or top.lam > bound:
        return None
    lo_s, lo_pt, hi_s, hi_pt = 1.0, pt, s_max, top                  # lambda(lo) > bound >= lambda(hi)
    for _ in range(80):
        # interpolate log lambda in log s (the compliance falls about as 1/s)
        a, b = math.log(lo_s), math.log(hi_s)
        fa, fb = math.log(lo_pt.lam / bound), math.log(hi_pt.lam / bound)
        x = b if fb == 0.0 else (a - fa * (b - a) / (fb - fa))
        x = min(max(x, a + 0.01 * (b - a)), b - 0.01 * (b - a))
        if b - a < 1e-13:
            break
        s = math.exp(x)
        mid = _evaluate(prob, np.clip(pt.T * s, prob.lo, prob.hi))
        if mid is None:
            lo_s = s
            continue
        if mid.lam > bound:
            lo_s, lo_pt = s, mid
        else:
            hi_s, hi_pt = s, mid
            if bound - mid.lam <= 1e-10 * bound:
                break
    return hi_pt


@dataclass(frozen=True)
class InverseSequence:
    """The answers of a trajectory's rows, in order, and what the next rows start from: the last answer (``start``)
    and the workspace sample (``sample``)."""

    results: tuple[InverseResult, ...]
    start: InverseResult | None
    sample: WorkspaceSample | None


def solve_inverse_sequence(params: RobotParams, options: InverseOptions, targets: npt.ArrayLike,
                           gravity: npt.ArrayLike, *, start: InverseResult | None = None,
                           sample: WorkspaceSample | None = None, progress=None) -> InverseSequence:
    """The answers of a trajectory: targets (n, 3) [m] under gravity (n, 3) [m/s^2] in base_link (or (3,), every
    row's), row by row, each warm from the previous row's answer (``start`` for the first: a previous chunk's
    last); the first row, and a row after one without an answer, cold, seeded by a workspace sample (``sample``,
    made again where gravity or the range differ). ``progress(i)`` after each row, if given."""
    P = np.atleast_2d(np.asarray(targets, dtype=float))
    G = np.asarray(gravity, dtype=float)
    if G.shape == (3,):                                  # (one gravity for every row)
        G = np.broadcast_to(G, (len(P), 3))
    if P.ndim != 2 or P.shape[1] != 3 or G.shape != (len(P), 3):
        raise InputError(f"targets must be (n, 3) and gravity (3,) or (n, 3), one row per target; got targets "
                         f"{P.shape} and gravity {G.shape}")
    problems: dict[bytes, InverseProblem] = {}
    out: list[InverseResult] = []
    prev = start
    for i in range(len(P)):
        key = G[i].tobytes()
        prob = problems.get(key)
        if prob is None:
            prob = inverse_problem(params, None, options, gravity=G[i])
            if len(problems) < 64:
                problems[key] = prob
        if prev is None and (sample is None or not sample.fits(prob)):
            sample = workspace_sample(prob)
        res = solve_inverse(prob, P[i], start=prev, sample=sample)
        out.append(res)
        prev = None if res.status is InverseStatus.NO_STIFFNESS else res
        if progress is not None:
            progress(i)
    return InverseSequence(tuple(out), prev, sample)


# ---- the compliance over the target's family ------------------------------------------------------------------
def compliance_range(prob: InverseProblem, result: InverseResult, *, max_steps: int = 400) -> tuple[float, float] | None:
    """(least, largest) lambda [m/N] over the tensions in range that hold ``result``'s target, or None where the
    target is not reached.

    With one tension more than the tip's three coordinates (four cables) the tensions holding the target are a
    curve, traced from the answer both ways to where a tension meets its bound (predictor along the curve's
    tangent, the null vector of A, corrector by the Newton restoration, steps grown and shrunk with the
    corrector's success), and each end of lambda polished by the reduced-gradient descent from the traced point
    nearest it. With more freedom the least and largest lambda are found by that descent from the answer
    (local extremes of lambda on the family).
    """
    if not result.reachable:
        return None
    target = result.target
    pt = _evaluate(prob, result.cable_tensions)
    if pt is None:
        return None
    nc = prob.params.n_cables
    its = prob.options.max_iterations
    candidates = [pt]
    if nc - 3 == 1:
        candidates += _trace(prob, pt, target, +1.0, max_steps) + _trace(prob, pt, target, -1.0, max_steps)
    lams = np.array([c.lam for c in candidates])
    least = _descend(prob, _Objective.LEAST_COMPLIANCE, candidates[int(np.argmin(lams))], target=target,
                     max_iterations=its).pt
    most = _descend(prob, _Objective.MOST_COMPLIANCE, candidates[int(np.argmax(lams))], target=target,
                    max_iterations=its).pt
    return (min(least.lam, float(lams.min())), max(most.lam, float(lams.max())))


def _trace(prob: InverseProblem, pt: _Point, target: FloatArray, direction: float, max_steps: int) -> list[_Point]:
    """Points of the curve of tensions that hold ``target`` (four cables), from ``pt`` one way to a bound."""
    out = []
    h = 0.05 * prob.scale
    prev_t = None
    for _ in range(max_steps):
        _, _, vt = np.linalg.svd(pt.A)
        t = vt[-1]
        if prev_t is None:
            t = t * direction * (1.0 if t[int(np.argmax(np.abs(t)))] > 0 else -1.0)
        elif t @ prev_t < 0:
            t = -t
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(t > 0, (prob.hi - pt.T) / t, np.where(t < 0, (prob.lo - pt.T) / t, np.inf))
        step = min(h, float(room.min()))
        if step <= 1e-12 * prob.scale:
            break
        at_bound = step < h
        j = int(np.argmin(room))
        T = np.clip(pt.T + step * t, prob.lo, prob.hi)
        free = np.ones(pt.T.size, dtype=bool)
        if at_bound:
            T[j] = prob.hi[j] if t[j] > 0 else prob.lo[j]
            free[j] = False
        basic = _basis(pt.A, free)
        nxt = None if basic is None else _restore(prob, T, basic, target, None)
        if nxt is None:
            h *= 0.5
            if h < 1e-9 * prob.scale:
                break
            continue
        out.append(nxt)
        prev_t, pt = t, nxt
        if at_bound:
            break
        h = min(2.0 * h, 0.5 * prob.scale + float(np.abs(pt.T).max()))
    return out


def with_options(prob: InverseProblem, **changes: object) -> InverseProblem:
    """The same problem with other options (the range and the gravity flag formed again)."""
    return inverse_problem(prob.params, None, replace(prob.options, **changes), gravity=prob.gravity)
