"""Diagnosis from measured data: what the nominal model gets wrong, the cause, the gain.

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

1. Baseline: the nominal model's errors per sample and where they gather.
2. Candidates: every effect of :mod:`.effects` is fitted by weighted least
   squares (weights 1/sigma^2 per channel; sigma given or estimated from the
   residuals, iteratively reweighted), with parameter uncertainties from the
   Jacobian (weak directions show up as large standard deviations).
3. Cause: the lowest BIC, confirmed by k-fold cross-validation and by a
   likelihood-ratio test corrected for the candidates tried; ``none`` when no
   effect passes. Fits on a physical limit are refused, parameters known to
   no better than ten times their typical size are never named.
4. More causes: forward selection (the same three tests) until the given
   noise explains the data, then backward checks; pairs the data cannot
   separate are reported with what to measure.
5. Gain: held-out tip (and angle) RMSE of the nominal vs the extended model.

Gaussian likelihood with a variance per channel: profiling the variances
gives -2 ln L = sum_c n_c ln(RSS_c / n_c) + const, hence the BIC above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares

from .effects import EFFECTS, Effect, causes_of, effect, predict, report_parameters
from ..errors import InputError, ParameterError
from ..analysis.least_squares import least_squares_covariance
from ..model.params import RobotParams
from ..model.loads import gravity_in_base

__all__ = ["MeasuredSet", "Fit", "Diagnosis", "fit_effect", "diagnose", "mounting_of", "ADVICE", "identifiable",
           "design_warnings", "verdict", "EXPLAINED_LEVEL"]

FloatArray = npt.NDArray[np.float64]

#: Measurements that separate two effects that these data cannot tell apart.
ADVICE = {
    frozenset({"link_mass", "tip_payload"}): "measure the joint angles along the chain, or the tip at several "
                                             "tension levels: a distributed mass bends the proximal joints more "
                                             "than a tip mass of the same weight",
    frozenset({"base_tilt", "tension_bias"}): "measure at several base orientations (ground, wall, ceiling): a "
                                              "tilt turns with the base, a tension bias does not",
    frozenset({"cable_friction", "tension_bias"}): "measure over a wider range of tensions and bends: friction "
                                                   "grows with the bend, a bias stays",
    frozenset({"link_mass", "cable_friction"}): "measure at several mountings: gravity flips with the base, "
                                                "friction does not",
    frozenset({"link_mass", "base_tilt"}): "measure at several base orientations, including wall-mounted",
    frozenset({"tip_payload", "base_tilt"}): "measure at several base orientations, including wall-mounted",
    frozenset({"tension_gain", "tension_bias"}): "measure over a wide range of tension levels: a gain grows with "
                                                 "the tension, a bias stays",
    frozenset({"tension_gain", "cable_friction"}): "measure several bends at the same tensions: friction grows "
                                                   "with the bend, a gain does not",
    frozenset({"contact_radius", "cable_radius"}): "measure the joint angles along with the tip: the angles "
                                                   "follow the ratio r/R, the tip also R itself",
    frozenset({"link_length", "base_offset"}): "measure strongly bent shapes: a base offset moves the tip along "
                                               "the base axis only, a link length scales the whole chain",
    frozenset({"base_offset", "tip_offset"}): "measure strongly bent shapes: a tip offset turns with the distal "
                                              "link, a base offset does not",
    frozenset({"link_length", "tip_offset"}): "measure the joint angles along with the tip: a tip offset leaves "
                                              "the chain's shape alone",
    frozenset({"orientation_angle", "base_tilt"}): "measure the even joints' angles: alpha turns their axes, "
                                                   "a tilt turns only gravity",
    frozenset({"orientation_angle", "tension_bias"}): "measure bends in both planes at several tension levels",
}


@dataclass(frozen=True)
class MeasuredSet:
    """Measured equilibria; rows = samples.

    Attributes
    ----------
    tensions : (n, n_cables) [N]; orientations : (n, 4) reported q_wb;
    tips : (n, 3) [m] (NaN = not measured); thetas : (n, n_joints) [rad] (NaN = not measured).
    """

    tensions: FloatArray
    orientations: FloatArray
    tips: FloatArray
    thetas: FloatArray

    def __post_init__(self) -> None:
        n = len(self.tensions)
        for name in ("orientations", "tips", "thetas"):
            if len(getattr(self, name)) != n:
                raise InputError(f"{name} has {len(getattr(self, name))} rows, tensions have {n}")

    def __len__(self) -> int:
        return int(len(self.tensions))

    def subset(self, rows: npt.NDArray[np.intp]) -> "MeasuredSet":
        return MeasuredSet(self.tensions[rows], self.orientations[rows], self.tips[rows], self.thetas[rows])

    @property
    def n_values(self) -> tuple[int, int]:
        """(measured tip coordinates, measured angles)."""
        return int(np.count_nonzero(np.isfinite(self.tips))), int(np.count_nonzero(np.isfinite(self.thetas)))


def mounting_of(orientations: FloatArray) -> list[str]:
    """'ground', 'wall' or 'ceiling' per q_wb: where base_link's +z points (within 30 deg of up/down)."""
    z_up = -gravity_in_base(orientations, 1.0)[:, 2]            # cos(angle between base z and world up)
    return ["ground" if c > math.cos(math.radians(30)) else "ceiling" if c < -math.cos(math.radians(30))
            else "wall" for c in z_up]


