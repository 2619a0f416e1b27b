"""``snake-statics estimate-force``: the tip force that best explains measured tips and/or angles, per row."""

from __future__ import annotations

import argparse
import itertools
from typing import Any

import numpy as np

from ..errors import IncompleteResult, InputError
from ..io.outputs import check_output
from ..model.loads import batch_inputs
from ..model.measured import tips_in_base
from .args import add_gravity_option, add_noise_options, add_solver_option
from .progress import data_rows, progress
from .settings import MODEL, NOISE, SOLVER, CommandSettings, command_settings, oriented

__all__ = ["add_parser", "run", "FORCE_CHUNK", "READ_CHUNK"]

#: Rows estimated together (the progress bar moves once a chunk).
FORCE_CHUNK = 256
#: Rows read, estimated and written at a time: the memory the command needs does not grow with the file.
READ_CHUNK = 4096


def add_parser(sub: Any) -> None:
    """The ``estimate-force`` subcommand."""
    ef = sub.add_parser("estimate-force", help="the tip force that best explains measured tips and/or angles")
    ef.add_argument("data", help="measured-data CSV (tensions, orientation, tip and/or joint angles)")
    ef.add_argument("--config", required=True, help="robot parameter file")
    ef.add_argument("--output", required=True, help="CSV to write: the input rows plus est_force_*, cov_force_*")
    add_noise_options(ef, "[m] noise of a measured tip coordinate (default: the parameter file's measured_tip_sigma)",
                      "[rad] noise of a measured joint angle (default: the parameter file's measured_theta_sigma)")
    add_gravity_option(ef)
    add_solver_option(ef)
    ef.add_argument("--force", action="store_true", help="replace an existing --output")


def _check_rows(data: Any, settings: CommandSettings) -> None:
    """A chunk's rows: each measures at least 3 values, and the noise of what they measure is given."""
    from ..analysis.force_estimation import measured_counts
    counts = measured_counts(data.tips, data.thetas)
    few = np.flatnonzero(counts < 3)
    if few.size:
        raise InputError(f"{data.source}:{int(data.lines[few[0]])}: the row measures {int(counts[few[0]])} "
                         f"value(s); three force components need at least 3 (the tip, or three angles)")
    if data.tip_measured.any() and settings.sigma_tip is None:
        raise InputError("--tip-sigma: the data measure the tip (tip_x..tip_z); give its noise [m] (or "
                         "measured_tip_sigma in the parameter file)")
    if data.theta_measured.any() and settings.sigma_theta is None:
        raise InputError("--theta-sigma: the data measure joint angles; give their noise [rad] (or "
                         "measured_theta_sigma in the parameter file)")


def run(args: argparse.Namespace) -> int:
    from ..analysis.force_estimation import estimate_tip_forces
    from ..io.measured import iter_measured_csv
    from ..io.writers import ForceEstimatesWriter
    check_output(args.output, what="--output", inputs=[args.data, args.config], force=args.force)
    settings = command_settings(args, "estimate-force", SOLVER + MODEL + NOISE)
    params = settings.robot
    if params.joint_friction > 0.0:
        raise InputError(f"{args.config}: joint_friction {params.joint_friction:g} N m: the force estimate does not "
                         f"model joint friction (a stuck joint carries any force within its band)")
    chunks = iter_measured_csv(args.data, n_cables=params.n_cables, n_joints=params.n_joints,
                               chunk_rows=READ_CHUNK)
    first = next(chunks)
    if first.tip_forces is not None:
        raise InputError(f"{first.source}: columns tip_force_x..z give the force that estimate-force estimates; "
                         f"remove them")
    n_rows, failed, n_failed = 0, [], 0
    spread: list[np.ndarray] = []                  # per converged row: the best and worst standard deviation [N]
    with ForceEstimatesWriter(args.output, first.header) as writer, \
            progress("estimate-force", "row", data_rows(args.data)) as update:
        for data in itertools.chain([first], chunks):    # in chunks: memory stays flat in the rows
            data = oriented(data, settings)
            _check_rows(data, settings)
            T, gravity = batch_inputs(params, data.tensions, data.orientations, gravity=settings.gravity)
            tips = tips_in_base(params, data.tips)    # from the calibrated measurement frame into base_link
            for start in range(0, len(data), FORCE_CHUNK):      # rows are independent: progress once a chunk
                rows = slice(start, start + FORCE_CHUNK)
                est = estimate_tip_forces(params, T[rows], gravity[rows], tips[rows], data.thetas[rows],
                                          sigma_tip=settings.sigma_tip, sigma_theta=settings.sigma_theta,
                                          options=settings.options)
                writer.write(data.rows[rows], est.force, est.covariance, est.chi2, est.dof, est.converged)
                ok = est.converged
                if ok.any():
                    sd = np.sqrt(np.clip(np.linalg.eigvalsh(est.covariance[ok]), 0.0, None))
                    spread.append(sd[:, [0, 2]])
                bad = np.flatnonzero(~ok)
                n_failed += bad.size
                failed += [int(v) for v in data.lines[rows][bad[:max(0, 10 - len(failed))]]]
                n_rows += len(ok)
                update(n_rows)
    print(f"estimated the tip force of {n_rows - n_failed} of {n_rows} rows -> {args.output}")
    if spread:
        sd = np.concatenate(spread)
        print(f"standard deviation, median over rows: best direction {1000 * np.median(sd[:, 0]):.2f} mN, "
              f"worst {1000 * np.median(sd[:, 1]):.3g} mN")
    if n_failed:
        raise IncompleteResult(f"{n_failed} row(s) of {first.source} have no force estimate (no equilibrium "
                               f"or no fit; line(s) {', '.join(map(str, failed))}); their estimate cells are empty")
    return 0
