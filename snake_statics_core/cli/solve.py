"""``snake-statics solve``: one tension set, or every row of a CSV (batched, in chunks)."""

from __future__ import annotations

import argparse
import itertools
import json
import math
from typing import Any

import numpy as np

from ..analysis.compliance import principal_compliance, tip_compliance
from ..errors import IncompleteResult, InputError, NoEquilibriumError
from ..io.outputs import check_output
from ..model.kinematics import tip_pose
from ..model.loads import make_load
from ..solvers import DEFAULT_SOLVER, batch_rows, solve
from .args import add_gravity_option, add_solver_option, floats, vector
from .progress import data_rows, progress
from .settings import MODEL, SOLVER, command_settings, oriented

__all__ = ["add_parser", "run", "principal_json"]


def add_parser(sub: Any) -> None:
    """The ``solve`` subcommand."""
    p = sub.add_parser("solve", help="solve one tension set, or every row of a CSV")
    p.add_argument("--config", required=True, help="robot parameter file (ROS 2 parameter YAML)")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--tensions", help="T1,T2,... [N], one per cable in cable order")
    src.add_argument("--input", help="measured-data CSV; every row is solved (needs --output)")
    p.add_argument("--output", help="CSV to write: the input rows plus est_theta_*, est_tip_*")
    p.add_argument("--orientation", default=None,
                   help="base orientation q_wb as qx,qy,qz,qw (default: the parameter file's base_orientation, "
                        "else 0,0,0,1: ground-mounted)")
    add_gravity_option(p)
    add_solver_option(p, f"equilibrium solver (default: the parameter file's solver, else {DEFAULT_SOLVER}; "
                         f"gauss_seidel = the paper's)")
    p.add_argument("--tip-force", default=None, metavar="FX,FY,FZ",
                   help="[N] external force on the tip point, in base_link (added to the robot's tip_force)")
    p.add_argument("--tip-moment", default=None, metavar="MX,MY,MZ",
                   help="[N m] external moment on the distal link, in base_link (added to the robot's tip_moment)")
    p.add_argument("--compliance", action="store_true",
                   help="with --input: add the tip compliance columns est_compliance_xx..zz [m/N]")
    p.add_argument("--force", action="store_true", help="replace an existing --output")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    return _solve_one(args) if args.tensions is not None else _solve_file(args)


def principal_json(C: np.ndarray) -> dict[str, object]:
    pc = principal_compliance(C)
    return {"compliance": pc.compliance.tolist(), "directions": pc.directions.T.tolist(),
            "stiffness": [None if math.isinf(v) else float(v) for v in pc.stiffness], "rigid": pc.rigid.tolist()}


def _solve_one(args: argparse.Namespace) -> int:
    if args.compliance:
        raise InputError("--compliance applies to --input (the single solve always reports the compliance)")
    if args.output is not None:
        raise InputError("--output applies to --input (a single solve is printed)")
    if args.force:
        raise InputError("--force applies to --output (with --input)")
    settings = command_settings(args, "solve", SOLVER + MODEL)
    params = settings.robot
    tensions = floats(args.tensions, "--tensions")
    force, moment = vector(args.tip_force, "--tip-force"), vector(args.tip_moment, "--tip-moment")
    load = make_load(params, tensions, settings.base_orientation, gravity=settings.gravity, tip_force=force,
                     tip_moment=moment)
    res = solve(params, load, settings.options)
    if not res.converged:
        loads = "" if force is None and moment is None else f" and tip load {force or [0, 0, 0]} N, " \
                                                             f"{moment or [0, 0, 0]} N m"
        raise NoEquilibriumError(f"no equilibrium for tensions {tensions} N{loads}: {res.message}")
    tip, quat = tip_pose(params, res.theta) if res.shape is None else (res.shape[0][-1], res.shape[1][-1])
    C = tip_compliance(params, load, res.theta, terms=res.terms)
    out = {"theta": res.theta.tolist(), "tip_position": tip.tolist(), "tip_orientation": quat.tolist(),
           "converged": res.converged, "unstable": res.unstable, "iterations": res.iterations,
           "residual": res.residual, "solver": res.solver, "tip_compliance": C.tolist(),
           "tip_compliance_principal": principal_json(C)}
    if args.json:
        print(json.dumps(out))
    else:
        print(f"solver {res.solver}: converged in {res.iterations} iterations (residual {res.residual:.2e} N m)"
              + ("; UNSTABLE equilibrium: the real robot would not rest there" if res.unstable else ""))
        print("theta [deg]: " + ", ".join(f"{v:.4f}" for v in np.degrees(res.theta)))
        print("tip [mm]:    " + ", ".join(f"{1000 * v:.4f}" for v in tip))
        print("tip q (x, y, z, w): " + ", ".join(f"{v:.6f}" for v in quat))
        pc = principal_compliance(C)
        print("tip compliance [mm/N], principal: " + ", ".join(
            "rigid" if r else f"{1000 * v:.4g}" for v, r in zip(pc.compliance, pc.rigid)))
    return 0