@dataclass(frozen=True)
class Fit:
    """One model (an effect with fitted parameters, or ``none``) on a data set."""

    effect: str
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


def _residual_blocks(data: MeasuredSet, theta: FloatArray, tips: FloatArray) -> tuple[FloatArray, FloatArray]:
    m_tip = np.isfinite(data.tips)
    m_th = np.isfinite(data.thetas)
    return (tips - data.tips)[m_tip], (theta - data.thetas)[m_th]


def _bic(rss: tuple[float, float], n: tuple[int, int], k: int) -> float:
    total = sum(n)
    ll = sum(nc * math.log(max(r, 1e-300) / nc) for r, nc in zip(rss, n) if nc)
    return ll + k * math.log(max(total, 1))


def fit_effect(name: str, params: RobotParams, data: MeasuredSet, *, sigma_tip: float | None = None,
               sigma_theta: float | None = None, theta0: FloatArray | None = None, solver: str = "newton",
               reweight: int = 3, gravity: bool = True) -> Fit:
    """Fit effect ``name`` ('none' = the nominal model) to ``data`` by weighted least squares.

    Parameters
    ----------
    sigma_tip, sigma_theta : noise [m], [rad]; None = estimated from the
        residuals (iteratively reweighted, ``reweight`` rounds).
    theta0 : (n, n_joints) warm start for every solve (e.g. the nominal solutions).
    """
    n_tip, n_theta = data.n_values
    if name == "none":
        res, tips = predict("none", [], params, data.tensions, data.orientations, theta0=theta0, solver=solver,
                            gravity=gravity)
        r_tip, r_th = _residual_blocks(data, res.theta, tips)
        rss = (float(r_tip @ r_tip), float(r_th @ r_th))
        ok = bool(res.converged.all())
        return Fit("none", np.zeros(0), np.zeros(0), np.zeros((0, 0)), rss[0], rss[1], n_tip, n_theta,
                   _bic(rss, (n_tip, n_theta), 0) if ok else math.inf, ok,
                   "nominal model" if ok else "the nominal model has no equilibrium for some samples",
                   res.theta, tips)
    eff = effect(name, params)
    if n_tip + n_theta <= eff.size:
        raise InputError(f"{n_tip + n_theta} measured values cannot fit the {eff.size} parameters of {name}")
    s_tip = sigma_tip if sigma_tip else 1e-3
    s_th = sigma_theta if sigma_theta else math.radians(0.5)
    warm = [theta0]
    penalty = 1e3

    def model(x: FloatArray) -> tuple[FloatArray, FloatArray, bool]:
        try:
            res, tips = predict(name, x, params, data.tensions, data.orientations, theta0=warm[0], solver=solver,
                                gravity=gravity)
        except ParameterError:                  # outside the physical range (r >= R, crossing holes): a misfit
            nan = np.full_like(data.thetas, np.nan)
            return nan, np.full_like(data.tips, np.nan), False
        return res.theta, tips, bool(res.converged.all())

    def weighted(x: FloatArray) -> FloatArray:
        theta, tips, ok = model(x)
        r_tip, r_th = _residual_blocks(data, theta, tips)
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
        theta, tips, ok = model(x)
        warm[0] = theta if ok else theta0
        r_tip, r_th = _residual_blocks(data, theta, tips)
        if sigma_tip is None and n_tip:
            s_tip = max(math.sqrt(float(r_tip @ r_tip) / n_tip), 1e-7)
        if sigma_theta is None and n_theta:
            s_th = max(math.sqrt(float(r_th @ r_th) / n_theta), 1e-7)
        if sigma_tip is not None and sigma_theta is not None:
            break
    theta, tips, ok = model(x)
    r_tip, r_th = _residual_blocks(data, theta, tips)
    rss = (float(r_tip @ r_tip), float(r_th @ r_th))
    J = jacobian(x)
    dof = max(n_tip + n_theta - eff.size, 1)
    chi2 = float(np.sum(weighted(x) ** 2)) / dof
    cov = least_squares_covariance(J, rcond=1e-9, tiny=1e-100) * chi2   # an unseen direction: huge variance
    std = np.sqrt(np.abs(np.diag(cov)))
    # a bound the optimum presses on: within a step of it, or trf's active set
    near = (x - eff.lower <= 1e-3 * eff.scale) | (eff.upper - x <= 1e-3 * eff.scale)
    at_bound = tuple(label for label, a, b in zip(eff.labels, active, near) if a != 0 or b)
    return Fit(name, x, std, cov, rss[0], rss[1], n_tip, n_theta,
               _bic(rss, (n_tip, n_theta), eff.size) if ok else math.inf, ok and converged,
               str(message) if ok else "no equilibrium, or parameters outside the physical range",
               theta, tips, at_bound)


