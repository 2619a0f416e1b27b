"""Tip compliance and stiffness at an equilibrium, and how pretension changes them.

Notation (docs/CONVENTIONS.md, "Tip loads"; everything in base_link):

===========  ===============================================  ===========
symbol       name                                             unit
===========  ===============================================  ===========
F            external force on the tip point                  N
J_p          d p_tip / d theta, column k = w_k x (p_tip - c_k)  m/rad
H            d tau / d theta at the equilibrium               N m/rad
S            d theta / d F = H^-1 J_p^T                       rad/N
C            d p_tip / d F = J_p H^-1 J_p^T (tip compliance)  m/N
lambda_i     eigenvalues of C (principal compliances)         m/N
===========  ===============================================  ===========

The force enters the potential as -F . p_tip, so d tau/d F = -J_p^T, and the
implicit-function theorem at tau(theta, F) = 0 gives S and C above: no
finite differences. H is the model's own Jacobian at the loaded equilibrium
(cable curvature, gravity and the tip load itself included). For conservative
loads H is the Hessian of the potential and C is symmetric; with cable
friction or a tip moment H is not symmetric, and neither is C: it is then
whatever the force balance gives.

A rolling-joint chain only bends: along the backbone the tip barely moves
(exactly not at all when the robot is straight), so C has a nearly zero
eigenvalue. :func:`principal_compliance` splits C by eigen-decomposition of
its symmetric part; directions whose compliance is, in magnitude, below ``rtol``
times the largest are rigid within the model, with an infinite stiffness,
instead of a huge number from inverting rounding noise. At an unstable
equilibrium C has a negative eigenvalue: that direction gives way (a negative
stiffness), the opposite of rigid, and is reported as it is.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..model.equations import JointEquations, JointTerms, no_gravity_angles, tip_jacobian
from ..model.kinematics import ChainFrames, chain_frames
from ..model.loads import Load, base_gravity, true_tensions
from ..model.params import RobotParams
from ..solvers import DEFAULT_OPTIONS, SolverOptions, solve_batch

__all__ = ["force_sensitivity", "tip_compliance", "PrincipalCompliance",
           "principal_compliance", "opposing_pairs", "LevelStatus", "PretensionSweep", "pretension_sweep"]

FloatArray = npt.NDArray[np.float64]


def force_sensitivity(params: RobotParams, load: Load, theta: FloatArray, *,
                      terms: JointTerms | None = None) -> FloatArray:
    """S = d theta / d F = H^-1 J_p^T [rad/N], (..., n_joints, 3), at an equilibrium ``theta``.

    ``load`` may be a batch (leading dimensions of ``theta``); ``terms``: the joint equations' terms at ``theta``
    with H in their blocks (a solve's), if already computed.
    """
    theta = np.asarray(theta, dtype=float)
    if terms is None:
        eq = JointEquations.from_load(params, load)
        terms = eq.residual(theta)
        eq.jacobian(terms, theta)
    Jp = tip_jacobian(params, theta, terms.frames())[..., :3, :]            # J_p = d p_tip / d theta
    return np.linalg.solve(terms.jacobian(), np.swapaxes(Jp, -1, -2))


def tip_compliance(params: RobotParams, load: Load, theta: FloatArray, *,
                   terms: JointTerms | None = None) -> FloatArray:
    """C = d p_tip / d F = J_p H^-1 J_p^T [m/N], (..., 3, 3), in base_link; ``terms`` as for
    :func:`force_sensitivity`.

    Examples
    --------
    >>> from snake_statics_core import RobotParams, make_load, solve
    >>> p = RobotParams(n_links=6, link_length=0.012, contact_radius=0.006, cable_radius=0.0035,
    ...                 orientation_angle=0.0)
    >>> load = make_load(p, [0.0, 2.4, 0.0, 5.1], gravity=False)
    >>> C = tip_compliance(p, load, solve(p, load).theta)
    >>> bool(np.allclose(C, C.T, rtol=0, atol=1e-12)), bool(np.linalg.eigvalsh(C).min() > -1e-12)
    (True, True)
    """
    theta = np.asarray(theta, dtype=float)
    if terms is None:
        eq = JointEquations.from_load(params, load)
        terms = eq.residual(theta)
        eq.jacobian(terms, theta)
    S = force_sensitivity(params, load, theta, terms=terms)
    return tip_jacobian(params, theta, terms.frames())[..., :3, :] @ S


@dataclass(frozen=True)
class PrincipalCompliance:
    """Principal directions of a tip compliance, softest first.

    Attributes
    ----------
    compliance : (3,) [m/N] eigenvalues of the symmetric part of C, descending.
    directions : (3, 3) unit eigenvectors as columns, in base_link, each with its largest component positive.
    stiffness : (3,) [N/m] 1 / compliance; ``inf`` where the direction is rigid.
    rigid : (3,) bool, |compliance| <= rtol x the largest |compliance| (the chain cannot yield there); a negative
        compliance beyond that is not rigid: at an unstable equilibrium the direction gives way (negative stiffness).
    asymmetry : float, |C - C^T| / |C| (0 for conservative loads, to rounding).
    """

    compliance: FloatArray
    directions: FloatArray
    stiffness: FloatArray
    rigid: npt.NDArray[np.bool_]
    asymmetry: float


def principal_compliance(C: npt.ArrayLike, *, rtol: float = 1e-6) -> PrincipalCompliance:
    """Eigen-decomposition of one tip compliance (3, 3) [m/N]; see the module notes on rigid directions."""
    C = np.asarray(C, dtype=float)
    if C.shape != (3, 3) or not np.all(np.isfinite(C)):
        raise InputError(f"a tip compliance must be a finite 3 x 3 matrix, got shape {C.shape}")
    sym = 0.5 * (C + C.T)
    values, vectors = np.linalg.eigh(sym)
    order = np.argsort(values)[::-1]
    values, vectors = values[order], vectors[:, order]
    # an eigenvector's sign is arbitrary (eigh's choice flips with the last bit of C): each is given
    # with its largest component positive, so the same compliance always reads the same
    largest = vectors[np.argmax(np.abs(vectors), axis=0), np.arange(3)]
    vectors = vectors * np.where(largest < 0.0, -1.0, 1.0)
    top = float(np.max(np.abs(values)))
    rigid = np.abs(values) <= rtol * top       # (a negative compliance beyond it is an unstable equilibrium's: it gives way)
    with np.errstate(divide="ignore"):
        stiffness = np.where(rigid, math.inf, 1.0 / np.where(rigid, 1.0, values))
    norm = float(np.linalg.norm(C))
    asym = float(np.linalg.norm(C - C.T)) / norm if norm > 0.0 else 0.0
    return PrincipalCompliance(values, vectors, stiffness, rigid, asym)


def opposing_pairs(params: RobotParams) -> list[tuple[int, int]]:
    """Pairs (i, j) of cable indices (0-based) ending on the same segment whose angles differ by pi: the
    antagonistic pairs."""
    psi, ends = np.asarray(params.cable_angles), params.cable_segment
    used: set[int] = set()
    pairs = []
    for i in range(len(psi)):
        if i in used:
            continue
        for j in range(i + 1, len(psi)):
            if j not in used and ends[i] == ends[j] and abs(math.remainder(psi[j] - psi[i] - math.pi,
                                                                           2.0 * math.pi)) < 1e-9:
                pairs.append((i, j))
                used.update((i, j))
                break
    return pairs


def _segment_ends(params: RobotParams, frames: ChainFrames) -> FloatArray:
    """(2 S,) [m] the lateral position (x, y in base_link) of every segment's end, base to tip: its last link's
    centre, the tip point for the distal segment (one segment: the tip's x, y)."""
    ends = np.cumsum(params.segment_links)[:-1] - 1                     # the last links (0-based) but the distal
    return np.concatenate([frames.positions[ends, :2].reshape(-1), frames.tip[:2]])


def _segment_ends_jacobian(params: RobotParams, theta: FloatArray, frames: ChainFrames) -> FloatArray:
    """d :func:`_segment_ends` / d theta (2 S, n_joints): joint k moves link i > k by w_k x (p_i - c_k)."""
    rows = []
    for i in np.cumsum(params.segment_links)[:-1] - 1:
        J = np.zeros((2, params.n_joints))
        arm = frames.positions[i] - frames.contacts[:i]                  # joints 1..i move link i + 1
        J[:, :i] = np.cross(frames.axes[:i], arm)[:, :2].T
        rows.append(J)
    rows.append(tip_jacobian(params, theta, frames)[:2])
    return np.concatenate(rows)


class LevelStatus(enum.Enum):
    """Outcome of one pretension level."""

    HELD = "held"                          #: the bending is held; compliance computed
    NEEDS_PUSH = "needs_push"              #: holding the bending needs a negative tension
    NO_EQUILIBRIUM = "no_equilibrium"      #: the tensions of the level have no equilibrium
    NOT_HELD = "not_held"                  #: the iteration did not reach the bending


@dataclass(frozen=True)
class PretensionSweep:
    """Compliance of one bending at raised pretension; rows = levels.

    Attributes
    ----------
    levels : (k,) [N] pretension added to both cables of every opposing pair.
    tensions : (k, n_cables) [N] the tensions of each level (NaN where infeasible).
    feasible : (k,) bool, the bending is held with every tension >= 0.
    status : tuple of :class:`LevelStatus`, one per level.
    theta : (k, n_joints) [rad]; tip : (k, 3) [m]; compliance : (k, 3, 3) [m/N];
    principal : tuple of :class:`PrincipalCompliance` or None per level.
    pairs : the opposing pairs (0-based cable indices).
    """

    levels: FloatArray
    tensions: FloatArray
    feasible: npt.NDArray[np.bool_]
    theta: FloatArray
    tip: FloatArray
    compliance: FloatArray
    principal: tuple[PrincipalCompliance | None, ...]
    pairs: tuple[tuple[int, int], ...]
    status: tuple[LevelStatus, ...] = ()


def pretension_sweep(params: RobotParams, tensions: npt.ArrayLike, orientation: npt.ArrayLike, levels: npt.ArrayLike,
                     *, gravity: bool = True, max_iterations: int = 20, xtol: float = 1e-9,
                     options: SolverOptions = DEFAULT_OPTIONS) -> PretensionSweep:
    """Raise the common-mode tension of every opposing pair at a fixed bending.

    Level p adds p [N] to both cables of each pair. The differential of each
    pair is then set so that the bending stays that of ``tensions``: the tip's
    lateral position (x, y in base_link) of the loaded equilibrium is held, by
    Gauss-Newton on the differentials (least squares where the pairs act in
    one plane), starting from the differentials that hold the cable-only
    bending (each joint's tan(theta_k/2) = sum T d / sum T h, Eqs. (1)-(4)).
    Without gravity the two coincide. The tip compliance is then that of the
    held shape at each level. A level that needs a negative tension, or has
    no equilibrium, is marked infeasible (NaN), not skipped.

    Parameters
    ----------
    tensions : (n_cables,) [N] load-cell readings; orientation : (4,) reported q_wb; levels : (k,) [N].
        The robot's calibration applies (docs/CONVENTIONS.md, "Calibrated
        parameters"): the sweep raises the tensions the cables carry, and
        reports every level's tensions as readings again.
    max_iterations : int, default 20, Gauss-Newton steps per level.
    xtol : float, default 1e-9, [m] the lateral tip position is held to this.
    options : the solver's options of every equilibrium.
    """
    T0 = np.asarray(tensions, dtype=float)
    if T0.shape != (params.n_cables,) or not np.all(np.isfinite(T0)) or np.any(T0 < 0.0):
        raise InputError(f"tensions must be {params.n_cables} finite values >= 0 N, got {T0.tolist()}")
    T0 = true_tensions(params, T0)
    lv = np.asarray(levels, dtype=float).reshape(-1)
    if not np.all(np.isfinite(lv)):
        raise InputError("pretension levels must be finite")
    pairs = opposing_pairs(params)
    if not pairs:
        raise InputError("the robot has no opposing cable pairs (cable angles differing by pi)")
    d, h = params.hole_offsets, params.hole_heights                      # (nj, nc)
    target = np.tan(0.5 * no_gravity_angles(params, T0))                 # (nj,)
    coupling = d - target[:, None] * h                                   # sum_j T_j coupling_kj = 0 keeps joint k
    raise_dir = np.zeros(params.n_cables)
    diff = np.zeros((params.n_cables, len(pairs)))
    for p, (i, j) in enumerate(pairs):
        raise_dir[[i, j]] = 1.0
        diff[i, p], diff[j, p] = 0.5, -0.5
    A = coupling @ diff                                                  # (nj, n_pairs)
    q = np.asarray(orientation, dtype=float)
    g = base_gravity(params, q) if gravity else np.zeros(3)
    reference = solve_batch(params, T0[None, :], g[None, :], options)
    if not reference.converged[0]:
        raise InputError(f"no equilibrium for the tensions {T0.tolist()} N: {reference.messages[0]}")
    held = _segment_ends(params, chain_frames(params, reference.theta[0]))
    nj, k = params.n_joints, lv.size
    T_levels = np.full((k, params.n_cables), np.nan)
    feasible = np.zeros(k, dtype=bool)
    theta = np.full((k, nj), np.nan)
    tip = np.full((k, 3), np.nan)
    C = np.full((k, 3, 3), np.nan)
    status = [LevelStatus.NOT_HELD] * k
    for m, level in enumerate(lv):
        base = T0 + level * raise_dir
        delta, *_ = np.linalg.lstsq(A, -(coupling @ base), rcond=None)   # the cable-only bending
        th0 = reference.theta[0]
        for _ in range(max_iterations):
            Tm = base + diff @ delta
            if np.any(Tm < -1e-12):
                status[m] = LevelStatus.NEEDS_PUSH
                break
            Tm = np.maximum(Tm, 0.0)
            res = solve_batch(params, Tm[None, :], g[None, :], options, theta0=th0[None, :])
            if not res.converged[0]:
                res = solve_batch(params, Tm[None, :], g[None, :], options)
                if not res.converged[0]:
                    status[m] = LevelStatus.NO_EQUILIBRIUM
                    break
            th0 = res.theta[0]
            load = Load(Tm, g, params.mu)
            frames = chain_frames(params, th0)
            miss = _segment_ends(params, frames) - held
            if np.max(np.abs(miss)) <= xtol:
                T_levels[m], theta[m], tip[m], feasible[m] = Tm, th0, frames.tip, True
                C[m] = tip_compliance(params, load, th0, terms=res.sample(0).terms)
                status[m] = LevelStatus.HELD
                break
            eq = JointEquations.from_load(params, load)
            terms = eq.residual(th0)
            H = eq.jacobian(terms, th0)
            d_theta = -np.linalg.solve(H, eq.tension_jacobian(terms) @ diff)   # (nj, n_pairs)
            J = _segment_ends_jacobian(params, th0, frames) @ d_theta   # (2 segments, n_pairs)
            step, *_ = np.linalg.lstsq(J, -miss, rcond=None)
            delta = delta + step
    principal = tuple(principal_compliance(C[m]) if feasible[m] else None for m in range(k))
    readings = (T_levels - np.asarray(params.tension_bias)) / np.asarray(params.tension_gain)
    return PretensionSweep(lv, readings, feasible, theta, tip, C, principal, tuple(pairs), tuple(status))
