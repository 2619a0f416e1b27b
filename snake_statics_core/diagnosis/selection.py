"""Which causes explain what the nominal model gets wrong: selection over the candidate effects.

1. Baseline: the nominal model's errors per sample and where they gather.
2. Candidates: every effect of :mod:`.effects` is fitted (:mod:`.fit`).
3. Cause: the lowest BIC, confirmed by k-fold cross-validation and by a
   likelihood-ratio test corrected for the candidates tried; ``none`` when no
   effect passes. Fits on a physical limit are refused, parameters known to
   no better than ten times their typical size are never named
   (:mod:`.statistics`).
4. More causes: forward selection (the same three tests) until the given
   noise explains the data; after each addition every cause chosen before
   is tested again against the candidates in its place (a near-twin picked
   while the others were missing gives way to the right one); then backward
   checks; pairs the data cannot separate are reported with what to measure.
5. Gain: held-out tip (and angle) RMSE of the nominal vs the extended model.

The outcome, :class:`Diagnosis`, holds every result the report reads
(:mod:`.report` formats it and computes nothing again: its summary and JSON are formed from the record when
first read, not here).
"""

from __future__ import annotations

import copy
import functools
import math
from dataclasses import dataclass, field, replace
from typing import Callable, Iterable, Sequence

import numpy as np

from ..errors import InputError
from ..model.measured import MeasuredSet
from ..model.params import RobotParams
from ..solvers import DEFAULT_OPTIONS, SolverOptions
from .effects import EFFECTS, Effect, combine, effect
from .fit import Fit, fit_effect, held_out, rmse
from .fit import folds as make_folds
from . import report
from .statistics import (PureError, correlated_causes, design_warnings, fit_errors, identifiable, likelihood_ratio,
                         operating_points, outliers, pure_error, refusal, repeats_against_noise, verdict)

__all__ = ["Diagnosis", "diagnose", "FitRunner", "in_turn"]

#: Runs the fits of one step (each a call without arguments that returns a :class:`~.fit.Fit`) and yields their
#: results in the calls' order: :func:`in_turn` here, or in parallel (``diagnose --jobs``: a Dask engine's ordered
#: map). Each fit depends on its arguments alone, so every runner gives the same results.
FitRunner = Callable[[Sequence[Callable[[], Fit]]], Iterable[Fit]]


def in_turn(calls: Sequence[Callable[[], Fit]]) -> Iterable[Fit]:
    """The fits one after the other, in this process."""
    return (call() for call in calls)



@dataclass(frozen=True)
class Diagnosis:
    """The outcome of :func:`diagnose`: every result the report reads (it computes nothing again)."""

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
    verdict: dict[str, object] = field(default_factory=dict)            #: of the final model (see verdict)
    verdict_nominal: dict[str, object] = field(default_factory=dict)    #: of the nominal model
    errors_baseline: dict[str, object] = field(default_factory=dict)    #: the nominal model's (fit_errors)
    errors_extended: dict[str, object] = field(default_factory=dict)    #: the final model's
    best_partial: tuple[str, float] | None = None    #: with nothing named and no explanation: the best
                                                     #: candidate's name and chi^2
    noise_source: dict[str, str] = field(default_factory=dict)   #: per channel: "given", "repeats" or "residuals"
    history: dict[str, object] | None = None          #: the repeats against the given noise (repeats_against_noise)
    outliers: tuple[dict[str, object], ...] = ()      #: samples excluded: sample (row in the file), stamp, chi2, dof
    operating_points: int = 0                         #: distinct (tensions, orientation) among the samples

    @functools.cached_property
    def summary_text(self) -> str:
        """:func:`~.report.summary_text` of this diagnosis (formed when first read)."""
        return report.summary_text(self)

    @functools.cached_property
    def report(self) -> dict[str, object]:
        """:func:`~.report.diagnosis_json` of this diagnosis (formed when first read)."""
        return report.diagnosis_json(self, self.summary_text)

    @property
    def causes(self) -> tuple[str, ...]:
        """The named causes, in the order they were added (empty for ``none``)."""
        return self.fit.effect.causes

    def calibration(self) -> dict[str, object]:
        """The robot parameters (YAML keys) the named causes change, with their fitted values: what
        ``diagnose --write-config`` writes over the nominal file (empty for ``none``)."""
        changes = self.fit.effect.changes(self.fit.x, self.params)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in changes.items()}

    def fits(self) -> tuple[dict[str, object], dict[str, object]]:
        """The verdict (see :func:`~.statistics.verdict`) of the final and of the nominal model."""
        return self.verdict, self.verdict_nominal

    def to_json(self) -> dict[str, object]:
        """The JSON report (docs/CONVENTIONS.md: cause, parameters, baseline, extended, gain), a copy."""
        return copy.deepcopy(self.report)

    def summary(self) -> str:
        """A few lines a person reads in ten seconds."""
        return self.summary_text