@dataclass(frozen=True)
class Diagnosis:
    """The outcome of :func:`diagnose`; see :meth:`to_json` for the report's fields."""

    cause: str
    fit: Fit
    baseline: Fit
    candidates: tuple[Fit, ...]
    ambiguous_with: tuple[str, ...]
    advice: str
    sigma_tip: float
    sigma_theta: float
    sigma_estimated: bool
    held_out: dict[str, float]
    folds: int
    params: RobotParams = field(repr=False)
    data: MeasuredSet = field(repr=False)
    warnings: tuple[str, ...] = ()
    unidentifiable: tuple[str, ...] = ()
    given_tip: float | None = None
    given_theta: float | None = None
    steps: tuple[dict[str, object], ...] = ()
    inseparable: tuple[tuple[str, str], ...] = ()
    refused: tuple[tuple[str, str], ...] = ()

    @property
    def causes(self) -> tuple[str, ...]:
        """The named causes, in the order they were added (empty for ``none``)."""
        return causes_of(self.cause) if self.cause != "none" else ()

    def calibration(self) -> dict[str, object]:
        """The robot parameters (YAML keys) the named causes change, with their fitted values: what
        ``diagnose --write-config`` writes over the nominal file (empty for ``none``)."""
        if self.cause == "none":
            return {}
        changes = effect(self.cause, self.params).model.changes(self.fit.x, self.params)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in changes.items()}

    def fits(self) -> tuple[dict[str, object], dict[str, object]]:
        """The verdict (see :func:`verdict`) of the final and of the nominal model."""
        k = 0 if self.cause == "none" else effect(self.cause, self.params).size
        return (verdict(self.fit, self.given_tip, self.given_theta, k),
                verdict(self.baseline, self.given_tip, self.given_theta, 0))

    # ---- errors -------------------------------------------------------------------------
    def errors(self, fit: Fit) -> dict[str, object]:
        """RMSE, mean total-bending error and where the errors gather, for one model."""
        d = self.data
        out: dict[str, object] = {}
        tip_err = np.linalg.norm(fit.tips - d.tips, axis=1)
        m_tip = np.all(np.isfinite(d.tips), axis=1)
        if m_tip.any():
            out["tip_rmse"] = float(np.sqrt(np.mean(np.sum((fit.tips - d.tips)[m_tip] ** 2, axis=1))))
            out["tip_error_per_sample"] = [float(v) if ok else None for v, ok in zip(tip_err, m_tip)]
        m_th = np.isfinite(d.thetas)
        if m_th.any():
            diff = np.where(m_th, fit.theta - d.thetas, 0.0)
            out["theta_rmse"] = float(np.sqrt(np.sum(diff ** 2) / np.count_nonzero(m_th)))
            rows = m_th.any(axis=1)
            bend = np.abs(np.sum(np.where(m_th, fit.theta, 0.0), axis=1) - np.sum(np.where(m_th, d.thetas, 0.0), axis=1))
            out["mean_total_bending_error"] = float(np.mean(bend[rows]))
            out["theta_rmse_by_joint"] = [float(np.sqrt(np.mean(diff[m_th[:, k], k] ** 2))) if m_th[:, k].any()
                                          else None for k in range(d.thetas.shape[1])]
        groups: dict[str, dict[str, float]] = {}
        mounts = np.array(mounting_of(d.orientations))
        total = d.tensions.sum(axis=1)
        edges = np.quantile(total, [1 / 3, 2 / 3]) if len(total) >= 3 else np.array([np.inf, np.inf])
        level = np.where(total <= edges[0], "low", np.where(total <= edges[1], "mid", "high"))
        for label, keys in (("by_mounting", mounts), ("by_tension_level", level)):
            groups[label] = {}
            for key in dict.fromkeys(keys):
                sel = (keys == key) & m_tip
                if sel.any():
                    groups[label][str(key)] = float(np.sqrt(np.mean(np.sum((fit.tips - d.tips)[sel] ** 2, axis=1))))
        out.update(groups)
        return out

    def to_json(self) -> dict[str, object]:
        """The JSON report (docs/CONVENTIONS.md: cause, parameters, baseline, extended, gain)."""
        parameters = report_parameters(self.cause, self.fit.x, self.params)
        uncertainty = report_parameters(self.cause, self.fit.std, self.params)
        final, nominal = self.fits()
        base = self.errors(self.baseline)
        ext = self.errors(self.fit)
        extended = {"in_sample": ext}
        gain: dict[str, object] = {"folds": self.folds}
        for key in ("tip_rmse", "theta_rmse"):
            if key in base:
                extended[key] = self.held_out[f"extended_{key}"]
                gain[f"{key}_reduction"] = 1.0 - self.held_out[f"extended_{key}"] / max(self.held_out[f"baseline_{key}"], 1e-300)
                gain[f"held_out_baseline_{key}"] = self.held_out[f"baseline_{key}"]
                gain[f"held_out_extended_{key}"] = self.held_out[f"extended_{key}"]
        candidates = []
        for c in self.candidates:
            ce = effect(c.effect, self.params)
            candidates.append({"effect": c.effect, "parameters": {ce.key: ce.report(c.x)},
                               "std": {ce.key: ce.report(c.std)}, "bic": c.bic, "delta_bic": c.bic - self.baseline.bic,
                               "tip_rss": c.rss_tip, "theta_rss": c.rss_theta, "converged": c.converged,
                               "at_bound": list(c.at_bound)})
        causes = list(causes_of(self.cause))
        labels = list(effect(self.cause, self.params).labels) if self.cause != "none" else []
        return _plain({"cause": causes[0] if causes else "none", "parameters": parameters,
                "uncertainty": uncertainty,
                "covariance": {"labels": labels, "matrix": np.asarray(self.fit.covariance).tolist()},
                "selection": [dict(st) for st in self.steps],
                "baseline": base, "extended": extended, "gain": gain,
                "noise": {"tip_sigma": self.sigma_tip, "theta_sigma": self.sigma_theta,
                          "estimated": self.sigma_estimated},
                "candidates": candidates, "bic_none": self.baseline.bic,
                "ambiguous_with": list(self.ambiguous_with), "advice": self.advice,
                "inseparable": [{"causes": [a, b], "advice": _advice(a, b)} for a, b in self.inseparable],
                "refused": [{"effect": name, "reason": why} for name, why in self.refused],
                "fit": final, "fit_nominal": nominal,
                "causes": causes,
                "n_samples": len(self.data), "warnings": list(self.warnings),
                "unidentifiable": list(self.unidentifiable), "summary": self.summary()})

    def summary(self) -> str:
        """A few lines a person reads in ten seconds."""
        base = self.errors(self.baseline)
        lines = []
        what = []
        if "tip_rmse" in base:
            what.append(f"misses the tip by {1000 * base['tip_rmse']:.1f} mm RMS")
        if "theta_rmse" in base:
            what.append(f"{'' if what else 'misses '}the angles by {math.degrees(base['theta_rmse']):.2f} deg RMS "
                        f"(total bending {math.degrees(base['mean_total_bending_error']):.2f} deg)")
        worst = base.get("by_mounting", {})
        where = f"; worst {max(worst, key=worst.get)}-mounted" if len(worst) > 1 else ""
        lines.append(f"the nominal model {' and '.join(what)}{where}")
        final, nominal = self.fits()
        if self.cause == "none" and final["explained"] is False:
            skip = set(self.unidentifiable) | {name for name, _ in self.refused}
            best = min((c for c in self.candidates if c.effect not in skip), key=lambda c: c.bic, default=None)
            partial = "" if best is None else (f"; the best partial candidate, {best.effect}, leaves chi^2 "
                                               f"{verdict(best, self.given_tip, self.given_theta, effect(best.effect, self.params).size)['chi2']:.0f}")
            lines.append(f"cause: none of the candidates explains the errors: the residual is "
                         f"{final['residual_to_noise']:.1f} times the given noise (chi^2 = {final['chi2']:.0f} "
                         f"for {final['dof']} dof, p = {final['p_value']:.2g}){partial}: a cause outside the list")
        elif self.cause == "none":
            lines.append("cause: none (no effect explains the errors better than noise)")
        else:
            eff = effect(self.cause, self.params)
            lines.append("cause: " + eff.describe(self.fit.x, self.fit.std))
            parts = []
            for key, unit, f in (("tip_rmse", "mm", 1000.0), ("theta_rmse", "deg", math.degrees(1.0))):
                if f"baseline_{key}" in self.held_out:
                    b, e = self.held_out[f"baseline_{key}"], self.held_out[f"extended_{key}"]
                    parts.append(f"held-out {key.split('_')[0]} error {f * b:.2f} {unit} -> {f * e:.2f} {unit} "
                                 f"({100 * (e / max(b, 1e-300) - 1):+.0f}%)")
            lines.append("; ".join(parts))
        for a, b in self.inseparable:
            lines.append(f"cannot be told apart with these data: {_advice(a, b)}")
        if final["explained"] is False:             # what is left unexplained: candidates the physics forbade
            for name, why in self.refused:
                lines.append(f"refused: {name}: {why}")
        if final["explained"] is not None:
            word = "consistent with" if final["explained"] else "NOT consistent with"
            lines.append(f"the final model is {word} the given noise: chi^2 = {final['chi2']:.1f} for {final['dof']} "
                         f"dof, p = {final['p_value']:.3g} (nominal: chi^2 = {nominal['chi2']:.1f}, "
                         f"p = {nominal['p_value']:.3g}; test at the {100 * EXPLAINED_LEVEL:g} % level)")
        else:
            lines.append("noise estimated from these residuals: the verdict is only relative (give --tip-sigma and "
                         "--theta-sigma for a test against the noise)")
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)


