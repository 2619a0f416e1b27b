"""Statistics of fits: verdicts against the noise, likelihood-ratio tests, identifiability, the errors.

A verdict is the chi-square test of "explained by the noise": with the
noise given it is absolute, with the noise estimated from the same
residuals there is none (chi^2/dof = 1 by construction), and a misfit of
many times the noise is never called noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..model.loads import gravity_in_base
from ..model.measured import MeasuredSet
from .fit import Fit

__all__ = ["EXPLAINED_LEVEL", "INSEPARABLE_CORRELATION", "verdict", "likelihood_ratio", "identifiable", "refusal",
           "correlated_causes", "fit_errors", "mounting_of", "design_warnings", "operating_points", "PureError",
           "pure_error", "repeats_against_noise", "MIN_PURE_DOF", "outliers", "OUTLIER_LEVEL", "loading"]

#: The level, before the correction for the number of samples, below which a sample's residual is improbable.
OUTLIER_LEVEL = 0.01

FloatArray = npt.NDArray[np.float64]

#: The level of the chi-square test of "explained by the noise".
EXPLAINED_LEVEL = 0.01

#: |correlation| of two causes' parameters above which the data cannot separate them.
INSEPARABLE_CORRELATION = 0.95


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


def likelihood_ratio(new: Fit, old: Fit, sigma_tip: float | None, sigma_theta: float | None,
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
    k = max(new.n_parameters - old.n_parameters, 1)
    given = (sigma_tip or not new.n_tip) and (sigma_theta or not new.n_theta)
    if given:
        stat = ((old.rss_tip - new.rss_tip) / sigma_tip ** 2 if new.n_tip else 0.0) + \
               ((old.rss_theta - new.rss_theta) / sigma_theta ** 2 if new.n_theta else 0.0)
    else:
        stat = sum(n * math.log(max(a, 1e-300) / max(b, 1e-300)) for n, a, b in
                   ((new.n_tip, old.rss_tip, new.rss_tip), (new.n_theta, old.rss_theta, new.rss_theta)) if n)
    threshold = float(chi2_dist.isf(EXPLAINED_LEVEL / max(tried, 1), k))
    return {"likelihood_ratio": float(stat), "threshold": threshold, "significant": bool(stat > threshold)}


def identifiable(fit: Fit, factor: float = 10.0) -> bool:
    """Whether every fitted parameter is known to better than ``factor`` times its typical size: the
    larger of its fitted change from the nominal value and the effect's scale (a typical deviation)."""
    eff = fit.effect
    size = np.maximum(np.abs(fit.x - eff.nominal), eff.scale)
    return bool(np.all(np.isfinite(fit.std)) and np.all(fit.std <= factor * size))


def refusal(fit: Fit) -> str:
    """Why a fit that presses on a bound is not named: which parameter, which bound, of what kind."""
    eff = fit.effect
    parts = []
    for i, (label, value, lo, hi) in enumerate(zip(eff.labels, fit.x, eff.lower, eff.upper)):
        if label in fit.at_bound:
            upper = abs(value - hi) < abs(value - lo)
            kind = eff.bound_kind(i, upper)
            parts.append(f"{label} {'above' if upper else 'below'} {hi if upper else lo:.6g} "
                         f"({'its physical limit' if kind == 'physical' else 'the edge of the range searched'})")
    return f"the fit wants {', '.join(parts)}; not named as a cause"


def correlated_causes(fit: Fit) -> list[tuple[str, str]]:
    """Pairs of named causes whose joint estimates the data cannot separate: the largest canonical
    correlation of their parameter blocks in the joint covariance exceeds INSEPARABLE_CORRELATION."""
    names = fit.effect.causes
    if len(names) < 2:
        return []
    sizes = [part.size for part in fit.effect.parts]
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


def fit_errors(data: MeasuredSet, fit: Fit) -> dict[str, object]:
    """RMSE, mean total-bending error and where the errors gather, for one model."""
    d = data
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


def mounting_of(orientations: FloatArray) -> list[str]:
    """'ground', 'wall' or 'ceiling' per q_wb: where base_link's +z points (within 30 deg of up/down)."""
    z_up = -gravity_in_base(orientations, 1.0)[:, 2]            # cos(angle between base z and world up)
    return ["ground" if c > math.cos(math.radians(30)) else "ceiling" if c < -math.cos(math.radians(30))
            else "wall" for c in z_up]


def operating_points(data: MeasuredSet) -> npt.NDArray[np.intp]:
    """The operating point of every sample: samples with equal tensions and orientation (to 1e-9, the
    resolution of any reading) share an id; ids run 0, 1, .. in the order the points first appear, so that
    samples that are all distinct get 0..n-1."""
    inputs = np.round(np.hstack([data.tensions, data.orientations]), 9)
    _, first, inverse = np.unique(inputs, axis=0, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.intp)
    rank[np.argsort(first)] = np.arange(len(first))
    return rank[np.asarray(inverse).reshape(-1)]


@dataclass(frozen=True)
class PureError:
    """The noise the repeats measure: per channel, the pooled spread of the measured values about their
    operating point's mean (pure error), its sum of squares and degrees of freedom (None/0: no repeats)."""

    sigma_tip: float | None
    sigma_theta: float | None
    ss_tip: float
    ss_theta: float
    dof_tip: int
    dof_theta: int

    @property
    def any(self) -> bool:
        return bool(self.dof_tip or self.dof_theta)


#: Fewest degrees of freedom of a pure-error estimate before it stands for the noise.
MIN_PURE_DOF = 3


