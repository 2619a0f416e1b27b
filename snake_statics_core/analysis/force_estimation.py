"""The tip force that bent the robot, from a measured tip position and/or joint angles.

Notation (docs/CONVENTIONS.md, "Tip loads"; base_link):

==============  ================================================  ======
symbol          name                                              unit
==============  ================================================  ======
F               external tip force to estimate                    N
y               measurements: tip (3) and/or angles               m, rad
sigma           noise of a tip coordinate / of an angle           m, rad
r(F)            (model(F) - y) / sigma, measured entries only     -
A               d r / d F: [C / sigma_tip; S / sigma_theta]       1/N
chi2            |r|^2 at the estimate, dof = measured - 3         -
Sigma_F         (A^T A)^-1, the covariance of F                   N^2
==============  ================================================  ======

Each sample is a weighted least-squares problem in three unknowns, solved by
Gauss-Newton with the analytic Jacobian of :mod:`.compliance` (d theta / d F
= H^-1 J_p^T, d p_tip / d F = J_p H^-1 J_p^T) at the loaded equilibrium of
every iterate; all samples iterate together through the batched solver. A
direction of F that the measurements hardly see (along the backbone, where a
rolling-joint chain is nearly rigid) has a tiny singular value of A: the
Gauss-Newton step leaves it alone below ``rcond`` (the estimate keeps its
previous value there), and the covariance carries its huge variance, so it
never looks precise. The covariance is the linearised one: with the noise
given correctly, (F - F_true)^T Sigma_F^-1 (F - F_true) follows chi^2 with 3
degrees of freedom (the tests check it over many seeds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..model.equations import JointEquations, JointTerms, tip_jacobian
from ..model.limits import MAX_POSITION, NOISE_ANGLE, NOISE_LENGTH, check_range
from ..model.loads import Load
from ..model.params import RobotParams
from ..solvers import DEFAULT_OPTIONS, SolverOptions, solve_batch
from .compliance import force_sensitivity
from .least_squares import least_squares_covariance

__all__ = ["ForceEstimates", "estimate_tip_forces", "measured_counts"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ForceEstimates:
    """Estimated tip forces; rows = samples.

    Attributes
    ----------
    force : (n, 3) [N] in base_link (NaN where not converged).
    covariance : (n, 3, 3) [N^2].
    chi2 : (n,) weighted squared residual at the estimate; dof : (n,) measured values - 3.
    converged : (n,) bool; iterations : (n,) int.
    theta : (n, n_joints) [rad] and tip : (n, 3) [m], the equilibrium under the estimated force.
    """

    force: FloatArray
    covariance: FloatArray
    chi2: FloatArray
    dof: npt.NDArray[np.int64]
    converged: npt.NDArray[np.bool_]
    iterations: npt.NDArray[np.int64]
    theta: FloatArray
    tip: FloatArray


def measured_counts(tips: FloatArray, thetas: FloatArray) -> npt.NDArray[np.int64]:
    """Measured values per sample: 3 for a measured tip plus every measured angle."""
    return (3 * np.all(np.isfinite(tips), axis=1) + np.count_nonzero(np.isfinite(thetas), axis=1)).astype(np.int64)


def _check_sigma(name: str, value: float | None, needed: bool, bounds: tuple[float, float], unit: str) -> float:
    if not needed:
        return math.nan
    if value is None:
        raise InputError(f"{name}: the data measure this channel; give its noise (from {bounds[0]:g} to "
                         f"{bounds[1]:g} {unit})")
    return check_range(name, value, bounds, unit)


def estimate_tip_forces(params: RobotParams, tensions: npt.ArrayLike, gravity: npt.ArrayLike, tips: npt.ArrayLike,
                        thetas: npt.ArrayLike, *, sigma_tip: float | None = None, sigma_theta: float | None = None,
                        friction: float | None = None, max_iterations: int = 30, tol: float = 1e-8, max_turn: float = 0.2,
                        rcond: float = 1e-9, options: SolverOptions = DEFAULT_OPTIONS) -> ForceEstimates:
    """The tip force of every sample that best explains its measurements.

    Parameters
    ----------
    tensions : (n, n_cables) [N] the cables carry; gravity : (n, 3) [m/s^2] in base_link (both
        calibrated, :func:`~snake_statics_core.model.loads.batch_inputs`); friction : mu [1/rad], None = the robot's.
    tips : (n, 3) [m] measured tips, NaN = not measured (a row measures all three or none).
    thetas : (n, n_joints) [rad] measured angles, NaN = not measured.
    sigma_tip, sigma_theta : noise [m] per tip coordinate, [rad] per angle; required
        for a channel that some row measures.
    max_iterations : int, default 30, Gauss-Newton iterations.
    tol : float, default 1e-8
        Converged when the step would change the weighted residual by less than
        tol x (1 + |r|).
    max_turn : float, default 0.2
        [rad] a step of F is shortened so that no joint is predicted to turn
        more than this: the warm-started solves stay where Newton converges in
        a few steps, and a step into a snap-through is not taken blind.
    rcond : float, default 1e-9
        Directions of F whose singular value of A is below rcond x the largest
        are numerically unseen.

    Notes
    -----
    A direction of F whose standard deviation (1 / its singular value of A)
    exceeds the loads the robot carries (sum of the tensions plus its weight)
    is not stepped along: fitting the noise there would take forces beyond
    anything the cables hold and often leaves the robot without an
    equilibrium (a tip measured alone, along the nearly rigid backbone). The
    estimate keeps its start (zero) in that direction; the covariance keeps
    its variance, so the direction never looks known.

    Raises
    ------
    InputError
        A row with fewer than 3 measured values (three force components need three),
        a missing or non-positive noise, or mismatched shapes.
    """
    T = np.atleast_2d(np.asarray(tensions, dtype=float))
    g = np.atleast_2d(np.asarray(gravity, dtype=float))
    y_tip = np.atleast_2d(np.asarray(tips, dtype=float))
    y_th = np.atleast_2d(np.asarray(thetas, dtype=float))
    n, nj = T.shape[0], params.n_joints
    if g.shape != (n, 3) or y_tip.shape != (n, 3) or y_th.shape != (n, nj):
        raise InputError(f"shapes must be tensions (n, {params.n_cables}), gravity (n, 3), tips (n, 3) and "
                         f"thetas (n, {nj}); got {T.shape}, {g.shape}, {y_tip.shape}, {y_th.shape}")
    m_tip = np.all(np.isfinite(y_tip), axis=1)
    if np.any(np.isfinite(y_tip).any(axis=1) & ~m_tip):
        raise InputError("a measured tip needs all three coordinates")
    m_th = np.isfinite(y_th)
    counts = measured_counts(y_tip, y_th)
    few = np.flatnonzero(counts < 3)
    if few.size:
        raise InputError(f"sample {int(few[0])} measures {int(counts[few[0]])} value(s): three force components "
                         f"need at least 3 (the tip, or three angles)")
    s_tip = _check_sigma("tip noise (sigma_tip)", sigma_tip, bool(m_tip.any()), NOISE_LENGTH, "m")
    s_th = _check_sigma("angle noise (sigma_theta)", sigma_theta, bool(m_th.any()), NOISE_ANGLE, "rad")
    if np.any(np.abs(y_tip[m_tip]) > MAX_POSITION):
        raise InputError(f"a measured tip coordinate must be within +-{MAX_POSITION:g} m, got "
                         f"{float(np.max(np.abs(y_tip[m_tip]))):g}")
    # weights per residual row: 3 tip coordinates, then the angles; 0 = not measured
    w = np.concatenate([np.where(m_tip[:, None], 1.0 / s_tip if m_tip.any() else 0.0, 0.0) * np.ones((n, 3)),
                        np.where(m_th, 1.0 / s_th if m_th.any() else 0.0, 0.0)], axis=1)
    y = np.concatenate([np.where(m_tip[:, None], y_tip, 0.0), np.where(m_th, y_th, 0.0)], axis=1)

    # the loads the robot carries [N]: a direction of F whose standard deviation exceeds them is not fitted
    scale = T.sum(axis=1) + np.linalg.norm(g, axis=1) * (float(params.masses.sum()) + params.tip_mass)
    force = np.zeros((n, 3))
    theta = np.full((n, nj), np.nan)
    converged = np.zeros(n, dtype=bool)
    iterations = np.zeros(n, dtype=np.int64)
    first = solve_batch(params, T, g, options, friction=friction, tip_force=force)
    # the fit's trial solves: warm, a few Newton steps, on the fit's branch of equilibria
    trial_options = options.replace(max_iterations=15, max_backtracks=10, stable_search=False) \
        if options.solver == "newton" else options
    alive = first.converged.copy()                 # rows whose model has an equilibrium at the current F
    theta[alive] = first.theta[alive]

    def evaluate(rows: npt.NDArray[np.intp], F: FloatArray, th: FloatArray, terms: JointTerms | None):
        """Residuals, their Jacobian A (rows, m, 3) and the tips at equilibria ``th`` under F (``terms``: the
        solve's there, with H, or None)."""
        load = Load(T[rows], g[rows], params.mu if friction is None else friction, F)
        if terms is None:
            eq = JointEquations.from_load(params, load)
            terms = eq.residual(th)
            eq.jacobian(terms, th)
        frames = terms.frames()
        S = force_sensitivity(params, load, th, terms=terms)            # (rows, nj, 3)
        C = tip_jacobian(params, th, frames)[:, :3, :] @ S              # (rows, 3, 3)
        pred = np.concatenate([frames.tip, th], axis=1)
        r = (pred - y[rows]) * w[rows]
        A = np.concatenate([C, S], axis=1) * w[rows][:, :, None]
        return r, A, frames.tip, S

    active = np.flatnonzero(alive)
    r = np.zeros((n, 3 + nj))
    A = np.zeros((n, 3 + nj, 3))
    S = np.zeros((n, nj, 3))                    # d theta / d F [rad/N], to keep steps where Newton is at home
    tip = np.full((n, 3), np.nan)
    if active.size:
        r[active], A[active], tip[active], S[active] = evaluate(active, force[active], theta[active],
                                                                 first.terms(active))
    lam = np.zeros(n)                           # Levenberg-Marquardt damping [1/N^2], per sample
    for _ in range(max_iterations):
        if active.size == 0:
            break
        iterations[active] += 1
        U, s, Vt = np.linalg.svd(A[active], full_matrices=False)       # (a, m, 3), (a, 3), (a, 3, 3)
        keep = (s > rcond * s[:, :1]) & (s * scale[active, None] > 1.0)
        ur = np.where(keep, np.einsum("amk,am->ak", U, r[active]), 0.0)  # the part of r that F can explain
        chi_old = np.sum(r[active] ** 2, axis=1)
        done = np.linalg.norm(ur, axis=1) <= tol * (1.0 + np.sqrt(chi_old))
        converged[active[done]] = True
        active, U, s, Vt, ur, chi_old = (a[~done] for a in (active, U, s, Vt, ur, chi_old))
        lam[active] = np.where(lam[active] > 0.0, lam[active], 1e-4 * s[:, 0] ** 2)
        pending = np.arange(active.size)
        for _ in range(16):                     # raise the damping until chi^2 drops
            if pending.size == 0:
                break
            rows = active[pending]
            sp = s[pending]
            coef = np.where(keep[pending], sp * ur[pending] / (sp * sp + lam[rows, None]), 0.0)
            step = -np.einsum("aki,ak->ai", Vt[pending], coef)
            turn = np.max(np.abs(np.einsum("aji,ai->aj", S[rows], step)), axis=1)     # predicted |d theta|
            step *= np.minimum(1.0, max_turn / np.maximum(turn, 1e-300))[:, None]
            trial = force[rows] + step
            res = solve_batch(params, T[rows], g[rows], trial_options, theta0=theta[rows], friction=friction,
                              tip_force=trial)
            better = np.zeros(pending.size, dtype=bool)
            good = np.flatnonzero(res.converged)                        # no equilibrium there: more damping
            if good.size:
                rr, AA, tt, SS = evaluate(rows[good], trial[good], res.theta[good], res.terms(good))
                win = np.sum(rr ** 2, axis=1) <= chi_old[pending[good]] * (1.0 + 1e-12)
                sel = good[win]
                idx = rows[sel]
                force[idx], theta[idx] = trial[sel], res.theta[sel]
                r[idx], A[idx], tip[idx], S[idx] = rr[win], AA[win], tt[win], SS[win]
                better[sel] = True
            lam[rows[better]] /= 3.0
            lam[rows[~better]] *= 4.0
            pending = pending[~better]
        active = np.setdiff1d(active, active[pending])   # no better point at any damping: not converged
    cov = least_squares_covariance(A, rcond=1e-12)   # (A^T A)^-1; an unseen direction: huge, not infinite
    chi2 = np.sum(r ** 2, axis=1)
    finite = (np.all(np.isfinite(force), axis=1) & np.all(np.isfinite(cov), axis=(1, 2)) & np.isfinite(chi2))
    converged &= finite                          # a non-finite result is never an estimate
    bad = ~converged
    force[bad], cov[bad], chi2[bad], tip[bad], theta[bad] = np.nan, np.nan, np.nan, np.nan, np.nan
    return ForceEstimates(force, cov, chi2, counts - 3, converged, iterations, theta, tip)
