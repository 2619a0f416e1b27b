"""``snake-statics reproduce``: the paper's Tables 1-3 next to this implementation.

Human-facing output: angles in degrees, positions in millimetres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import paper_data as paper
from ..model.kinematics import tip_pose
from ..model.params import RobotParams
from ..solvers import DEFAULT_SOLVER, SolverOptions, solve
from ..model.loads import make_load

__all__ = ["Estimate", "estimate", "reproduce_lines", "table3_errors", "table4_consistency", "headline_lines"]

_MATERIALS = ("abs", "aluminium", "titanium", "steel")


@dataclass(frozen=True)
class Estimate:
    """One solved case in the paper's units: angles [deg], tip [mm]."""

    theta_deg: np.ndarray
    tip_mm: np.ndarray
    converged: bool


def estimate(params: RobotParams, tensions: tuple[float, ...], mounting: str, *, gravity: bool,
             solver: str = DEFAULT_SOLVER) -> Estimate:
    """Solve one of the paper's cases (``mounting``: 'ground' or 'ceiling')."""
    load = make_load(params, tensions, paper.MOUNTINGS[mounting], gravity=gravity)
    res = solve(params, load, SolverOptions(solver=solver))
    tip, _ = tip_pose(params, res.theta)
    return Estimate(np.degrees(res.theta), 1000.0 * tip, res.converged)


def _row(label: str, printed: float, ours: float) -> str:
    ours = round(float(ours), 4) + 0.0          # no "-0.0000"
    return f"  {label:<10}{printed:>10.2f}{ours:>12.4f}{ours - printed:>+10.4f}"


def _sim_table(name: str, table: dict, kind: str, solver: str) -> list[str]:
    tensions = paper.SIM_TENSIONS[kind]
    labels = [f"theta_{k} deg" for k in range(1, 6)] + ["x mm", "y mm", "z mm"]
    out = [f"{name}: {kind} robot (n=6, alpha={'0' if kind == 'planar' else '90'} deg), "
           f"tensions {list(tensions)} N", "  quantity     paper        ours      diff"]
    star = estimate(paper.simulation_robot(kind, "steel"), tensions, "ground", gravity=False, solver=solver)
    out.append(" Est.* (no gravity; every material and mounting)")
    ours = np.concatenate([star.theta_deg, star.tip_mm])
    out += [_row(lbl, p, o) for lbl, p, o in zip(labels, table["est_star"], ours)]
    for mounting in ("ground", "ceiling"):
        for mat in _MATERIALS:
            e = estimate(paper.simulation_robot(kind, mat), tensions, mounting, gravity=True, solver=solver)
            ours = np.concatenate([e.theta_deg, e.tip_mm])
            out.append(f" Est. {mounting}-mounted, {mat} "
                       f"({paper.MATERIAL_DENSITY[mat]} g/cm^3){'' if e.converged else '  NOT CONVERGED'}")
            out += [_row(lbl, p, o) for lbl, p, o in zip(labels, table[mounting][mat]["est"], ours)]
    return out


def table3_errors(solver: str = DEFAULT_SOLVER) -> dict[str, dict[str, float]]:
    """Section 4.2.1's errors of our estimates against Table 3's measurements.

    Per mounting: mean |sum theta_est - sum theta_exp| [deg] and mean tip
    error [mm], with (``est``) and without (``est_star``) gravity.
    """
    params = paper.experiment_robot()
    out: dict[str, dict[str, float]] = {}
    for mounting in ("ground", "ceiling"):
        bend = {"est": [], "est_star": []}
        tip = {"est": [], "est_star": []}
        for tensions, row in zip(paper.TABLE3_TENSIONS, paper.TABLE3):
            exp = np.array(row[f"{mounting}_exp"])
            for key, grav in (("est", True), ("est_star", False)):
                e = estimate(params, tensions, mounting, gravity=grav, solver=solver)
                bend[key].append(abs(e.theta_deg.sum() - exp[:5].sum()))
                tip[key].append(float(np.linalg.norm(e.tip_mm - exp[5:])))
        out[mounting] = {"bending_est": float(np.mean(bend["est"])),
                         "bending_est_star": float(np.mean(bend["est_star"])),
                         "tip_est": float(np.mean(tip["est"])),
                         "tip_est_star": float(np.mean(tip["est_star"]))}
    return out