def diagnose(params: RobotParams, data: MeasuredSet, *, sigma_tip: float | None = None,
             sigma_theta: float | None = None, effects: tuple[str, ...] = EFFECTS[1:], folds: int = 5,
             seed: int = 0, options: SolverOptions = DEFAULT_OPTIONS, ambiguity: float = 2.0, gravity: bool = True,
             max_causes: int = 3, keep_outliers: bool = False,
             progress: Callable[[int, int | None], None] | None = None, run_fits: FitRunner = in_turn) -> Diagnosis:
    """:func:`select` on ``data``; then, unless ``keep_outliers``, the samples whose residual under the final
    model is improbable (:func:`~.statistics.outliers`: 1 % after a Bonferroni correction, at most a tenth of
    the samples) are excluded and the selection is made again on the rest; ``Diagnosis.outliers`` names them
    (their 0-based row in the data, stamp, chi^2 and dof). The samples are taken in stamp order (the data's
    order without stamps): with joint friction they are one history. ``run_fits`` runs the candidate fits of each
    step (the first, every forward step, the backward checks): :func:`in_turn`, or in parallel, with the same
    results."""
    how = dict(sigma_tip=sigma_tip, sigma_theta=sigma_theta, effects=effects, folds=folds, seed=seed,
               options=options, ambiguity=ambiguity, gravity=gravity, max_causes=max_causes,
               progress=_Progress(progress), run_fits=run_fits)
    rows = np.arange(len(data))                # the samples in stamp order: a history (joint friction) runs so
    if data.stamps is not None and np.any(np.diff(data.stamps) < 0):
        rows = np.argsort(data.stamps, kind="stable")
        data = data.subset(rows)
    first = select(params, data, **how)
    if keep_outliers:
        return first
    used_tip = first.sigma_tip if first.noise_source.get("tip") in ("given", "repeats") else None
    used_theta = first.sigma_theta if first.noise_source.get("theta") in ("given", "repeats") else None
    bad = outliers(first.fit, data, used_tip, used_theta)
    if not bad or len(data) - len(bad) < 2:
        return first
    keep = np.setdiff1d(np.arange(len(data)), [i for i, _, _ in bad])
    found = tuple({"sample": int(rows[i]), "stamp": None if data.stamps is None else float(data.stamps[i]),
                   "chi2": chi2, "dof": dof} for i, chi2, dof in sorted(bad, key=lambda item: rows[item[0]]))
    second = select(params, data.subset(keep), **how)
    if second.verdict.get("explained") is False:        # a misfit the rest shares: systematic, not a bad sample
        note = (f"sample(s) {', '.join(str(o['sample']) for o in found)} stand out, but the rest is not explained "
                f"without them either: the misfit is systematic, and every sample is kept")
        return replace(first, warnings=first.warnings + (note,))
    return replace(second, outliers=found)


class _Progress:
    """Counts the fits a diagnosis makes (a fit of the whole data or of one fold's training set) for a
    ``progress(done, total)`` callback; the total grows as selection goes on (it is not known before)."""

    def __init__(self, callback: Callable[[int, int | None], None] | None) -> None:
        self.callback, self.done, self.total = callback, 0, 0

    def expect(self, more: int) -> None:
        self.total += more
        self.tick(0)

    def tick(self, n: int = 1) -> None:
        self.done += n
        if self.callback is not None:
            self.callback(self.done, max(self.total, self.done))


