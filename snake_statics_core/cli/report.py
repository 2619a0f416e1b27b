"""Figures and files of a diagnosis report (matplotlib; the edge of the core)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..diagnosis.selection import Diagnosis
from ..diagnosis.statistics import mounting_of
from ..io.outputs import atomic_directory, atomic_output, write_text
from ..model.kinematics import backbone_points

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
    fig, axes = plt.subplots(2 if np.isfinite(d.thetas).any() else 1, 1, figsize=(9, 6), squeeze=False)
    ax = axes[0, 0]
    if np.isfinite(d.tips).any():
        ax.plot(idx, 1000 * np.linalg.norm(base.tips - d.tips, axis=1), "o-", label="nominal model")
        ax.plot(idx, 1000 * np.linalg.norm(ext.tips - d.tips, axis=1), "s-", label=f"extended: {diagnosis.cause}")
        ax.set_ylabel("tip error [mm]")
    ax.set_title("residuals per sample (extended model fitted to all samples)")
    ax.legend()
    ax.grid(True, alpha=0.3)
    if axes.shape[0] > 1:
        ax = axes[1, 0]
        m = np.isfinite(d.thetas)
        rms = lambda th: np.degrees(np.sqrt(np.nanmean(np.where(m, th - d.thetas, np.nan) ** 2, axis=1)))  # noqa: E731
        ax.plot(idx, rms(base.theta), "o-", label="nominal model")
        ax.plot(idx, rms(ext.theta), "s-", label=f"extended: {diagnosis.cause}")
        ax.set_ylabel("angle error, RMS [deg]")
        ax.grid(True, alpha=0.3)
        ax.legend()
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
    if np.isfinite(d.tips).any():
        side.plot(1000 * d.tips[:, 1], 1000 * d.tips[:, 2], "k+", ms=8, label="measured tip")
        top.plot(1000 * d.tips[:, 0], 1000 * d.tips[:, 1], "k+", ms=8, label="measured tip")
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
    return written