def reproduce_lines(solver: str = DEFAULT_SOLVER) -> list[str]:
    """Every line ``snake-statics reproduce`` prints."""
    out = [f"Hu et al., Robotics 2023, reproduced with the '{solver}' solver "
           "(paper = as printed, ours = this implementation)", ""]
    out += _sim_table("Table 1", paper.TABLE1, "planar", solver) + [""]
    out += _sim_table("Table 2", paper.TABLE2, "spatial", solver) + [""]
    params = paper.experiment_robot()
    labels = [f"theta_{k} deg" for k in (2, 4, 6, 8, 10)] + ["x mm", "y mm", "z mm"]
    out.append("Table 3: experimental robot (n=12, alpha=90 deg, m=3.8 g); odd joints are 0 in every column")
    out.append("  quantity     paper        ours      diff")
    for i, (tensions, row) in enumerate(zip(paper.TABLE3_TENSIONS, paper.TABLE3), start=1):
        for key, mounting, grav, title in (("est_star", "ground", False, "Est.*"),
                                           ("ground_est", "ground", True, "G-M Est."),
                                           ("ceiling_est", "ceiling", True, "C-M Est.")):
            e = estimate(params, tensions, mounting, gravity=grav, solver=solver)
            odd = float(np.max(np.abs(e.theta_deg[0::2])))
            ours = np.concatenate([e.theta_deg[1::2], e.tip_mm])
            out.append(f" experiment {i} {list(tensions)} N, {title} (max |odd theta| {odd:.1e} deg)")
            out += [_row(lbl, p, o) for lbl, p, o in zip(labels, row[key], ours)]
    out += ["", "Table 3 against the measurements (Section 4.2.1): mean total-bending error, mean tip error",
            "  mounting  quantity                         paper      ours"]
    errors = table3_errors(solver)
    names = {"bending_est": "bending error, with gravity, deg", "bending_est_star": "bending error, no gravity, deg",
             "tip_est": "tip error, with gravity, mm", "tip_est_star": "tip error, no gravity, mm"}
    for mounting in ("ground", "ceiling"):
        for key, label in names.items():
            out.append(f"  {mounting:<9} {label:<32}{paper.TABLE3_HEADLINE[mounting][key]:>7.2f}"
                       f"{errors[mounting][key]:>10.3f}")
        red_ours = 1.0 - errors[mounting]["tip_est"] / errors[mounting]["tip_est_star"]
        red_paper = 1.0 - paper.TABLE3_HEADLINE[mounting]["tip_est"] / paper.TABLE3_HEADLINE[mounting]["tip_est_star"]
        out.append(f"  {mounting:<9} {'tip error reduction by gravity':<32}{100 * red_paper:>6.1f}%"
                   f"{100 * red_ours:>9.1f}%")
    if not all(math.isfinite(v) for m in errors.values() for v in m.values()):
        out.append("  (some cases did not converge)")
    out += [""] + headline_lines(errors, solver)
    return out


def table4_consistency(solver: str = DEFAULT_SOLVER) -> list[dict[str, float]]:
    """Table 4's positions were not published; its errors still bound our estimates.

    With P the measured tip, |Est - P| = err(Est) and |Est* - P| = err(Est*), so
    by the triangle inequality | |Est - Est*| - err(Est*) | <= err(Est) must
    hold for our Est. and Est*. One row per mounting and payload.
    """
    params = paper.experiment_robot()
    rows = []
    for mounting in ("ground", "ceiling"):
        for i, tensions in enumerate(paper.TABLE4_TENSIONS):
            est = estimate(params, tensions, mounting, gravity=True, solver=solver)
            star = estimate(params, tensions, mounting, gravity=False, solver=solver)
            gap = float(np.linalg.norm(est.tip_mm - star.tip_mm))
            err_star, err = paper.TABLE4[mounting]["est_star"][i], paper.TABLE4[mounting]["est"][i]
            rows.append({"mounting": mounting, "tip": i + 1, "distance_mm": gap, "err_est_star_mm": err_star,
                         "err_est_mm": err, "slack_mm": err - abs(gap - err_star)})
    return rows


def headline_lines(errors: dict[str, dict[str, float]], solver: str = DEFAULT_SOLVER) -> list[str]:
    """The paper's headline (91.5% less tip error with gravity compensation) next to ours."""
    red = {m: 1.0 - paper.TABLE3_HEADLINE[m]["tip_est"] / paper.TABLE3_HEADLINE[m]["tip_est_star"]
           for m in ("ground", "ceiling")}
    t4 = {m: 1.0 - np.mean(paper.TABLE4[m]["est"]) / np.mean(paper.TABLE4[m]["est_star"]) for m in ("ground", "ceiling")}
    ours = {m: 1.0 - errors[m]["tip_est"] / errors[m]["tip_est_star"] for m in ("ground", "ceiling")}
    consistency = table4_consistency(solver)
    held = sum(r["slack_mm"] >= 0 for r in consistency)
    worst = min(consistency, key=lambda r: r["slack_mm"])
    return [
        "Headline: tip error reduction by gravity compensation on the experiments",
        f"  paper, abstract: {100 * paper.HEADLINE_REDUCTION:.1f}% on average",
        f"  paper, from its printed mean errors: Table 3 ground {100 * red['ground']:.1f}%, ceiling "
        f"{100 * red['ceiling']:.1f}%; Table 4 ground {100 * t4['ground']:.1f}%, ceiling {100 * t4['ceiling']:.1f}%; "
        f"mean {100 * np.mean([*red.values(), *t4.values()]):.1f}%",
        f"  ours, Table 3 (measured tips published): ground {100 * ours['ground']:.1f}%, ceiling "
        f"{100 * ours['ceiling']:.1f}%",
        "  ours, Table 4: the measured tips were not published; their errors bound ours instead:",
        f"  | |Est - Est*| - err(Est*) | <= err(Est) holds for {held} of {len(consistency)} payloads "
        f"(tightest: {worst['mounting']} P{worst['tip']}, slack {worst['slack_mm']:.2f} mm)",
    ]