def _plain(value: object) -> object:
    """JSON-ready: non-finite numbers (an unidentified direction, a failed fit) become null."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _folds(n: int, k: int, seed: int) -> list[npt.NDArray[np.intp]]:
    order = np.random.default_rng(seed).permutation(n)
    return [np.sort(part) for part in np.array_split(order, min(k, n))]


def _held_out(name: str, params: RobotParams, data: MeasuredSet, folds: list[npt.NDArray[np.intp]],
              sigma_tip: float, sigma_theta: float, theta0: FloatArray, solver: str, gravity: bool
              ) -> tuple[FloatArray, FloatArray]:
    """Predictions of every sample by the model fitted without its fold."""
    theta = np.full_like(data.thetas, np.nan)
    tips = np.full_like(data.tips, np.nan)
    for test in folds:
        train = np.setdiff1d(np.arange(len(data)), test)
        fit = fit_effect(name, params, data.subset(train), sigma_tip=sigma_tip, sigma_theta=sigma_theta,
                         theta0=theta0[train], solver=solver, gravity=gravity)
        res, t = predict(name, fit.x, params, data.tensions[test], data.orientations[test], theta0=theta0[test],
                         solver=solver, gravity=gravity)
        theta[test], tips[test] = res.theta, t
    return theta, tips


def _rmse(pred: FloatArray, meas: FloatArray, per_row: bool) -> float:
    m = np.isfinite(meas) & np.isfinite(pred)
    if per_row:
        rows = np.all(np.isfinite(meas), axis=1)
        return float(np.sqrt(np.mean(np.sum((pred - meas)[rows] ** 2, axis=1)))) if rows.any() else math.nan
    return float(np.sqrt(np.mean((pred - meas)[m] ** 2))) if m.any() else math.nan


def diagnose(params: RobotParams, data: MeasuredSet, *, sigma_tip: float | None = None,
             sigma_theta: float | None = None, effects: tuple[str, ...] = EFFECTS[1:], folds: int = 5,
             seed: int = 0, solver: str = "newton", ambiguity: float = 2.0, gravity: bool = True,
             max_causes: int = 3) -> Diagnosis:
    """Explain what the nominal model gets wrong on ``data`` by effects, or none.

    The best single effect (lowest BIC, confirmed on held-out samples and by
    :func:`_likelihood_ratio`) is the first cause; then forward selection
    adds, one at a time, the effect whose joint fit with the causes so far
    has the lowest BIC, while that BIC drops by more than ``ambiguity``, the
    likelihood-ratio test passes and the held-out error drops too, up to
    ``max_causes``, and stops as soon as the model is explained by the given
    noise (see :func:`verdict`). Backward checks then drop a cause whose
    removal costs less than ``ambiguity`` in BIC. Fits pressing on a bound are
    refused (``Diagnosis.refused``).

    Parameters
    ----------
    sigma_tip, sigma_theta : measurement noise [m], [rad]; None = estimated.
    effects : candidates (names from :data:`~snake_statics_core.diagnosis.effects.EFFECTS`).
    folds : k of the k-fold cross-validation (at most one sample per fold).
    ambiguity : BIC difference below which two effects cannot be told apart.
    max_causes : int, default 3.

    Raises
    ------
    InputError
        Fewer samples than the largest candidate's parameters, or nothing measured.
    """
    n_tip, n_theta = data.n_values
    if n_tip + n_theta == 0:
        raise InputError("the data hold no measured tip or angle")
    if len(data) < 2:
        raise InputError(f"{len(data)} sample: a diagnosis needs at least 2 (one to fit, one to check)")
    too_many = [f"{name} ({effect(name, params).size} parameters)" for name in effects
                if n_tip + n_theta <= effect(name, params).size]
    if too_many:
        raise InputError(f"{n_tip + n_theta} measured values are too few for {', '.join(too_many)}: "
                         f"measure more samples or leave those effects out (--effects)")
    baseline = fit_effect("none", params, data, solver=solver, gravity=gravity)
    if not baseline.converged:
        raise InputError(f"the nominal model has no equilibrium for some samples: {baseline.message}")
    theta0 = baseline.theta
    fits = [fit_effect(name, params, data, sigma_tip=sigma_tip, sigma_theta=sigma_theta, theta0=theta0,
                       solver=solver, gravity=gravity) for name in effects]
    warnings = design_warnings(data)
    # a parameter known to no better than ten times its typical size is not identified by these data:
    # its effect is never named as the cause
    unidentified = tuple(f.effect for f in fits if not identifiable(f, effect(f.effect, params)))
    if unidentified:
        warnings += (f"not identifiable from these data (an uncertainty over ten times the parameter's typical "
                     f"size): {', '.join(unidentified)}; not named as a cause",)
    # a fit that presses on a bound wants a value outside the physical range (a negative mass, r >= R)
    # or outside the range searched: never a cause, and reported
    refused = {f.effect: _refusal(f, params) for f in fits if f.at_bound and f.effect not in unidentified}
    excluded = set(unidentified) | set(refused)
    ranked = sorted((f for f in fits if f.effect not in excluded), key=lambda f: f.bic) or [baseline]
    best = ranked[0]
    # noise: given, or from the best model's residuals
    s_tip = sigma_tip or (math.sqrt(best.rss_tip / best.n_tip) if best.n_tip else math.nan)
    s_th = sigma_theta or (math.sqrt(best.rss_theta / best.n_theta) if best.n_theta else math.nan)
    parts = _folds(len(data), folds, seed)
    noise = (sigma_tip or s_tip, sigma_theta or s_th)

    def held_out(name: str) -> dict[str, float]:
        th, tp = ((baseline.theta, baseline.tips) if name == "none" else
                  _held_out(name, params, data, parts, noise[0], noise[1], theta0, solver, gravity))
        out = {}
        for key, pred, meas, per_row in (("tip_rmse", tp, data.tips, True), ("theta_rmse", th, data.thetas, False)):
            if (n_tip if key == "tip_rmse" else n_theta):
                out[key] = _rmse(pred, meas, per_row)
        return out

    def score(errors: dict[str, float]) -> float:
        """The held-out misfit of both channels, each in units of its noise."""
        total = 0.0
        if n_tip:
            total += (errors["tip_rmse"] / (noise[0] or 1.0)) ** 2 * n_tip
        if n_theta:
            total += (errors["theta_rmse"] / (noise[1] or 1.0)) ** 2 * n_theta
        return total

    def joint_fit(names: list[str], start: Fit) -> Fit:
        return fit_effect("+".join(names), params, data, sigma_tip=sigma_tip, sigma_theta=sigma_theta,
                          theta0=start.theta, solver=solver, gravity=gravity)

    def usable(f: Fit) -> bool:
        return f.converged and not f.at_bound and identifiable(f, effect(f.effect, params))

    nominal_errors = held_out("none")
    best_errors = nominal_errors if best is baseline else held_out(best.effect)
    first_test = _likelihood_ratio(best, baseline, sigma_tip, sigma_theta, len(ranked))
    confirmed = (best is not baseline and best.bic < baseline.bic - ambiguity
                 and score(best_errors) < score(nominal_errors) and first_test["significant"])
    steps: list[dict[str, object]] = []
    pairs: list[tuple[str, str]] = []                   # (cause, a candidate the data cannot tell from it)
    if confirmed:
        cause, fit, errors = best.effect, best, best_errors
        pairs += [(best.effect, f.effect) for f in ranked[1:] if f.bic - best.bic < ambiguity]
        steps.append({"added": best.effect, "bic": best.bic, "held_out_score": score(errors), **first_test})
        while len(causes_of(cause)) < max_causes:
            if verdict(fit, sigma_tip, sigma_theta, fit.x.size)["explained"]:
                break                                           # explained by the noise: nothing more to name
            names = list(causes_of(cause))
            trials = [f for f in (joint_fit(names + [n], fit) for n in effects
                                  if n not in names and n not in excluded) if usable(f)]
            if not trials:
                break
            cand = min(trials, key=lambda f: f.bic)
            test = _likelihood_ratio(cand, fit, sigma_tip, sigma_theta, len(trials))
            if not (cand.bic < fit.bic - ambiguity and test["significant"]):
                break
            cand_errors = held_out(cand.effect)
            if not score(cand_errors) < score(errors):
                break                                           # no held-out gain: not a cause
            added = causes_of(cand.effect)[-1]
            pairs += [(added, causes_of(f.effect)[-1]) for f in trials
                      if f is not cand and f.bic - cand.bic < ambiguity]
            cause, fit, errors = cand.effect, cand, cand_errors
            steps.append({"added": added, "bic": cand.bic, "held_out_score": score(errors), **test})
        # backward checks: a cause the others make redundant (its removal costs less than the ambiguity) goes
        while len(causes_of(cause)) > 1:
            names = list(causes_of(cause))
            without = [(n, joint_fit([m for m in names if m != n], fit)) for n in names]
            without = [(n, f) for n, f in without if usable(f) and f.bic < fit.bic + ambiguity]
            if not without:
                break
            removed, fit = min(without, key=lambda item: item[1].bic)
            cause = fit.effect
            errors = held_out(cause)
            steps.append({"removed": removed, "bic": fit.bic, "held_out_score": score(errors)})
            pairs = [p for p in pairs if p[0] != removed]
        pairs += _correlated_causes(fit, params)
    else:                                   # the nominal model stands: extended = baseline
        cause, fit, errors = "none", baseline, nominal_errors
    held = {f"baseline_{k}": v for k, v in nominal_errors.items()}
    held.update({f"extended_{k}": v for k, v in errors.items()})
    first = causes_of(cause)[0] if cause != "none" else None
    close = tuple(o for c, o in pairs if c == first)
    advice = "; ".join(_advice(c, o) for c, o in pairs)
    return Diagnosis(cause, fit, baseline, tuple(fits), close, advice, s_tip, s_th,
                     sigma_tip is None or sigma_theta is None, held, len(parts), params, data, warnings,
                     unidentified, sigma_tip, sigma_theta, tuple(steps), tuple(pairs), tuple(refused.items()))


def _likelihood_ratio(new: Fit, old: Fit, sigma_tip: float | None, sigma_theta: float | None,
                      tried: int) -> dict[str, object]:
    """Whether ``new`` (``old`` plus parameters) fits significantly better, corrected for the ``tried``
    candidates it was picked from.

    The statistic is the drop of chi^2 against the given noise, or with the
    noise estimated the profiled likelihood ratio sum_c n_c ln(RSS_c,old /
    RSS_c,new); under ``old`` it follows chi^2(k), k the added parameters, and
    the threshold is its quantile at EXPLAINED_LEVEL / tried (Bonferroni): the
    best of many candidates must beat what the best of that many noise draws
    would give.
    """
    from scipy.stats import chi2 as chi2_dist
    k = max(new.x.size - old.x.size, 1)
    given = (sigma_tip or not new.n_tip) and (sigma_theta or not new.n_theta)
    if given:
        stat = ((old.rss_tip - new.rss_tip) / sigma_tip ** 2 if new.n_tip else 0.0) + \
               ((old.rss_theta - new.rss_theta) / sigma_theta ** 2 if new.n_theta else 0.0)
    else:
        stat = sum(n * math.log(max(a, 1e-300) / max(b, 1e-300)) for n, a, b in
                   ((new.n_tip, old.rss_tip, new.rss_tip), (new.n_theta, old.rss_theta, new.rss_theta)) if n)
    threshold = float(chi2_dist.isf(EXPLAINED_LEVEL / max(tried, 1), k))
    return {"likelihood_ratio": float(stat), "threshold": threshold, "significant": bool(stat > threshold)}


def _refusal(fit: Fit, params: RobotParams) -> str:
    eff = effect(fit.effect, params)
    parts = []
    for i, (label, value, lo, hi) in enumerate(zip(eff.labels, fit.x, eff.lower, eff.upper)):
        if label in fit.at_bound:
            upper = abs(value - hi) < abs(value - lo)
            kind = eff.bound_kind(i, upper)
            parts.append(f"{label} {'above' if upper else 'below'} {hi if upper else lo:.6g} "
                         f"({'its physical limit' if kind == 'physical' else 'the edge of the range searched'})")
    return f"the fit wants {', '.join(parts)}; not named as a cause"


#: |correlation| of two causes' parameters above which the data cannot separate them.
INSEPARABLE_CORRELATION = 0.95


def _correlated_causes(fit: Fit, params: RobotParams) -> list[tuple[str, str]]:
    """Pairs of named causes whose joint estimates the data cannot separate: the largest canonical
    correlation of their parameter blocks in the joint covariance exceeds INSEPARABLE_CORRELATION."""
    names = causes_of(fit.effect)
    if len(names) < 2:
        return []
    sizes = [effect(n, params).size for n in names]
    edges = np.concatenate([[0], np.cumsum(sizes)])
    sd = np.sqrt(np.abs(np.diag(fit.covariance)))
    if not np.all(np.isfinite(sd)) or np.any(sd == 0.0):
        return []
    corr = fit.covariance / np.outer(sd, sd)
    out = []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            a, b = slice(edges[i], edges[i + 1]), slice(edges[j], edges[j + 1])
            Caa, Cbb, Cab = corr[a, a], corr[b, b], corr[a, b]
            try:
                M = np.linalg.solve(Caa, Cab) @ np.linalg.solve(Cbb, Cab.T)
            except np.linalg.LinAlgError:
                continue
            rho = math.sqrt(max(float(np.max(np.real(np.linalg.eigvals(M)))), 0.0))
            if rho > INSEPARABLE_CORRELATION:
                out.append((names[i], names[j]))
    return out


def _advice(cause: str, other: str) -> str:
    return f"{cause} vs {other}: " + ADVICE.get(frozenset({cause, other}),
                                                "measure at more base orientations, tension levels and bends")


#: The level of the chi-square test of "explained by the noise".
EXPLAINED_LEVEL = 0.01


def verdict(fit: Fit, sigma_tip: float | None, sigma_theta: float | None, n_parameters: int) -> dict[str, object]:
    """chi^2 of a model against the given noise, its dof, p-value and whether the noise explains it.

    chi^2 = RSS_tip / sigma_tip^2 + RSS_theta / sigma_theta^2 over the measured
    values, dof = values - fitted parameters. With Gaussian noise of the given
    sigmas, chi^2 follows chi^2(dof) (exactly for the nominal model, whose
    parameters are not fitted; to first order for a fitted effect), so
    ``explained`` is the one-sided test p >= 1 % : a misfit many times the
    noise gets p near 0 and is never called noise. With the noise estimated
    from the same residuals, chi^2 / dof is 1 by construction: no verdict
    against the noise exists, and ``explained`` is None.
    """
    from scipy.stats import chi2 as chi2_dist
    n = fit.n_tip + fit.n_theta
    dof = max(n - n_parameters, 1)
    if not sigma_tip and fit.n_tip or not sigma_theta and fit.n_theta:
        return {"chi2": None, "dof": dof, "p_value": None, "explained": None, "residual_to_noise": None,
                "noise": "estimated: the verdict is only relative (chi^2/dof = 1 by construction)"}
    value = (fit.rss_tip / sigma_tip ** 2 if fit.n_tip else 0.0) + (fit.rss_theta / sigma_theta ** 2
                                                                     if fit.n_theta else 0.0)
    p = float(chi2_dist.sf(value, dof))
    return {"chi2": value, "dof": dof, "p_value": p, "explained": bool(p >= EXPLAINED_LEVEL),
            "residual_to_noise": math.sqrt(value / max(n, 1)), "noise": "given"}


def identifiable(fit: Fit, eff: Effect, factor: float = 10.0) -> bool:
    """Whether every fitted parameter is known to better than ``factor`` times its typical size: the
    larger of its fitted change from the nominal value and the effect's scale (a typical deviation)."""
    size = np.maximum(np.abs(fit.x - eff.nominal), eff.scale)
    return bool(np.all(np.isfinite(fit.std)) and np.all(fit.std <= factor * size))


def design_warnings(data: MeasuredSet) -> tuple[str, ...]:
    """What about the samples limits any diagnosis: repeated inputs, equal tensions, one mounting."""
    out = []
    inputs = np.round(np.hstack([data.tensions, data.orientations]), 9)
    unique = len(np.unique(inputs, axis=0))
    if unique == 1:
        out.append(f"all {len(data)} samples have the same tensions and orientation: they repeat one operating "
                   f"point, so the parameters' uncertainties describe that point only, and with the noise "
                   f"estimated they rest on a residual the repeats cannot separate from an effect")
    elif unique < len(data):
        out.append(f"{len(data) - unique} of {len(data)} samples repeat the inputs of another")
    if np.all(np.ptp(data.tensions, axis=1) <= 1e-9 * np.maximum(data.tensions.max(axis=1), 1.0)):
        out.append("every sample has equal tensions in all cables: a tension bias or gain cannot be told from "
                   "the shape; vary the tension differences")
    return tuple(out)
