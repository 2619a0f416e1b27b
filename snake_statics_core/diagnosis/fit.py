"""Fitting an effect to measured data by weighted least squares, and its predictions of held-out samples.

Notation:

=================  ==================================================  =========
symbol             name                                                unit
=================  ==================================================  =========
r                  residuals, measured - predicted, tips and angles    m, rad
sigma_tip, _theta  noise of a tip coordinate / of an angle             m, rad
RSS_c              sum of squared residuals of channel c (tip, theta)  m^2, rad^2
n_c                measured values in channel c                        -
k                  parameters of an effect                             -
BIC                sum_c n_c ln(RSS_c / n_c) + k ln(n)                 -
=================  ==================================================  =========

Weights are 1/sigma^2 per channel, sigma given or estimated from the
residuals (iteratively reweighted); parameter uncertainties come from the
Jacobian (weak directions show up as large standard deviations). Where the
data see force ratios only (:meth:`~.effects.Effect.force_scale`: the
tensions' scale free and every other force free or zero), the common factor
is fixed by the load cells' mean gain, held at the file's: x is scaled onto
that constraint after every round, the covariance is that of the
constrained fit, and k counts one parameter less. Gaussian
likelihood with a variance per channel: profiling the variances gives
-2 ln L = sum_c n_c ln(RSS_c / n_c) + const, hence the BIC above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy.linalg import null_space
from scipy.optimize import least_squares

from ..analysis.least_squares import least_squares_covariance
from ..errors import InputError, ParameterError
from ..model.measured import MeasuredSet
from ..model.params import RobotParams
from ..solvers import DEFAULT_OPTIONS, SolverOptions
from .effects import Effect, predict

__all__ = ["Fit", "fit_effect", "residual_blocks", "bic", "folds", "held_out", "rmse"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Fit:
    """One model (an effect with fitted parameters, or the nominal model) on a data set."""

    effect: Effect
    x: FloatArray
    std: FloatArray
    covariance: FloatArray
    rss_tip: float
    rss_theta: float
    n_tip: int
    n_theta: int
    bic: float
    converged: bool
    message: str
    theta: FloatArray = field(repr=False)
    tips: FloatArray = field(repr=False)
    at_bound: tuple[str, ...] = ()      #: parameters the fit pushed onto a bound of their range
    model: RobotParams | None = field(default=None, repr=False)   #: the robot with x applied (None: invalid)
    #: parameters known only up to the common factor of every force (the data see force ratios only), given
    #: with the load cells' mean gain at the file's (empty: none)
    force_scaled: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        """The effect's name: ``none``, one effect, or several joined by '+'."""
        return self.effect.name

    @property
    def n_parameters(self) -> int:
        """The parameters the data fit: x's, less the one common factor where only force ratios are seen."""
        return self.x.size - (1 if self.force_scaled else 0)


