"""Figures of the command line (matplotlib; the edge of the core)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.compliance import PretensionSweep
from ..errors import InputError
from ..io.outputs import atomic_output

__all__ = ["stiffness_figure", "shapes_figure", "figure_format", "FIGURE_FORMATS"]

#: The file formats a figure may be written in, by the output name's extension (matplotlib's backends).
FIGURE_FORMATS = ("png", "pdf", "svg", "eps", "ps")


def figure_format(path: str | Path, what: str) -> str:
    """The format of a figure output named ``path``, from its extension; an InputError for another extension
    (the figure was written as PNG whatever its name said)."""
    ext = Path(path).suffix.lower().lstrip(".")
    if ext not in FIGURE_FORMATS:
        raise InputError(f"{what} {path}: name a figure .png, .pdf, .svg, .eps or .ps (the extension sets the "
                         f"format); got {Path(path).suffix or 'no extension'}")
    return ext


def stiffness_figure(sweep: PretensionSweep, path: str | Path, *, title: str = "") -> Path:
    """Principal tip compliances [mm/N] against the added pretension [N], written atomically in the format of
    the name's extension (:func:`figure_format`)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = sweep.feasible
    values = np.array([pc.compliance if pc is not None else np.full(3, np.nan) for pc in sweep.principal])
    rigid = np.array([pc.rigid if pc is not None else np.ones(3, dtype=bool) for pc in sweep.principal])
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i, label in enumerate(("softest direction", "second direction", "stiffest direction")):
        y = np.where(ok & ~rigid[:, i], 1000.0 * values[:, i], np.nan)
        if np.isfinite(y).any():
            ax.plot(sweep.levels, y, "o-", label=label)
    for n, level in enumerate(sweep.levels[~ok]):
        ax.axvline(level, color="grey", ls=":", lw=1, label="infeasible level" if n == 0 else None)
    ax.set_yscale("log")
    ax.set(xlabel="pretension added to every opposing pair [N]", ylabel="tip compliance eigenvalue [mm/N]",
           title=title or "tip compliance at a fixed bending")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best")
    fig.tight_layout()
    out = Path(path)
    fmt = figure_format(out, "figure")
    with atomic_output(out) as tmp:
        fig.savefig(tmp, dpi=110, format=fmt)
    plt.close(fig)
    return out


def shapes_figure(tips: np.ndarray, backbones: np.ndarray, path: str | Path, *, every: int = 20,
                  what: str = "estimates") -> Path:
    """Side (y-z) and top (x-y) views [mm] of the tips (n, 3) [m] and every ``every``-th backbone (n, k, 3) [m],
    written atomically in the format of the name's extension (:func:`figure_format`; its directory made)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    path = Path(path)
    fmt = figure_format(path, "--figure")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, (side, top) = plt.subplots(1, 2, figsize=(10, 5))
    for bb in backbones[::every]:
        side.plot(1000 * bb[:, 1], 1000 * bb[:, 2], "-", color="tab:blue", alpha=0.5, lw=1)
        top.plot(1000 * bb[:, 0], 1000 * bb[:, 1], "-", color="tab:blue", alpha=0.5, lw=1)
    side.plot(1000 * tips[:, 1], 1000 * tips[:, 2], ".", color="tab:red", ms=2, label="tip")
    top.plot(1000 * tips[:, 0], 1000 * tips[:, 1], ".", color="tab:red", ms=2, label="tip")
    side.set(xlabel="y [mm]", ylabel="z [mm]", title="side view (base_link)")
    top.set(xlabel="x [mm]", ylabel="y [mm]", title="top view (base_link)")
    for ax in (side, top):
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
    fig.suptitle(f"{len(tips)} {what} (every {every}th shape drawn)")
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=110, format=fmt)
    plt.close(fig)
    return path
