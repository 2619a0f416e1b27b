"""``snake-statics reproduce``: the paper's Tables 1-3 next to this implementation.

Human-facing output: angles in degrees, positions in millimetres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import paper_data as paper
from .kinematics import tip_pose
from .params import RobotParams
from .solvers import DEFAULT_SOLVER, solve
from .statics import make_load

__all__ = ["Estimate", "estimate", "reproduce_lines", "table3_errors"]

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
    res = solve(params, load, solver=solver)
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
    return out