def select(params: RobotParams, data: MeasuredSet, *, sigma_tip: float | None = None,
           sigma_theta: float | None = None, effects: tuple[str, ...] = EFFECTS[1:], folds: int = 5,
           seed: int = 0, options: SolverOptions = DEFAULT_OPTIONS, ambiguity: float = 2.0, gravity: bool = True,
           max_causes: int = 3, progress: _Progress | None = None, run_fits: FitRunner = in_turn) -> Diagnosis:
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
    options : the solver's options of every solve; gravity : False = the model without the links' gravity.
    ambiguity : BIC difference below which two effects cannot be told apart.
    max_causes : int, default 3.
    run_fits : runs the candidate fits of a step (:data:`FitRunner`; default :func:`in_turn`).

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
    candidates = [effect(name, params) for name in effects]
    too_many = [f"{e.name} ({e.size} parameters)" for e in candidates if n_tip + n_theta <= e.size]
    if too_many:
        raise InputError(f"{n_tip + n_theta} measured values are too few for {', '.join(too_many)}: "
                         f"measure more samples or leave those effects out (--effects)")
    groups = operating_points(data)
    pure = pure_error(data, groups)
    given_tip, given_theta = sigma_tip, sigma_theta
    history = repeats_against_noise(pure, given_tip, given_theta)
    source: dict[str, str] = {}
    for key, n_values, given, from_repeats in (("tip", n_tip, given_tip, pure.sigma_tip),
                                               ("theta", n_theta, given_theta, pure.sigma_theta)):
        if n_values:
            source[key] = "given" if given else "repeats" if from_repeats else "residuals"
    if not given_tip and pure.sigma_tip:                  # the repeats measure the noise: an absolute verdict
        sigma_tip = pure.sigma_tip
    if not given_theta and pure.sigma_theta:
        sigma_theta = pure.sigma_theta
    bar = progress if progress is not None else _Progress(None)
    bar.expect(1 + len(candidates) + 2 * min(folds, len(data)))     # the nominal, every candidate, two held-outs
    baseline = fit_effect(effect("none", params), params, data, options=options, gravity=gravity)
    bar.tick()
    if not baseline.converged:
        raise InputError(f"the nominal model has no equilibrium for some samples: {baseline.message}")
    fits = []
    for f in run_fits([functools.partial(fit_effect, e, params, data, sigma_tip=sigma_tip, sigma_theta=sigma_theta,
                                         theta0=baseline.theta, options=options, gravity=gravity)
                       for e in candidates]):
        fits.append(f)
        bar.tick()
    # a parameter known to no better than ten times its typical size is not identified by these data: its
    # effect alone is never the first cause (on top of a chosen cause it may be: judged at each step)
    unidentified = tuple(f.name for f in fits if not identifiable(f))
    # a fit that presses on a bound wants a value outside the physical range (a negative mass, r >= R)
    # or outside the range searched: never a cause, and reported
    refused = {f.name: refusal(f) for f in fits if f.at_bound and f.name not in unidentified}
    excluded = set(unidentified) | set(refused)
    ranked = sorted((f for f in fits if f.name not in excluded), key=lambda f: f.bic) or [baseline]
    best = ranked[0]
    # noise: given, or from the best model's residuals
    s_tip = sigma_tip or (math.sqrt(best.rss_tip / best.n_tip) if best.n_tip else math.nan)
    s_th = sigma_theta or (math.sqrt(best.rss_theta / best.n_theta) if best.n_theta else math.nan)
    search = _Search(params, data, candidates, baseline, make_folds(len(data), folds, seed, groups),   # (whole
                     (sigma_tip or s_tip, sigma_theta or s_th), sigma_tip, sigma_theta, options, gravity,  # points)
                     ambiguity, bar, run_fits, n_tip, n_theta)
    nominal_errors = search.held_out_errors(baseline.effect)
    best_errors = nominal_errors if best is baseline else search.held_out_errors(best.effect)
    first_test = likelihood_ratio(best, baseline, sigma_tip, sigma_theta, len(ranked))
    # held-out checks leave out whole operating points; at one point there is none to leave out, and a cause
    # then rests on the likelihood-ratio test against a known noise (given, or measured by the repeats) alone
    checkable = len(search.parts) >= 2
    noise_known = bool(source) and set(source.values()) <= {"given", "repeats"}
    confirmed = (best is not baseline and best.bic < baseline.bic - ambiguity and first_test["significant"]
                 and (search.score(best_errors) < search.score(nominal_errors) if checkable else noise_known))
    steps: list[dict[str, object]] = []
    pairs: list[tuple[str, str]] = []                   # (cause, a candidate the data cannot tell from it)
    if confirmed:
        pairs += [(best.name, f.name) for f in ranked[1:] if f.bic - best.bic < ambiguity]
        steps.append({"added": best.name, "bic": best.bic, "held_out_score": search.score(best_errors), **first_test})
        fit, errors = best, best_errors
        if checkable:                                   # one point: one cause at most
            fit, errors = search.forward(fit, errors, max_causes, steps, pairs)
        fit, errors, pairs = search.backward(fit, errors, steps, pairs)
        pairs += correlated_causes(fit)
    else:                                   # the nominal model stands: extended = baseline
        fit, errors = baseline, nominal_errors
    named = set(fit.effect.causes)
    return _diagnosis(search, fit, errors, nominal_errors, tuple(fits), steps, pairs, design_warnings(data),
                      tuple(n for n in unidentified if n not in named),
                      {n: why for n, why in refused.items() if n not in named}, (s_tip, s_th), source, history,
                      given_tip, given_theta, int(groups.max()) + 1)


