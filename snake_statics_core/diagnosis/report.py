"""The report of a diagnosis: its JSON document and the summary a person reads, from the results alone.

Nothing here fits, solves or tests: every number comes from the
:class:`~.selection.Diagnosis` it is given (its fits, verdicts and errors).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .statistics import EXPLAINED_LEVEL

if TYPE_CHECKING:                        # the record this module formats (made by .selection, which calls it)
    from .selection import Diagnosis

__all__ = ["ADVICE", "advice", "plain", "diagnosis_json", "summary_text"]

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


def advice(cause: str, other: str) -> str:
    """What to measure to tell ``cause`` from ``other``."""
    return f"{cause} vs {other}: " + ADVICE.get(frozenset({cause, other}),
                                                "measure at more base orientations, tension levels and bends")


def plain(value: object) -> object:
    """JSON-ready: non-finite numbers (an unidentified direction, a failed fit) become null."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def diagnosis_json(d: "Diagnosis", summary: str) -> dict[str, object]:
    """The JSON report of a diagnosis (docs/CONVENTIONS.md: cause, parameters, baseline, extended, gain),
    JSON-ready (non-finite numbers are null), with ``summary`` (:func:`summary_text`) in it."""
    parameters = d.fit.effect.report(d.fit.x)
    uncertainty = d.fit.effect.report(d.fit.std)
    final, nominal = d.verdict, d.verdict_nominal
    base = d.errors_baseline
    ext = d.errors_extended
    extended = {"in_sample": ext}
    gain: dict[str, object] = {"folds": d.folds}
    for key in ("tip_rmse", "theta_rmse"):
        if key in base:
            extended[key] = d.held_out[f"extended_{key}"]
            gain[f"{key}_reduction"] = 1.0 - d.held_out[f"extended_{key}"] / max(d.held_out[f"baseline_{key}"], 1e-300)
            gain[f"held_out_baseline_{key}"] = d.held_out[f"baseline_{key}"]
            gain[f"held_out_extended_{key}"] = d.held_out[f"extended_{key}"]
    candidates = []
    for c in d.candidates:
        candidates.append({"effect": c.name, "parameters": c.effect.report(c.x),
                           "std": c.effect.report(c.std), "bic": c.bic, "delta_bic": c.bic - d.baseline.bic,
                           "tip_rss": c.rss_tip, "theta_rss": c.rss_theta, "converged": c.converged,
                           "at_bound": list(c.at_bound)})
    causes = list(d.causes)
    labels = list(d.fit.effect.labels)
    return plain({"cause": causes[0] if causes else "none", "parameters": parameters,
            "uncertainty": uncertainty,
            "covariance": {"labels": labels, "matrix": np.asarray(d.fit.covariance).tolist()},
            "selection": [dict(st) for st in d.steps],
            "baseline": base, "extended": extended, "gain": gain,
            "noise": {"tip_sigma": d.sigma_tip, "theta_sigma": d.sigma_theta,
                      "estimated": d.sigma_estimated,
                      "source": d.noise_source.get("tip", d.noise_source.get("theta")),
                      "sources": dict(d.noise_source), "repeats": d.history},
            "outliers": [dict(o) for o in d.outliers], "operating_points": d.operating_points,
            "candidates": candidates, "bic_none": d.baseline.bic,
            "ambiguous_with": list(d.ambiguous_with), "advice": d.advice,
            "inseparable": [{"causes": [a, b], "advice": advice(a, b)} for a, b in d.inseparable],
            "refused": [{"effect": name, "reason": why} for name, why in d.refused],
            "fit": final, "fit_nominal": nominal,
            "causes": causes,
            "n_samples": len(d.data), "warnings": list(d.warnings),
            "unidentifiable": list(d.unidentifiable), "summary": summary})


def summary_text(d: "Diagnosis") -> str:
    """A few lines a person reads in ten seconds."""
    base = d.errors_baseline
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
    if d.history is not None and d.history["disagree"]:          # before any cause: no static model fits that
        lines.append(f"the repeated inputs disagree by {d.history['ratio']:.1f} times the given noise (chi^2 = "
                     f"{d.history['chi2']:.0f} for {d.history['dof']} dof, p = {d.history['p_value']:.2g}): the "
                     f"robot's state depends on its history (hysteresis) or the data drift")
    for o in d.outliers:
        at = "" if o["stamp"] is None else f" (stamp {o['stamp']:g} s)"
        lines.append(f"outlier excluded: sample {o['sample']}{at}, chi^2 = {o['chi2']:.0f} for {o['dof']} dof "
                     f"(p below 1 % / {len(d.data) + len(d.outliers)} samples); --keep-outliers keeps it")
    final, nominal = d.verdict, d.verdict_nominal
    by = {"given": "the given noise", "repeats": "the noise the repeats measure"}
    sources = set(d.noise_source.values())
    noise_words = by[next(iter(sources))] if len(sources) == 1 and sources <= set(by) else \
        "the noise (" + ", ".join(f"{k} {v}" for k, v in d.noise_source.items()) + ")"
    if d.cause == "none" and final["explained"] is False:
        partial = "" if d.best_partial is None else (f"; the best partial candidate, {d.best_partial[0]}, leaves "
                                                     f"chi^2 {d.best_partial[1]:.0f}")
        lines.append(f"cause: none of the candidates explains the errors: the residual is "
                     f"{final['residual_to_noise']:.1f} times {noise_words} (chi^2 = {final['chi2']:.0f} "
                     f"for {final['dof']} dof, p = {final['p_value']:.2g}){partial}: a cause outside the list")
    elif d.cause == "none":
        lines.append("cause: none (no effect explains the errors better than noise)")
    else:
        lines.append("cause: " + d.fit.effect.describe(d.fit.x, d.fit.std))
        parts = [] if d.operating_points >= 2 else ["no held-out check: every sample is at one operating point "
                                                     "(the cause rests on the test against the noise alone)"]
        for key, unit, f in (("tip_rmse", "mm", 1000.0), ("theta_rmse", "deg", math.degrees(1.0))):
            if d.operating_points < 2:
                break
            if f"baseline_{key}" in d.held_out:
                b, e = d.held_out[f"baseline_{key}"], d.held_out[f"extended_{key}"]
                parts.append(f"held-out {key.split('_')[0]} error {f * b:.2f} {unit} -> {f * e:.2f} {unit} "
                             f"({100 * (e / max(b, 1e-300) - 1):+.0f}%)")
        lines.append("; ".join(parts))
    for a, b in d.inseparable:
        lines.append(f"cannot be told apart with these data: {advice(a, b)}")
    if final["explained"] is False:             # what is left unexplained: candidates the physics forbade
        for name, why in d.refused:
            lines.append(f"refused: {name}: {why}")
    if final["explained"] is not None:
        word = "consistent with" if final["explained"] else "NOT consistent with"
        lines.append(f"the final model is {word} {noise_words}: chi^2 = {final['chi2']:.1f} for {final['dof']} "
                     f"dof, p = {final['p_value']:.3g} (nominal: chi^2 = {nominal['chi2']:.1f}, "
                     f"p = {nominal['p_value']:.3g}; test at the {100 * EXPLAINED_LEVEL:g} % level)")
    else:
        lines.append("noise estimated from these residuals: the verdict is only relative (give --tip-sigma and "
                     "--theta-sigma for a test against the noise)")
    lines += [f"warning: {w}" for w in d.warnings]
    return "\n".join(lines)