def _check_in_order(data, last: float, source: str) -> tuple[float, np.ndarray | None]:
    """With joint friction the rows are one history: their stamps (where given) must not go back. Returns the
    last stamp and which rows repeat the stamp of the row before (one instant: not a new step)."""
    if data.stamps is None:
        return last, None
    stamps = np.concatenate([[last], data.stamps])
    step = np.diff(stamps)
    back = np.flatnonzero(step < 0)
    if back.size:
        raise InputError(f"{source}:{int(data.lines[back[0]])}: with joint_friction the rows are one history in time "
                         f"order, and this stamp goes back; sort the rows by stamp")
    return float(stamps[-1]), step == 0


def _solve_file(args: argparse.Namespace) -> int:
    if not args.output:
        raise InputError("--input needs --output (the CSV to write)")
    if args.json:
        raise InputError("--json applies to --tensions (a file's solves go to --output)")
    for flag, value in (("--orientation", args.orientation), ("--tip-force", args.tip_force),
                        ("--tip-moment", args.tip_moment)):
        if value is not None:
            raise InputError(f"{flag} does not apply to --input: the CSV's columns give it per row")
    check_output(args.output, what="--output", inputs=[args.input, args.config], force=args.force)
    settings = command_settings(args, "solve --input", SOLVER + MODEL)
    params, options = settings.robot, settings.options
    from ..app.rows import solve_rows
    from ..io.measured import iter_measured_csv
    from ..io.writers import EstimatesWriter
    n_rows, n_unstable, without, failed, source = 0, 0, [], [], args.input   # no equilibrium, the solver failed
    chunks = iter_measured_csv(args.input, n_cables=params.n_cables, n_joints=params.n_joints,
                               require_measurement=False, chunk_rows=batch_rows(params.n_joints))   # (one batch each)
    first = next(chunks)
    total = data_rows(args.input)
    with EstimatesWriter(args.output, first.header, params.n_joints, args.compliance) as writer, \
            progress("solve", "row", total) as update:
        state, last_stamp = None, -math.inf
        for data in itertools.chain([first], chunks):           # in chunks: memory stays flat in the rows
            data, repeats = oriented(data, settings), None
            if params.joint_friction > 0.0:                  # the rows are one history, in time order
                last_stamp, repeats = _check_in_order(data, last_stamp, source)
            solved = solve_rows(params, data, options, gravity=settings.gravity, compliance=args.compliance,
                                state=state, repeats=repeats)
            batch, tips, compliance, state = solved.result, solved.tips, solved.compliance, solved.state
            writer.write(data, batch.theta, tips, batch.converged, batch.unstable, compliance)
            n_rows += len(data)
            update(n_rows)
            n_unstable += int(np.count_nonzero(batch.unstable & batch.converged))
            without += [int(data.lines[i]) for i in np.flatnonzero(~batch.converged & ~batch.failed)]
            failed += [int(data.lines[i]) for i in np.flatnonzero(batch.failed)]
    print(f"solved {n_rows - len(without) - len(failed)} of {n_rows} rows with '{options.solver}' -> {args.output}"
          + (f"; {n_unstable} on an unstable equilibrium (est_unstable)" if n_unstable else ""))
    if without or failed:
        said = [f"{len(rows)} row(s) of {source} {what} (line(s) {', '.join(str(v) for v in rows[:10])})"
                for rows, what in ((without, "have no equilibrium"), (failed, "where the solver failed")) if rows]
        raise IncompleteResult("; ".join(said) + "; their estimate cells are empty")
    return 0
