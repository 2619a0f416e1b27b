"""``snake-statics estimate-force``: the tip force that best explains measured tips and/or angles, per row."""

from __future__ import annotations

import argparse
from dataclasses import fields
from typing import Any

import numpy as np

from ..errors import IncompleteResult, InputError, NoEquilibriumError
from ..io.config import load_robot_params
from ..io.outputs import check_output
from ..model.loads import batch_inputs
from ..model.measured import tips_in_base
from ..solvers import SolverOptions
from .args import add_noise_options, add_solver_option, check_noise_options
from .progress import progress

__all__ = ["add_parser", "run", "FORCE_CHUNK"]

#: Rows estimated together (the progress bar moves once a chunk).
FORCE_CHUNK = 256


def add_parser(sub: Any) -> None:
    """The ``estimate-force`` subcommand."""
    ef = sub.add_parser("estimate-force", help="the tip force that best explains measured tips and/or angles")
    ef.add_argument("data", help="measured-data CSV (tensions, orientation, tip and/or joint angles)")
    ef.add_argument("--config", required=True, help="robot parameter file")
    ef.add_argument("--output", required=True, help="CSV to write: the input rows plus est_force_*, cov_force_*")
    add_noise_options(ef, "[m] noise of a measured tip coordinate", "[rad] noise of a measured joint angle")
    ef.add_argument("--no-gravity", action="store_true", help="ignore the links' gravity")
    add_solver_option(ef)
    ef.add_argument("--force", action="store_true", help="replace an existing --output")


def run(args: argparse.Namespace) -> int:
    from ..analysis.force_estimation import ForceEstimates, estimate_tip_forces, measured_counts
    from ..io.measured import read_measured_csv, write_lines_with_cells
    check_output(args.output, what="--output", inputs=[args.data, args.config], force=args.force)
    check_noise_options(args)
    params = load_robot_params(args.config)
    data = read_measured_csv(args.data, n_cables=params.n_cables, n_joints=params.n_joints)
    if data.tip_forces is not None:
        raise InputError(f"{data.source}: columns tip_force_x..z give the force that estimate-force estimates; "
                         f"remove them")
    if params.joint_friction > 0.0:
        raise InputError(f"{args.config}: joint_friction {params.joint_friction:g} N m: the force estimate does not "
                         f"model joint friction (a stuck joint carries any force within its band)")
    counts = measured_counts(data.tips, data.thetas)
    few = np.flatnonzero(counts < 3)
    if few.size:
        raise InputError(f"{data.source}:{int(data.lines[few[0]])}: the row measures {int(counts[few[0]])} "
                         f"value(s); three force components need at least 3 (the tip, or three angles)")
    if data.tip_measured.any() and args.tip_sigma is None:
        raise InputError("--tip-sigma: the data measure the tip (tip_x..tip_z); give its noise [m]")
    if data.theta_measured.any() and args.theta_sigma is None:
        raise InputError("--theta-sigma: the data measure joint angles; give their noise [rad]")
    T, gravity = batch_inputs(params, data.tensions, data.orientations, gravity=not args.no_gravity)
    tips = tips_in_base(params, data.tips)            # from the calibrated measurement frame into base_link
    parts = []
    with progress("estimate-force", "row", len(data)) as update:     # rows are independent: chunks show progress
        for start in range(0, len(data), FORCE_CHUNK):
            rows = slice(start, start + FORCE_CHUNK)
            parts.append(estimate_tip_forces(params, T[rows], gravity[rows], tips[rows], data.thetas[rows],
                                             sigma_tip=args.tip_sigma, sigma_theta=args.theta_sigma,
                                             options=SolverOptions(solver=args.solver)))
            update(min(start + FORCE_CHUNK, len(data)))
    est = ForceEstimates(*(np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(ForceEstimates)))
    columns = ["est_force_x", "est_force_y", "est_force_z", "cov_force_xx", "cov_force_xy", "cov_force_xz",
               "cov_force_yy", "cov_force_yz", "cov_force_zz", "est_force_chi2", "est_force_dof",
               "est_force_converged"]
    upper = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
    rows = []
    for i in range(len(data)):
        if est.converged[i]:
            cells = ([repr(float(v)) for v in est.force[i]] + [repr(float(est.covariance[i][a, b])) for a, b in upper]
                     + [repr(float(est.chi2[i])), str(int(est.dof[i])), "true"])
        else:
            cells = [""] * 11 + ["false"]
        rows.append(cells)
    write_lines_with_cells(args.output, data.header, columns, data, rows)
    ok = est.converged
    print(f"estimated the tip force of {int(ok.sum())} of {len(data)} rows -> {args.output}")
    if ok.any():
        sd = np.sqrt(np.clip(np.linalg.eigvalsh(est.covariance[ok]), 0.0, None))
        print(f"standard deviation, median over rows: best direction {1000 * np.median(sd[:, 0]):.2f} mN, "
              f"worst {1000 * np.median(sd[:, 2]):.3g} mN")
    failed = np.flatnonzero(~ok)
    if failed.size:
        lines = ", ".join(str(int(data.lines[i])) for i in failed[:10])
        raise IncompleteResult(f"{failed.size} row(s) of {data.source} have no force estimate (no equilibrium "
                                 f"or no fit; line(s) {lines}); their estimate cells are empty")
    return 0
