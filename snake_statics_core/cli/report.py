"""Figures and files of a diagnosis report (matplotlib; the edge of the core)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..diagnosis.selection import Diagnosis
from ..diagnosis.statistics import loading, mounting_of, operating_points
from ..io.outputs import atomic_directory, atomic_output, write_text
from ..model.kinematics import backbone_points
from ..model.measured import tips_in_base

__all__ = ["write_report"]


def write_report(diagnosis: Diagnosis, directory: str | Path) -> list[Path]:
    """summary.txt, diagnosis.json, residuals.png and shapes.png in ``directory``, each written atomically.

    The caller checks beforehand that none of them exists (or that replacing them was asked for).
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(directory)
    if not out.is_dir():                        # a new directory: made whole beside it, then renamed
        with atomic_directory(out) as tmp:
            tmp.mkdir()
            files = _write_files(diagnosis, tmp)
        return [out / f.name for f in files]
    return _write_files(diagnosis, out)


def _write_files(diagnosis: Diagnosis, out: Path) -> list[Path]:
    import matplotlib.pyplot as plt
    written = []
    write_text(out / "summary.txt", diagnosis.summary_text + "\n")
    write_text(out / "diagnosis.json", json.dumps(diagnosis.report, indent=2, allow_nan=False))
    written += [out / "summary.txt", out / "diagnosis.json"]

    d = diagnosis.data
    base, ext = diagnosis.baseline, diagnosis.fit
    n = len(d)
    idx = np.arange(1, n + 1)
    groups, loads = operating_points(d), loading(d)
    fig, axes = plt.subplots(2 if np.isfinite(d.thetas).any() else 1, 1, figsize=(9, 6), squeeze=False)

    def history(ax, values) -> None:
        """Repeat groups joined by a grey bar, and each sample's last tension change: loaded up, unloaded down."""
        repeated = [g for g in np.unique(groups) if np.count_nonzero(groups == g) > 1]
        colours = plt.get_cmap("tab10")
        for k, g in enumerate(repeated):                # the repeats of one input share a ring's colour
            members = np.flatnonzero(groups == g)
            ax.plot(idx[members], values[members], "o", ms=13, fillstyle="none", mew=2, color=colours(k % 10),
                    ls="", zorder=0)
        for sign, marker, label in ((1, "^", "loaded (tensions rose)"), (-1, "v", "unloaded (tensions fell)")):
            sel = loads == sign
            if sel.any():
                ax.plot(idx[sel], values[sel], marker, color="tab:red", ms=7, fillstyle="none", ls="", label=label)
        if repeated:
            ax.plot([], [], "o", ms=13, fillstyle="none", mew=2, color="grey", ls="",
                    label="repeats of one input: one ring colour")

    ax = axes[0, 0]
    if np.isfinite(d.tips).any():
        nominal_error = 1000 * np.linalg.norm(base.tips - d.tips, axis=1)
        ax.plot(idx, nominal_error, "o-", label="nominal model")
        ax.plot(idx, 1000 * np.linalg.norm(ext.tips - d.tips, axis=1), "s-", label=f"extended: {diagnosis.cause}")
        history(ax, nominal_error)
        ax.set_ylabel("tip error [mm]")
    ax.set_title("residuals per sample (extended model fitted to all samples)")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    if axes.shape[0] > 1:
        ax = axes[1, 0]
        m = np.isfinite(d.thetas)
        rms = lambda th: np.degrees(np.sqrt(np.nanmean(np.where(m, th - d.thetas, np.nan) ** 2, axis=1)))  # noqa: E731
        ax.plot(idx, rms(base.theta), "o-", label="nominal model")
        ax.plot(idx, rms(ext.theta), "s-", label=f"extended: {diagnosis.cause}")
        if not np.isfinite(d.tips).any():
            history(ax, rms(base.theta))
        ax.set_ylabel("angle error, RMS [deg]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("sample")
    fig.tight_layout()
    with atomic_output(out / "residuals.png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    written.append(out / "residuals.png")

    params = diagnosis.params
    inputs_params = diagnosis.fit.model                     # the robot of the final model, as fitted
    bb_base = backbone_points(params, base.theta)
    bb_ext = backbone_points(inputs_params, ext.theta)
    mounts = mounting_of(d.orientations)
    fig, (side, top) = plt.subplots(1, 2, figsize=(11, 5))
    for i in range(n):
        side.plot(1000 * bb_base[i, :, 1], 1000 * bb_base[i, :, 2], "-", color="tab:orange", alpha=0.6, lw=1)
        side.plot(1000 * bb_ext[i, :, 1], 1000 * bb_ext[i, :, 2], "-", color="tab:blue", alpha=0.6, lw=1)
        top.plot(1000 * bb_base[i, :, 0], 1000 * bb_base[i, :, 1], "-", color="tab:orange", alpha=0.6, lw=1)
        top.plot(1000 * bb_ext[i, :, 0], 1000 * bb_ext[i, :, 1], "-", color="tab:blue", alpha=0.6, lw=1)
    if np.isfinite(d.tips).any():                     # in base_link, through the final model's measurement frame
        seen = tips_in_base(inputs_params, d.tips)
        side.plot(1000 * seen[:, 1], 1000 * seen[:, 2], "k+", ms=8, label="measured tip")
        top.plot(1000 * seen[:, 0], 1000 * seen[:, 1], "k+", ms=8, label="measured tip")
    side.plot([], [], "-", color="tab:orange", label="nominal model")
    side.plot([], [], "-", color="tab:blue", label=f"extended: {diagnosis.cause}")
    side.set(xlabel="y [mm]", ylabel="z [mm]", title="measured vs predicted, side view (base_link)")
    top.set(xlabel="x [mm]", ylabel="y [mm]", title="top view (base_link)")
    side.legend(loc="best", fontsize=8)
    for a in (side, top):
        a.set_aspect("equal", adjustable="datalim")
        a.grid(True, alpha=0.3)
    fig.suptitle(f"{n} samples ({', '.join(f'{m}: {mounts.count(m)}' for m in dict.fromkeys(mounts))}); "
                 f"cause: {diagnosis.cause}")
    fig.tight_layout()
    with atomic_output(out / "shapes.png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    written.append(out / "shapes.png")
    written.append(_loop_figure(diagnosis, out / "loop.png"))
    return written


def _loop_figure(diagnosis: Diagnosis, path: Path) -> Path:
    """The tip (its most varying coordinate; an angle where no tip is measured) against the most varied
    tension, in sample order: measured, nominal and extended model. A sweep up and down shows a loop where
    the robot's state depends on its history."""
    import matplotlib.pyplot as plt
    d, base, ext = diagnosis.data, diagnosis.baseline, diagnosis.fit
    order = np.arange(len(d)) if d.stamps is None else np.argsort(d.stamps, kind="stable")
    cable = int(np.argmax(np.ptp(d.tensions, axis=0)))
    x = d.tensions[order, cable]
    if np.isfinite(d.tips).any():
        axis = int(np.nanargmax(np.nanmax(d.tips, axis=0) - np.nanmin(d.tips, axis=0)))
        measured, nominal, extended = (1000 * a[order, axis] for a in (d.tips, base.tips, ext.tips))
        label = f"tip {'xyz'[axis]} [mm]"
    else:
        joint = int(np.nanargmax(np.nanmax(d.thetas, axis=0) - np.nanmin(d.thetas, axis=0)))
        measured, nominal, extended = (np.degrees(a[order, joint]) for a in (d.thetas, base.theta, ext.theta))
        label = f"theta_{joint + 1} [deg]"
    if np.isfinite(d.tips).any():                      # the error's most varying coordinate, where a lag shows
        err = d.tips - base.tips
        e_axis = int(np.nanargmax(np.nanmax(err, axis=0) - np.nanmin(err, axis=0)))
        errors = (1000 * err[order, e_axis], 1000 * (d.tips - ext.tips)[order, e_axis])
        e_label = f"measured - model, tip {'xyz'[e_axis]} [mm]"
    else:
        err = d.thetas - base.theta
        e_joint = int(np.nanargmax(np.nanmax(err, axis=0) - np.nanmin(err, axis=0)))
        errors = (np.degrees(err[order, e_joint]), np.degrees((d.thetas - ext.theta)[order, e_joint]))
        e_label = f"measured - model, theta_{e_joint + 1} [deg]"
    fig, (ax, ex) = plt.subplots(1, 2, figsize=(12, 5))
    ax.plot(x, measured, "k+-", lw=0.8, ms=8, label="measured (in sample order)")
    ax.plot(x, nominal, "o:", color="tab:orange", ms=4, label="nominal model")
    ax.plot(x, extended, "s:", color="tab:blue", ms=4, label=f"extended: {diagnosis.cause}")
    ax.set(xlabel=f"tension of cable {cable + 1} [N] (the most varied)", ylabel=label,
           title="against the swept tension")
    ex.plot(x, errors[0], "o-", color="tab:orange", ms=4, lw=0.8, label="nominal model")
    ex.plot(x, errors[1], "s-", color="tab:blue", ms=4, lw=0.8, label=f"extended: {diagnosis.cause}")
    ex.set(xlabel=f"tension of cable {cable + 1} [N]", ylabel=e_label,
           title="the error in sample order: a loop is hysteresis")
    for a in (ax, ex):
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
