"""Command line: ``snake-statics solve | reproduce``.

``main(argv) -> int``; only the project's own errors are caught and printed
as ``error: ...`` on stderr with exit status 1 (2 for usage errors).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Sequence

import numpy as np

from .errors import InputError, NoEquilibriumError, SnakeStaticsError
from .geometry import normalize_quaternion
from .io.config import load_robot_params
from .io.measured import read_measured_csv, write_estimates_csv
from .kinematics import tip_pose
from .solvers import DEFAULT_SOLVER, SOLVERS, solve, solve_batch
from .statics import gravity_in_base, make_load

__all__ = ["main", "build_parser"]


def _floats(text: str, what: str, count: int | None = None) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{what} must be comma-separated numbers, got {text!r}") from None
    if count is not None and len(values) != count:
        raise InputError(f"{what} must have {count} comma-separated values, got {len(values)} in {text!r}")
    return values


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``snake-statics``."""
    parser = argparse.ArgumentParser(
        prog="snake-statics",
        description="Shape and tip pose of a cable-driven rolling-joint snake robot from its cable "
                    "tensions and base orientation, with the links' gravity compensated.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("solve", help="solve one tension set, or every row of a CSV")
    p.add_argument("--config", required=True, help="robot parameter file (ROS 2 parameter YAML)")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--tensions", help="T1,T2,... [N], one per cable in cable order")
    src.add_argument("--input", help="measured-data CSV; every row is solved (needs --output)")
    p.add_argument("--output", help="CSV to write: the input rows plus est_theta_*, est_tip_*")
    p.add_argument("--orientation", default=None,
                   help="base orientation q_wb as qx,qy,qz,qw (default 0,0,0,1: ground-mounted)")
    p.add_argument("--no-gravity", action="store_true", help="ignore the links' gravity (the paper's Est.*)")
    p.add_argument("--solver", default=DEFAULT_SOLVER, choices=SOLVERS,
                   help=f"equilibrium solver (default {DEFAULT_SOLVER}; gauss_seidel = the paper's)")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    r = sub.add_parser("reproduce", help="print the paper's Tables 1-3 next to ours")
    r.add_argument("--solver", default=DEFAULT_SOLVER, choices=SOLVERS)
    return parser


def _solve_one(args: argparse.Namespace) -> int:
    params = load_robot_params(args.config)
    tensions = _floats(args.tensions, "--tensions")
    orientation = None if args.orientation is None else \
        normalize_quaternion(_floats(args.orientation, "--orientation", 4), name="--orientation")
    load = make_load(params, tensions, orientation, gravity=not args.no_gravity)
    res = solve(params, load, solver=args.solver)
    if not res.converged:
        raise NoEquilibriumError(f"no equilibrium for tensions {tensions} N: {res.message}")
    tip, quat = tip_pose(params, res.theta)
    out = {"theta": res.theta.tolist(), "tip_position": tip.tolist(), "tip_orientation": quat.tolist(),
           "converged": res.converged, "iterations": res.iterations, "residual": res.residual,
           "solver": res.solver}
    if args.json:
        print(json.dumps(out))
    else:
        print(f"solver {res.solver}: converged in {res.iterations} iterations (residual {res.residual:.2e} N m)")
        print("theta [deg]: " + ", ".join(f"{v:.4f}" for v in np.degrees(res.theta)))
        print("tip [mm]:    " + ", ".join(f"{1000 * v:.4f}" for v in tip))
        print("tip q (x, y, z, w): " + ", ".join(f"{v:.6f}" for v in quat))
    return 0


def _solve_file(args: argparse.Namespace) -> int:
    if not args.output:
        raise InputError("--input needs --output (the CSV to write)")
    if args.orientation is not None:
        raise InputError("--orientation does not apply to --input: the CSV's qx..qw columns give it")
    params = load_robot_params(args.config)
    data = read_measured_csv(args.input, n_cables=params.n_cables, n_joints=params.n_joints,
                             require_measurement=False)
    gravity = gravity_in_base(data.orientations, params.gravity)
    if args.no_gravity:
        gravity = np.zeros_like(gravity)
    batch = solve_batch(params, data.tensions, gravity, solver=args.solver)
    tips, _ = tip_pose(params, batch.theta)
    write_estimates_csv(args.output, data, batch.theta, tips, batch.converged)
    failed = np.flatnonzero(~batch.converged)
    print(f"solved {len(data) - failed.size} of {len(data)} rows with '{batch.solver}' -> {args.output}")
    if failed.size:
        lines = ", ".join(str(int(data.lines[i])) for i in failed[:10])
        raise NoEquilibriumError(f"{failed.size} row(s) of {data.source} have no equilibrium "
                                 f"(line(s) {lines}); their estimate cells are empty")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        if args.command == "solve":
            return _solve_one(args) if args.tensions is not None else _solve_file(args)
        from .reproduce import reproduce_lines
        print("\n".join(reproduce_lines(args.solver)))
        return 0
    except SnakeStaticsError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