@dataclass
class _Search:
    """What every step of :func:`select` shares: the data, the candidates, the nominal fit, the folds and the
    noise the held-out errors are scored in (``noise``: tip [m], angle [rad]), the noise the tests are against
    (``sigma_tip``, ``sigma_theta``: given or measured by the repeats, None = estimated), and how fits are run
    and counted."""

    params: RobotParams
    data: MeasuredSet
    candidates: list[Effect]
    baseline: Fit
    parts: list[np.ndarray]
    noise: tuple[float, float]
    sigma_tip: float | None
    sigma_theta: float | None
    options: SolverOptions
    gravity: bool
    ambiguity: float
    bar: _Progress
    run_fits: FitRunner
    n_tip: int
    n_theta: int

    def held_out_errors(self, eff: Effect) -> dict[str, float]:
        """The held-out RMSE of ``eff``'s model (the fit's own where it fits nothing, or at one point)."""
        base, parts = self.baseline, self.parts
        th, tp = ((base.theta, base.tips) if eff.size == 0 or len(parts) < 2 else   # (one point: none)
                  held_out(eff, self.params, self.data, parts, self.noise[0], self.noise[1], base.theta,
                           self.options, self.gravity))
        self.bar.tick(len(parts) if eff.size else 0)
        out = {}
        for key, pred, meas, per_row in (("tip_rmse", tp, self.data.tips, True),
                                         ("theta_rmse", th, self.data.thetas, False)):
            if (self.n_tip if key == "tip_rmse" else self.n_theta):
                out[key] = rmse(pred, meas, per_row)
        return out

    def score(self, errors: dict[str, float]) -> float:
        """The held-out misfit of both channels, each in units of its noise."""
        total = 0.0
        if self.n_tip:
            total += (errors["tip_rmse"] / (self.noise[0] or 1.0)) ** 2 * self.n_tip
        if self.n_theta:
            total += (errors["theta_rmse"] / (self.noise[1] or 1.0)) ** 2 * self.n_theta
        return total

    def joint_fits(self, sets: list[list[Effect]], start: Fit) -> list[Fit]:
        """The joint fits of these sets of effects, each from ``start``'s angles, as one step (``run_fits``)."""
        out = []
        for f in self.run_fits([functools.partial(fit_effect, combine(chosen), self.params, self.data,
                                                  sigma_tip=self.sigma_tip, sigma_theta=self.sigma_theta,
                                                  theta0=start.theta, options=self.options, gravity=self.gravity)
                                for chosen in sets]):
            out.append(f)
            self.bar.tick()
        return out

    @staticmethod
    def usable(f: Fit) -> bool:
        return f.converged and not f.at_bound and identifiable(f)

    def forward(self, fit: Fit, errors: dict[str, float], max_causes: int, steps: list[dict[str, object]],
                pairs: list[tuple[str, str]]) -> tuple[Fit, dict[str, float]]:
        """Forward selection from the first cause: the candidate whose joint fit with the causes so far has the
        lowest BIC joins them while that BIC drops by more than ``ambiguity``, the likelihood-ratio test passes
        and the held-out error drops, up to ``max_causes``, stopping once the noise explains the data; after
        each addition the causes before it are tested again (:meth:`retest`). ``steps``, ``pairs`` are
        extended in place."""
        while len(fit.effect.causes) < max_causes:
            if verdict(fit, self.sigma_tip, self.sigma_theta, fit.n_parameters)["explained"]:
                break                                           # explained by the noise: nothing more to name
            chosen = list(fit.effect.parts)
            self.bar.expect(len(self.candidates) - len(chosen) + len(self.parts))
            # every candidate not chosen, those unidentifiable or refused alone too: identifiability, bounds
            # and the likelihood-ratio test are judged on top of the causes chosen so far
            trials = [f for f in self.joint_fits([chosen + [e] for e in self.candidates
                                                  if e.name not in fit.effect.causes], fit) if self.usable(f)]
            if not trials:
                break
            cand = min(trials, key=lambda f: f.bic)
            test = likelihood_ratio(cand, fit, self.sigma_tip, self.sigma_theta, len(trials))
            if not (cand.bic < fit.bic - self.ambiguity and test["significant"]):
                break
            cand_errors = self.held_out_errors(cand.effect)
            if not self.score(cand_errors) < self.score(errors):
                break                                           # no held-out gain: not a cause
            added = cand.effect.causes[-1]
            pairs += [(added, f.effect.causes[-1]) for f in trials
                      if f is not cand and f.bic - cand.bic < self.ambiguity]
            fit, errors = cand, cand_errors
            steps.append({"added": added, "bic": cand.bic, "held_out_score": self.score(errors), **test})
            fit, errors = self.retest(fit, errors, steps, pairs)
        return fit, errors

    def retest(self, fit: Fit, errors: dict[str, float], steps: list[dict[str, object]],
               pairs: list[tuple[str, str]]) -> tuple[Fit, dict[str, float]]:
        """Each cause chosen before the newest, against every candidate not chosen in its place, the other
        causes kept: a cause picked when the others were missing may be the near-twin of the right one (a
        load cell's bias for its gain). The best replacement takes the place if it passes the forward step's
        three tests: its joint fit lowers the BIC by more than ``ambiguity``, it passes the likelihood-ratio
        test against the model without that place (corrected for every replacement tried), and the held-out
        error drops; again, the replacement then fixed, until none does (the BIC falls every time: it ends).
        ``steps`` and ``pairs`` are extended in place."""
        placed = fit.effect.causes[-1]                  # chosen against every alternative in its place already
        while True:
            chosen = list(fit.effect.parts)
            others = [e for e in self.candidates if e.name not in fit.effect.causes]
            swaps = [(i, e) for i, c in enumerate(chosen) if c.name != placed for e in others]
            if not swaps:
                return fit, errors
            self.bar.expect(len(swaps))
            trials = list(zip(swaps, self.joint_fits([chosen[:i] + [e] + chosen[i + 1:] for i, e in swaps], fit)))
            better = [(i, e, f) for (i, e), f in trials if self.usable(f) and f.bic < fit.bic - self.ambiguity]
            if not better:
                return fit, errors
            i, e, cand = min(better, key=lambda item: item[2].bic)
            self.bar.expect(1)
            without = self.joint_fits([chosen[:i] + chosen[i + 1:]], fit)[0]
            test = likelihood_ratio(cand, without, self.sigma_tip, self.sigma_theta, len(swaps))
            if not (without.converged and test["significant"]):
                return fit, errors
            self.bar.expect(len(self.parts))
            cand_errors = self.held_out_errors(cand.effect)
            if not self.score(cand_errors) < self.score(errors):
                return fit, errors                          # no held-out gain: the cause chosen stays
            replaced = chosen[i].name
            pairs[:] = [pr for pr in pairs if pr[0] != replaced]
            pairs += [(e.name, o.name) for (j, o), f in trials
                      if j == i and o is not e and self.usable(f) and f.bic - cand.bic < self.ambiguity]
            steps.append({"replaced": replaced, "by": e.name, "bic": cand.bic,
                          "held_out_score": self.score(cand_errors), **test})
            fit, errors, placed = cand, cand_errors, e.name

    def backward(self, fit: Fit, errors: dict[str, float], steps: list[dict[str, object]],
                 pairs: list[tuple[str, str]]) -> tuple[Fit, dict[str, float], list[tuple[str, str]]]:
        """Backward checks: a cause the others make redundant (its removal costs less than the ambiguity) goes;
        ``steps`` is extended in place, the pairs without the removed causes returned."""
        while len(fit.effect.causes) > 1:
            chosen = list(fit.effect.parts)
            without = list(zip([e.name for e in chosen],
                               self.joint_fits([[o for o in chosen if o is not e] for e in chosen], fit)))
            without = [(n, f) for n, f in without if self.usable(f) and f.bic < fit.bic + self.ambiguity]
            if not without:
                break
            removed, fit = min(without, key=lambda item: item[1].bic)
            errors = self.held_out_errors(fit.effect)
            steps.append({"removed": removed, "bic": fit.bic, "held_out_score": self.score(errors)})
            pairs = [p for p in pairs if p[0] != removed]
        return fit, errors, pairs