def pure_error(data: MeasuredSet, groups: npt.NDArray[np.intp]) -> PureError:
    """:class:`PureError` of ``data`` over the operating points ``groups`` (see :func:`operating_points`)."""
    out = {}
    for key, values in (("tip", data.tips), ("theta", data.thetas)):
        ss, dof = 0.0, 0
        for g in np.unique(groups):
            block = values[groups == g]
            if len(block) < 2:
                continue
            for column in block.T:
                seen = column[np.isfinite(column)]
                if seen.size >= 2:
                    ss += float(np.sum((seen - seen.mean()) ** 2))
                    dof += seen.size - 1
        sigma = math.sqrt(ss / dof) if dof >= MIN_PURE_DOF and ss > 0.0 else None
        out[key] = (sigma, ss, dof)
    return PureError(out["tip"][0], out["theta"][0], out["tip"][1], out["theta"][1], out["tip"][2], out["theta"][2])


def repeats_against_noise(pure: PureError, sigma_tip: float | None, sigma_theta: float | None
                          ) -> dict[str, object] | None:
    """Whether the repeats disagree by far more than the given noise (chi^2 of the pure error against it,
    one-sided at 1 %): then the robot's state depends on its history, or the data drift. None without
    repeats or without a given noise."""
    from scipy.stats import chi2 as chi2_dist
    value, dof, ratios = 0.0, 0, []
    for ss, n, sigma in ((pure.ss_tip, pure.dof_tip, sigma_tip), (pure.ss_theta, pure.dof_theta, sigma_theta)):
        if n >= MIN_PURE_DOF and sigma:
            value += ss / sigma ** 2
            dof += n
            ratios.append(math.sqrt(ss / n) / sigma)
    if not dof:
        return None
    p = float(chi2_dist.sf(value, dof))
    return {"chi2": value, "dof": dof, "p_value": p, "ratio": max(ratios), "disagree": p < EXPLAINED_LEVEL}


def design_warnings(data: MeasuredSet) -> tuple[str, ...]:
    """What about the samples limits any diagnosis: repeated inputs, equal tensions, one mounting."""
    out = []
    unique = int(operating_points(data).max()) + 1 if len(data) else 0
    if unique == 1:
        out.append(f"all {len(data)} samples have the same tensions and orientation: they repeat one operating "
                   f"point, so no effect can be checked on held-out operating points and none is named")
    elif unique < len(data):
        out.append(f"{len(data) - unique} of {len(data)} samples repeat the inputs of another (held-out checks "
                   f"leave out whole operating points)")
    if np.all(np.ptp(data.tensions, axis=1) <= 1e-9 * np.maximum(data.tensions.max(axis=1), 1.0)):
        out.append("every sample has equal tensions in all cables: a tension bias or gain cannot be told from "
                   "the shape; vary the tension differences")
    return tuple(out)


def outliers(fit: Fit, data: MeasuredSet, sigma_tip: float | None, sigma_theta: float | None
             ) -> list[tuple[int, float, int]]:
    """The samples whose residual under ``fit`` is improbable at OUTLIER_LEVEL after a Bonferroni correction for
    the number of samples: (sample, chi^2, dof), worst first, at most a tenth of the samples.

    chi^2 of a sample is its residuals over the noise; a channel's noise not given is estimated from the
    residuals of every other sample (leaving the sample out, so that it cannot hide behind its own error).
    """
    from scipy.stats import chi2 as chi2_dist
    n = len(data)
    r_tip, r_theta = fit.tips - data.tips, fit.theta - data.thetas
    m_tip, m_theta = np.isfinite(r_tip), np.isfinite(r_theta)
    sq_tip = np.where(m_tip, r_tip, 0.0) ** 2
    sq_theta = np.where(m_theta, r_theta, 0.0) ** 2
    k = fit.n_parameters
    total = m_tip.sum() + m_theta.sum()

    def variance(sq: FloatArray, mask: npt.NDArray[np.bool_], sigma: float | None) -> FloatArray:
        if sigma:
            return np.full(n, sigma ** 2)
        rest_ss = sq.sum() - sq.sum(axis=1)
        rest_n = mask.sum() - mask.sum(axis=1) - k * mask.sum() / max(total, 1)
        return np.where(rest_n > 0, rest_ss / np.maximum(rest_n, 1e-300), np.nan)

    v_tip, v_theta = variance(sq_tip, m_tip, sigma_tip), variance(sq_theta, m_theta, sigma_theta)
    found = []
    for i in range(n):
        chi2 = 0.0
        if m_tip[i].any():
            chi2 += sq_tip[i].sum() / v_tip[i]
        if m_theta[i].any():
            chi2 += sq_theta[i].sum() / v_theta[i]
        dof = int(m_tip[i].sum() + m_theta[i].sum())
        if dof and math.isfinite(chi2) and chi2_dist.sf(chi2, dof) < OUTLIER_LEVEL / n:
            found.append((i, float(chi2), dof))
    found.sort(key=lambda item: chi2_dist.logsf(item[1], item[2]))          # the most improbable first
    return found[:n // 10]


def loading(data: MeasuredSet) -> npt.NDArray[np.int8]:
    """Per sample, whether the last change of the tensions before it loaded the robot (+1: their sum rose),
    unloaded it (-1) or left them alone (0; the first sample too), in stamp order (file order without
    stamps): with hysteresis, loaded and unloaded repeats of one input disagree."""
    order = np.arange(len(data)) if data.stamps is None else np.argsort(data.stamps, kind="stable")
    total = np.asarray(data.tensions, dtype=float).sum(axis=1)[order]
    change = np.zeros(len(data))
    change[1:] = np.diff(total)
    scale = 1e-9 * max(float(np.abs(total).max(initial=0.0)), 1.0)
    out = np.zeros(len(data), dtype=np.int8)
    out[order] = np.where(change > scale, 1, np.where(change < -scale, -1, 0))
    return out