def residual_blocks(data: MeasuredSet, theta: FloatArray, tips: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The residual of every measured tip coordinate and every measured angle."""
    m_tip = np.isfinite(data.tips)
    m_th = np.isfinite(data.thetas)
    return (tips - data.tips)[m_tip], (theta - data.thetas)[m_th]


def bic(rss: tuple[float, float], n: tuple[int, int], k: int) -> float:
    """The BIC of a fit (see the module notes)."""
    total = sum(n)
    ll = sum(nc * math.log(max(r, 1e-300) / nc) for r, nc in zip(rss, n) if nc)
    return ll + k * math.log(max(total, 1))


def fit_effect(eff: Effect, params: RobotParams, data: MeasuredSet, *, sigma_tip: float | None = None,
               sigma_theta: float | None = None, theta0: FloatArray | None = None,
               options: SolverOptions = DEFAULT_OPTIONS, reweight: int = 3, gravity: bool = True) -> Fit:
    """Fit effect ``eff`` (the nominal model: nothing to fit) to ``data`` by weighted least squares.

    Parameters
    ----------
    sigma_tip, sigma_theta : noise [m], [rad]; None = estimated from the
        residuals (iteratively reweighted, ``reweight`` rounds).
    theta0 : (n, n_joints) warm start for every solve (e.g. the nominal solutions).
    options : the solver's options of every solve.
    """
    n_tip, n_theta = data.n_values
    if eff.size == 0:
        res, tips = predict(eff, [], params, data.tensions, data.orientations, theta0=theta0, options=options,
                            gravity=gravity, stamps=data.stamps)
        r_tip, r_th = residual_blocks(data, res.theta, tips)
        rss = (float(r_tip @ r_tip), float(r_th @ r_th))
        ok = bool(res.converged.all())
        return Fit(eff, np.zeros(0), np.zeros(0), np.zeros((0, 0)), rss[0], rss[1], n_tip, n_theta,
                   bic(rss, (n_tip, n_theta), 0) if ok else math.inf, ok,
                   "nominal model" if ok else "the nominal model has no equilibrium for some samples",
                   res.theta, tips, (), params)
    if n_tip + n_theta <= eff.size:
        raise InputError(f"{n_tip + n_theta} measured values cannot fit the {eff.size} parameters of {eff.name}")
    s_tip = sigma_tip if sigma_tip else 1e-3
    s_th = sigma_theta if sigma_theta else math.radians(0.5)
    warm = [theta0]
    penalty = 1e3
    gauge = eff.force_scale(params, gravity)
    k = eff.size - (1 if gauge else 0)

    def model(x: FloatArray) -> tuple[FloatArray, FloatArray, bool]:
        try:
            res, tips = predict(eff, x, params, data.tensions, data.orientations, theta0=warm[0], options=options,
                                gravity=gravity, stamps=data.stamps)
        except ParameterError:                  # outside the physical range (r >= R, crossing holes): a misfit
            nan = np.full_like(data.thetas, np.nan)
            return nan, np.full_like(data.tips, np.nan), False
        return res.theta, tips, bool(res.converged.all())

    def weighted(x: FloatArray) -> FloatArray:
        theta, tips, ok = model(x)
        r_tip, r_th = residual_blocks(data, theta, tips)
        r = np.concatenate([r_tip / s_tip, r_th / s_th])
        return np.where(np.isfinite(r), r, penalty) if ok else np.full(r.size, penalty)

    def jacobian(x: FloatArray) -> FloatArray:
        cols = []
        for i in range(eff.size):
            h = 1e-4 * eff.scale[i]
            up, dn = x.copy(), x.copy()
            up[i] = min(x[i] + h, eff.upper[i])
            dn[i] = max(x[i] - h, eff.lower[i])
            cols.append((weighted(up) - weighted(dn)) / (up[i] - dn[i]))
        return np.column_stack(cols)

    # start strictly inside the bounds: on a bound the trust region's scaling freezes the step
    x = np.clip(eff.nominal, eff.lower + 0.1 * eff.scale, eff.upper - 0.1 * eff.scale)
    message = ""
    converged = False
    active = np.zeros(eff.size, dtype=int)
    for _ in range(max(1, reweight)):
        sol = least_squares(weighted, x, jac=jacobian, bounds=(eff.lower, eff.upper), x_scale=eff.scale,
                            method="trf", xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=60)
        x, message, converged, active = sol.x, sol.message, sol.status > 0, sol.active_mask
        if gauge:
            x = _on_gauge(x, eff, gauge)
        theta, tips, ok = model(x)
        warm[0] = theta if ok else theta0
        r_tip, r_th = residual_blocks(data, theta, tips)
        if sigma_tip is None and n_tip:
            s_tip = max(math.sqrt(float(r_tip @ r_tip) / n_tip), 1e-7)
        if sigma_theta is None and n_theta:
            s_th = max(math.sqrt(float(r_th @ r_th) / n_theta), 1e-7)
        if sigma_tip is not None and sigma_theta is not None:
            break
    theta, tips, ok = model(x)
    r_tip, r_th = residual_blocks(data, theta, tips)
    rss = (float(r_tip @ r_tip), float(r_th @ r_th))
    J = jacobian(x)
    dof = max(n_tip + n_theta - k, 1)
    chi2 = float(np.sum(weighted(x) ** 2)) / dof
    if gauge:                                   # the covariance on the constraint: directions keeping the mean gain
        basis = null_space(gauge[1][None, :].astype(float))
        cov = basis @ least_squares_covariance(J @ basis, rcond=1e-9, tiny=1e-100) @ basis.T * chi2
        active = np.zeros(eff.size, dtype=int)   # (trf's, before x was scaled onto the constraint)
    else:
        cov = least_squares_covariance(J, rcond=1e-9, tiny=1e-100) * chi2   # an unseen direction: huge variance
    std = np.sqrt(np.abs(np.diag(cov)))
    # a bound the optimum presses on: within a step of it, or trf's active set
    near = (x - eff.lower <= 1e-3 * eff.scale) | (eff.upper - x <= 1e-3 * eff.scale)
    at_bound = tuple(label for label, a, b in zip(eff.labels, active, near) if a != 0 or b)
    try:
        fitted = eff.apply(x, params) if ok else None
    except ParameterError:
        fitted = None
    return Fit(eff, x, std, cov, rss[0], rss[1], n_tip, n_theta,
               bic(rss, (n_tip, n_theta), k) if ok else math.inf, ok and converged,
               str(message) if ok else "no equilibrium, or parameters outside the physical range",
               theta, tips, at_bound, fitted,
               tuple(label for label, on in zip(eff.labels, gauge[0]) if on) if gauge else ())


def _on_gauge(x: FloatArray, eff: Effect, gauge: tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]) -> FloatArray:
    """x with every force-scaled parameter times the factor that brings the mean gain back to the file's (the
    same equilibria: the statics' scale symmetry), within the bounds."""
    scaled, anchor = gauge
    factor = float(np.mean(eff.nominal[anchor])) / float(np.mean(x[anchor]))
    return np.clip(np.where(scaled, x * factor, x), eff.lower, eff.upper)


def folds(n: int, k: int, seed: int, groups: npt.NDArray[np.intp] | None = None) -> list[npt.NDArray[np.intp]]:
    """k folds (sorted indices) of n samples, seeded. With ``groups`` (an operating point per sample, ids
    0..m-1) whole operating points are left out together, so a repeat is never checked against its own
    twin; at most as many folds as points. Without groups (or with every sample its own point) the samples
    are permuted alone, as before groups existed."""
    if groups is None:
        groups = np.arange(n)
    m = int(groups.max()) + 1 if n else 0
    order = np.random.default_rng(seed).permutation(m)
    return [np.sort(np.flatnonzero(np.isin(groups, part))) for part in np.array_split(order, min(k, m))]


def held_out(eff: Effect, params: RobotParams, data: MeasuredSet, folds: list[npt.NDArray[np.intp]],
              sigma_tip: float, sigma_theta: float, theta0: FloatArray, options: SolverOptions, gravity: bool
              ) -> tuple[FloatArray, FloatArray]:
    """Predictions of every sample by the model fitted without its fold."""
    theta = np.full_like(data.thetas, np.nan)
    tips = np.full_like(data.tips, np.nan)
    for test in folds:
        train = np.setdiff1d(np.arange(len(data)), test)
        fit = fit_effect(eff, params, data.subset(train), sigma_tip=sigma_tip, sigma_theta=sigma_theta,
                         theta0=theta0[train], options=options, gravity=gravity)
        if eff.apply(fit.x, params).joint_friction > 0.0:   # a history: the held-out samples in their place in it
            res, t = predict(eff, fit.x, params, data.tensions, data.orientations, options=options, gravity=gravity,
                             stamps=data.stamps)
            theta[test], tips[test] = res.theta[test], t[test]
            continue
        res, t = predict(eff, fit.x, params, data.tensions[test], data.orientations[test], theta0=theta0[test],
                         options=options, gravity=gravity)
        theta[test], tips[test] = res.theta, t
    return theta, tips


def rmse(pred: FloatArray, meas: FloatArray, per_row: bool) -> float:
    """RMSE of the measured values; ``per_row``: of whole rows (a tip's three coordinates as one error)."""
    m = np.isfinite(meas) & np.isfinite(pred)
    if per_row:
        rows = np.all(np.isfinite(meas), axis=1)
        return float(np.sqrt(np.mean(np.sum((pred - meas)[rows] ** 2, axis=1)))) if rows.any() else math.nan
    return float(np.sqrt(np.mean((pred - meas)[m] ** 2))) if m.any() else math.nan