def _diagnosis(search: _Search, fit: Fit, errors: dict[str, float], nominal_errors: dict[str, float],
               fits: tuple[Fit, ...], steps: list[dict[str, object]], pairs: list[tuple[str, str]],
               warnings: tuple[str, ...], unidentified: tuple[str, ...], refused: dict[str, str],
               sigmas: tuple[float, float], source: dict[str, str], history: dict[str, object] | None,
               given_tip: float | None, given_theta: float | None, operating_points: int) -> Diagnosis:
    """The record of a selection that ended on ``fit`` (the causes not named taken out of ``unidentified``
    and ``refused`` already): its warnings, held-out errors, verdicts and the best partial explanation."""
    sigma_tip, sigma_theta, baseline, data = search.sigma_tip, search.sigma_theta, search.baseline, search.data
    if fit.force_scaled:
        warnings += (f"the data fix the forces' ratios only (every force times one factor leaves each shape as "
                     f"it is, and no force of the nominal model fixes the factor): "
                     f"{', '.join(fit.force_scaled)} are given with the load cells' mean gain at the file's; "
                     f"weigh a link, or hang a known mass on the tip, to fix the scale",)
    if unidentified:
        warnings += (f"not identifiable from these data (an uncertainty over ten times the parameter's typical "
                     f"size): {', '.join(unidentified)}; not named as a cause",)
    held = {f"baseline_{k}": v for k, v in nominal_errors.items()}
    held.update({f"extended_{k}": v for k, v in errors.items()})
    first = fit.effect.causes[0] if fit.effect.causes else None
    close = tuple(o for c, o in pairs if c == first)
    final = verdict(fit, sigma_tip, sigma_theta, fit.n_parameters)
    if final["explained"] is not None and "repeats" in source.values():    # the noise the verdict is against
        final["noise"] = "measured by the repeats" if set(source.values()) == {"repeats"} else \
            ", ".join(f"{k}: {v}" for k, v in source.items())
    best_partial = None
    if not fit.effect.causes and final["explained"] is False:
        skip = set(unidentified) | set(refused)
        partial = min((f for f in fits if f.name not in skip), key=lambda f: f.bic, default=None)
        if partial is not None:
            best_partial = (partial.name,
                            float(verdict(partial, sigma_tip, sigma_theta, partial.n_parameters)["chi2"]))
    return Diagnosis(
        cause=fit.name, fit=fit, baseline=baseline, candidates=fits, ambiguous_with=close,
        advice="; ".join(report.advice(c, o) for c, o in pairs), sigma_tip=sigmas[0], sigma_theta=sigmas[1],
        sigma_estimated="residuals" in source.values(), held_out=held, folds=len(search.parts),
        params=search.params, data=data, warnings=warnings, unidentifiable=unidentified, given_tip=given_tip,
        given_theta=given_theta, steps=tuple(steps), inseparable=tuple(pairs), refused=tuple(refused.items()),
        verdict=final, verdict_nominal=verdict(baseline, sigma_tip, sigma_theta, 0),
        errors_baseline=fit_errors(data, baseline), errors_extended=fit_errors(data, fit),
        best_partial=best_partial, noise_source=source, history=history, outliers=(),
        operating_points=operating_points)
