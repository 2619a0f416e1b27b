"""Command line of the core: ``solve | stiffness | estimate-force | reproduce | replay | diagnose``.

``play`` and ``demo`` need rclpy and live in :mod:`snake_statics_ros.cli`,
which is the ``snake-statics`` command; ``python -m snake_statics_core`` has
every command of the core.

``main(argv) -> int``; only the project's own errors are caught and printed
as ``error: ...`` on stderr with exit status 1 (2 for usage errors).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import re
import sys
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import InputError, NoEquilibriumError, OutputError, SnakeStaticsError
from ..model.geometry import normalize_quaternion
from ..io.config import load_robot_params
from ..io.measured import read_measured_csv
from ..model.kinematics import chain_frames, tip_pose
from ..analysis.compliance import principal_compliance, tip_compliance
from ..io.outputs import check_output, write_text
from ..solvers import DEFAULT_SOLVER, SOLVERS, solve, solve_batch
from ..model.loads import Load, batch_inputs, make_load

__all__ = ["main", "build_parser"]

DEFAULT_STIFFNESS_FIGURE = "out/stiffness.png"


def _floats(text: str, what: str, count: int | None = None) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{what} must be comma-separated numbers, got {text!r}") from None
    if count is not None and len(values) != count:
        raise InputError(f"{what} must have {count} comma-separated values, got {len(values)} in {text!r}")
    return values


def _vector(text: str | None, what: str) -> list[float] | None:
    """Three finite numbers from ``X,Y,Z`` (None stays None)."""
    if text is None:
        return None
    values = _floats(text, what, 3)
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{what} must be 3 finite numbers, got {text!r}")
    return values


def _noise(value: float | None, what: str) -> None:
    if value is not None and not (math.isfinite(value) and value > 0.0):
        raise InputError(f"{what} must be finite and > 0, got {value}")


def build_parser(extra: Callable[[Any], None] | None = None) -> argparse.ArgumentParser:
    """The argument parser of ``snake-statics``; ``extra(subparsers)`` may add commands (play, demo)."""
    parser = argparse.ArgumentParser(
        prog="snake-statics",
        description="Shape and tip pose of a cable-driven rolling-joint snake robot from its cable "
                    "tensions and base orientation, with the links' gravity compensated.")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an unexpected error")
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
    p.add_argument("--tip-force", default=None, metavar="FX,FY,FZ",
                   help="[N] external force on the tip point, in base_link (added to the robot's tip_force)")
    p.add_argument("--tip-moment", default=None, metavar="MX,MY,MZ",
                   help="[N m] external moment on the distal link, in base_link (added to the robot's tip_moment)")
    p.add_argument("--compliance", action="store_true",
                   help="with --input: add the tip compliance columns est_compliance_xx..zz [m/N]")
    p.add_argument("--force", action="store_true", help="replace an existing --output")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    r = sub.add_parser("reproduce", help="print the paper's Tables 1-3 next to ours")
    r.add_argument("--solver", default=DEFAULT_SOLVER, choices=SOLVERS)

    rp = sub.add_parser("replay", help="solve every tension message of a recording offline")
    rp.add_argument("in_bag", help="rosbag2 recording (directory, or a single .mcap/.db3 file)")
    rp.add_argument("--config", required=True, help="robot parameter file")
    rp.add_argument("--out", required=True, help="output recording to write (must not exist)")
    rp.add_argument("--csv", help="also write the estimates as CSV")
    rp.add_argument("--force", action="store_true", help="replace an existing --csv")
    rp.add_argument("--storage", default="mcap", choices=("mcap", "sqlite3"), help="output storage (default mcap)")
    rp.add_argument("--solver", default=DEFAULT_SOLVER, choices=SOLVERS)
    rp.add_argument("--orientation", default=None, help="q_wb used before any base_orientation message")
    rp.add_argument("--max-orientation-age", type=float, default=1.0,
                    help="[s] older orientations are stale (0 = no limit; default 1)")
    rp.add_argument("--no-gravity", action="store_true")
    rp.add_argument("--base-frame", default="base_link")
    rp.add_argument("--tip-sigma", type=float, default=None,
                    help="[m] noise of measured_tip_pose coordinates: estimated_tip_wrench from those messages")
    rp.add_argument("--theta-sigma", type=float, default=None,
                    help="[rad] noise of measured_joint_states angles: estimated_tip_wrench from those messages")
    rp.add_argument("--max-measurement-age", type=float, default=0.1,
                    help="[s] a measurement pairs with the latest solved tensions at most this much older "
                         "(0 = no limit; default 0.1)")
    rp.add_argument("--topics", nargs="*", default=[], metavar="KEY=NAME",
                    help="rename topics, e.g. cable_tensions=/arm/tensions tip_pose=/arm/tip")

    dg = sub.add_parser("diagnose", help="what the model gets wrong on measured data: cause, fit, gain")
    dg.add_argument("data", help="measured-data CSV, or a recording with measured_tip_pose/measured_joint_states")
    dg.add_argument("--config", required=True, help="robot parameter file: the nominal model")
    dg.add_argument("--json", required=True, help="the diagnosis as JSON")
    dg.add_argument("--report", help="directory for a summary, the JSON and figures")
    dg.add_argument("--tip-sigma", type=float, default=None, help="[m] tip noise per coordinate (default: estimated)")
    dg.add_argument("--theta-sigma", type=float, default=None, help="[rad] angle noise (default: estimated)")
    dg.add_argument("--folds", type=int, default=5, help="k of the k-fold cross-validation (default 5)")
    dg.add_argument("--effects", nargs="*", default=None,
                    help="candidate effects (default: all; 'geometry' = the six geometric parameters)")
    dg.add_argument("--write-config", default=None, metavar="OUT.yaml",
                    help="the nominal parameter file with the named causes applied, for every command and the node")
    dg.add_argument("--seed", type=int, default=0, help="seed of the fold assignment")
    dg.add_argument("--solver", default=DEFAULT_SOLVER, choices=SOLVERS)
    dg.add_argument("--force", action="store_true", help="replace an existing --json or --report contents")

    st = sub.add_parser("stiffness", help="tip compliance against pretension at a fixed bending: table and figure")
    st.add_argument("--config", required=True, help="robot parameter file")
    st.add_argument("--tensions", required=True, help="T1,T2,... [N]: the bending to hold")
    st.add_argument("--orientation", default=None, help="base orientation q_wb as qx,qy,qz,qw (default ground)")
    st.add_argument("--no-gravity", action="store_true", help="ignore the links' gravity")
    st.add_argument("--pretension-range", default=None, metavar="A,B",
                    help="[N] pretension added to both cables of every opposing pair, from A to B "
                         "(default 0 to 3 x the largest tension)")
    st.add_argument("--steps", type=int, default=9, help="levels in the range (default 9)")
    st.add_argument("--figure", default=None,
                    help=f"figure to write (default {DEFAULT_STIFFNESS_FIGURE}, its directory made if missing)")
    st.add_argument("--force", action="store_true", help="replace an existing figure")
    st.add_argument("--json", action="store_true", help="print one JSON object instead of the table")

    ef = sub.add_parser("estimate-force", help="the tip force that best explains measured tips and/or angles")
    ef.add_argument("data", help="measured-data CSV (tensions, orientation, tip and/or joint angles)")
    ef.add_argument("--config", required=True, help="robot parameter file")
    ef.add_argument("--output", required=True, help="CSV to write: the input rows plus est_force_*, cov_force_*")
    ef.add_argument("--tip-sigma", type=float, default=None, help="[m] noise of a measured tip coordinate")
    ef.add_argument("--theta-sigma", type=float, default=None, help="[rad] noise of a measured joint angle")
    ef.add_argument("--no-gravity", action="store_true", help="ignore the links' gravity")
    ef.add_argument("--solver", default=DEFAULT_SOLVER, choices=SOLVERS)
    ef.add_argument("--force", action="store_true", help="replace an existing --output")

    if extra is not None:
        extra(sub)
    return parser


def _topic_names(pairs: list[str]):
    from ..io.bag import EXPECTED_TYPES, TopicNames
    from ..app.replay import OUTPUT_TOPICS
    fields = set(TopicNames.__dataclass_fields__)
    values: dict[str, str] = {}
    for pair in pairs:
        key, sep, name = pair.partition("=")
        if not sep or key not in fields or not name:
            raise InputError(f"--topics: expected KEY=NAME with KEY one of {', '.join(sorted(fields))}, got {pair!r}")
        if key in values:
            raise InputError(f"--topics: {key} is renamed twice")
        values[key] = name
    names = TopicNames(**values)
    used: dict[str, str] = {}
    for key in [*EXPECTED_TYPES, *OUTPUT_TOPICS]:
        topic = names.absolute(key)
        if topic in used:
            raise InputError(f"--topics: {key} and {used[topic]} would both be {topic}; every topic needs its own name")
        used[topic] = key
    return names


def _replay(args: argparse.Namespace) -> int:
    from pathlib import Path as _Path
    from ..app.estimator import EstimatorSettings, check_frame_name
    from ..io.bag import terminal_progress
    from ..app.replay import replay
    out = _Path(args.out)
    if out.exists() or out.is_symlink():
        raise OutputError(f"--out {out} exists: choose a new output recording")
    if not out.parent.is_dir():
        raise OutputError(f"--out {out}: the directory {out.parent} does not exist")
    if args.csv:
        check_output(args.csv, what="--csv", inputs=[args.in_bag, args.config, args.out], force=args.force)
    check_frame_name(args.base_frame, "--base-frame")
    _noise(args.tip_sigma, "--tip-sigma")
    _noise(args.theta_sigma, "--theta-sigma")
    topics = _topic_names(args.topics)
    q = (0.0, 0.0, 0.0, 1.0) if args.orientation is None else tuple(_floats(args.orientation, "--orientation", 4))
    settings = EstimatorSettings(solver=args.solver, base_orientation=q, max_orientation_age=args.max_orientation_age,
                                 gravity_compensation=not args.no_gravity, measured_tip_sigma=args.tip_sigma or 0.0,
                                 measured_theta_sigma=args.theta_sigma or 0.0,
                                 max_measurement_age=args.max_measurement_age)
    params = load_robot_params(args.config)
    result = replay(args.in_bag, params, args.out, topics=topics, storage=args.storage, settings=settings,
                    base_frame=args.base_frame, progress=terminal_progress)
    if args.csv:
        _write_replay_csv(args.csv, params, result)
    n_ok = int(np.count_nonzero(result.converged))
    n_tensions = result.counts.get("tensions", 0)
    print(f"{n_ok} of {n_tensions} tension messages estimated; {result.n_written} messages -> {args.out}")
    if result.replaced:
        print(f"  replaced the recording's own {', '.join(result.replaced)} with this replay's")
    for reason, count in sorted(result.rejected.items()):
        print(f"  not used: {count} x {reason}")
    if n_ok == 0:
        raise NoEquilibriumError(f"{args.in_bag}: not one of its {n_tensions} tension messages could be estimated"
                                 + (f" ({sum(result.rejected.values())} rejected)" if result.rejected else ""))
    return 0


def _write_replay_csv(path: str, params, result) -> None:
    from ..io.measured import write_table_csv
    header = (["stamp"] + [f"est_theta_{k + 1}" for k in range(params.n_joints)]
              + ["est_tip_x", "est_tip_y", "est_tip_z", "est_converged", "est_unstable"])
    rows = []
    for i, stamp in enumerate(result.stamps):
        ok = bool(result.converged[i])
        values = ([repr(float(v)) for v in result.theta[i]] + [repr(float(v)) for v in result.tips[i]]
                  if ok else [""] * (params.n_joints + 3))
        rows.append([f"{int(stamp) // 10**9}.{int(stamp) % 10**9:09d}"] + values
                    + [str(ok).lower(), str(bool(result.unstable[i])).lower() if ok else ""])
    write_table_csv(path, header, rows)


def _measured_set(path: str, params):
    from pathlib import Path as _Path
    from ..diagnosis.identification import MeasuredSet
    if _Path(path).suffix.lower() == ".csv":
        data = read_measured_csv(path, n_cables=params.n_cables, n_joints=params.n_joints)
        if data.tip_forces is not None:
            raise InputError(f"{data.source}: diagnose does not model a tip force per row (columns tip_force_x..z); "
                             f"put a constant tip_force in the parameter file instead")
        return MeasuredSet(data.tensions, data.orientations, data.tips, data.thetas)
    from ..app.replay import measured_samples
    tensions, q, tips, thetas, rejected = measured_samples(path, params)
    if not len(tensions):
        raise InputError(f"{path}: no measured_tip_pose or measured_joint_states stamped like a tension message")
    if rejected:
        raise InputError(f"{path}: messages the diagnosis cannot use: "
                         + ", ".join(f"{v} x {k}" for k, v in sorted(rejected.items())))
    return MeasuredSet(tensions, q, tips, thetas)


def _diagnose(args: argparse.Namespace) -> int:
    from ..diagnosis.effects import EFFECTS, expand_effects
    from ..diagnosis.identification import diagnose
    from ..io.config import parameter_file_text, read_parameter_file, robot_params_from_mapping
    params = load_robot_params(args.config)
    effects = expand_effects(args.effects) if args.effects is not None else EFFECTS[1:]
    if not effects:
        raise InputError("--effects: give at least one effect, or leave the option out for all")
    data = _measured_set(args.data, params)
    _noise(args.tip_sigma, "--tip-sigma")
    _noise(args.theta_sigma, "--theta-sigma")
    if args.folds < 2:
        raise InputError(f"--folds must be >= 2, got {args.folds}")
    check_output(args.json, what="--json", inputs=[args.data, args.config], force=args.force)
    if args.write_config:
        check_output(args.write_config, what="--write-config", inputs=[args.data, args.config, args.json],
                     force=args.force)
    if args.report:
        from pathlib import Path as _Path
        report = _Path(args.report)
        if report.exists() and not report.is_dir():
            raise OutputError(f"--report {report} is a file; give a directory")
        for name in ("summary.txt", "diagnosis.json", "residuals.png", "shapes.png"):
            if report.is_dir():
                check_output(report / name, what="--report", inputs=[args.data, args.config], force=args.force)
    result = diagnose(params, data, sigma_tip=args.tip_sigma, sigma_theta=args.theta_sigma, effects=effects,
                      folds=args.folds, seed=args.seed, solver=args.solver)
    doc = result.to_json()
    write_text(args.json, json.dumps(doc, indent=2, allow_nan=False))
    print(doc["summary"])
    if args.write_config:
        node, values = read_parameter_file(args.config)
        changes = result.calibration()
        calibrated = {**values, **changes}
        robot_params_from_mapping(calibrated, f"--write-config {args.write_config}")   # validates like any file
        causes = ", ".join(doc["causes"]) or "none"
        write_text(args.write_config, parameter_file_text(node, calibrated, (
            f"{args.config} calibrated by snake-statics diagnose of {args.data}\n"
            f"causes: {causes}; changed: {', '.join(changes) or 'nothing'}")))
        print(f"calibrated parameters ({causes}) -> {args.write_config}")
    if args.report:
        from .report import write_report
        files = write_report(result, args.report)
        print(f"report: {', '.join(str(f) for f in files)}")
    return 0


def _principal_json(C: np.ndarray) -> dict[str, object]:
    pc = principal_compliance(C)
    return {"compliance": pc.compliance.tolist(), "directions": pc.directions.T.tolist(),
            "stiffness": [None if math.isinf(v) else float(v) for v in pc.stiffness], "rigid": pc.rigid.tolist()}


def _solve_one(args: argparse.Namespace) -> int:
    if args.compliance:
        raise InputError("--compliance applies to --input (the single solve always reports the compliance)")
    params = load_robot_params(args.config)
    tensions = _floats(args.tensions, "--tensions")
    orientation = None if args.orientation is None else \
        normalize_quaternion(_floats(args.orientation, "--orientation", 4), name="--orientation")
    force, moment = _vector(args.tip_force, "--tip-force"), _vector(args.tip_moment, "--tip-moment")
    load = make_load(params, tensions, orientation, gravity=not args.no_gravity, tip_force=force, tip_moment=moment)
    res = solve(params, load, solver=args.solver)
    if not res.converged:
        loads = "" if force is None and moment is None else f" and tip load {force or [0, 0, 0]} N, " \
                                                             f"{moment or [0, 0, 0]} N m"
        raise NoEquilibriumError(f"no equilibrium for tensions {tensions} N{loads}: {res.message}")
    tip, quat = tip_pose(params, res.theta)
    C = tip_compliance(params, load, res.theta)
    out = {"theta": res.theta.tolist(), "tip_position": tip.tolist(), "tip_orientation": quat.tolist(),
           "converged": res.converged, "unstable": res.unstable, "iterations": res.iterations,
           "residual": res.residual, "solver": res.solver, "tip_compliance": C.tolist(),
           "tip_compliance_principal": _principal_json(C)}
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


def _solve_file(args: argparse.Namespace) -> int:
    if not args.output:
        raise InputError("--input needs --output (the CSV to write)")
    for flag, value in (("--orientation", args.orientation), ("--tip-force", args.tip_force),
                        ("--tip-moment", args.tip_moment)):
        if value is not None:
            raise InputError(f"{flag} does not apply to --input: the CSV's columns give it per row")
    check_output(args.output, what="--output", inputs=[args.input, args.config], force=args.force)
    params = load_robot_params(args.config)
    from ..io.measured import EstimatesWriter, iter_measured_csv
    n_rows, n_unstable, failed, source = 0, 0, [], args.input
    chunks = iter_measured_csv(args.input, n_cables=params.n_cables, n_joints=params.n_joints,
                               require_measurement=False)
    first = next(chunks)
    with EstimatesWriter(args.output, first.header, params.n_joints, args.compliance) as writer:
        for data in itertools.chain([first], chunks):           # in chunks: memory stays flat in the rows
            T, gravity = batch_inputs(params, data.tensions, data.orientations, gravity=not args.no_gravity)
            batch = solve_batch(params, T, gravity, solver=args.solver, tip_force=data.tip_forces)
            tips = np.full((len(data), 3), np.nan)
            ok = np.flatnonzero(batch.converged)
            compliance = np.full((len(data), 3, 3), np.nan) if args.compliance else None
            if ok.size:
                frames = chain_frames(params, batch.theta[ok]) if compliance is not None or batch.tips is None \
                    else None
                tips[ok] = batch.tips[ok] if batch.tips is not None else frames.tip     # the solver's own tips
                if compliance is not None:
                    F = None if data.tip_forces is None else data.tip_forces[ok]
                    compliance[ok] = tip_compliance(params, Load(T[ok], gravity[ok], params.mu, F),
                                                    batch.theta[ok], frames=frames)
            writer.write(data, batch.theta, tips, batch.converged, batch.unstable, compliance)
            n_rows += len(data)
            n_unstable += int(np.count_nonzero(batch.unstable & batch.converged))
            failed += [int(data.lines[i]) for i in np.flatnonzero(~batch.converged)]
    print(f"solved {n_rows - len(failed)} of {n_rows} rows with '{args.solver}' -> {args.output}"
          + (f"; {n_unstable} on an unstable equilibrium (est_unstable)" if n_unstable else ""))
    if failed:
        lines = ", ".join(str(v) for v in failed[:10])
        raise NoEquilibriumError(f"{len(failed)} row(s) of {source} have no equilibrium "
                                 f"(line(s) {lines}); their estimate cells are empty")
    return 0


def _stiffness(args: argparse.Namespace) -> int:
    from pathlib import Path as _Path
    from ..analysis.compliance import LevelStatus, pretension_sweep
    from .plots import stiffness_figure
    params = load_robot_params(args.config)
    tensions = np.array(_floats(args.tensions, "--tensions", params.n_cables))
    q = np.array([0.0, 0.0, 0.0, 1.0]) if args.orientation is None else \
        normalize_quaternion(_floats(args.orientation, "--orientation", 4), name="--orientation")
    make_load(params, tensions, q)                              # validates the tensions
    if args.pretension_range is None:
        top = 3.0 * float(tensions.max())
        if top <= 0.0:
            raise InputError("--tensions are all zero: give --pretension-range A,B")
        lo, hi = 0.0, top
    else:
        lo, hi = _floats(args.pretension_range, "--pretension-range", 2)
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
            raise InputError(f"--pretension-range must be A,B with finite A < B [N], got {args.pretension_range!r}")
    if args.steps < 2:
        raise InputError(f"--steps must be >= 2, got {args.steps}")
    figure = _Path(args.figure or DEFAULT_STIFFNESS_FIGURE)
    if args.figure is None:
        figure.parent.mkdir(parents=True, exist_ok=True)
    check_output(figure, what="--figure", inputs=[args.config], force=args.force)
    sweep = pretension_sweep(params, tensions, q, np.linspace(lo, hi, args.steps), gravity=not args.no_gravity)
    stiffness_figure(sweep, figure, title=f"tip compliance at the bending of T = {tensions.tolist()} N")
    if args.json:
        levels = []
        for k, level in enumerate(sweep.levels):
            row: dict[str, object] = {"pretension": float(level), "feasible": bool(sweep.feasible[k]),
                                      "status": sweep.status[k].value}
            if sweep.feasible[k]:
                row.update(tensions=sweep.tensions[k].tolist(), theta=sweep.theta[k].tolist(),
                           tip_position=sweep.tip[k].tolist(), tip_compliance=sweep.compliance[k].tolist(),
                           tip_compliance_principal=_principal_json(sweep.compliance[k]))
            levels.append(row)
        print(json.dumps({"pairs": [[i + 1, j + 1] for i, j in sweep.pairs], "levels": levels,
                          "figure": str(figure)}))
        return 0
    pairs = ", ".join(f"({i + 1}, {j + 1})" for i, j in sweep.pairs)
    print(f"pretension added to both cables of each opposing pair {pairs}; the differentials hold the tip's "
          f"lateral position (x, y) of T = {tensions.tolist()} N{'' if args.no_gravity else ', gravity included'}")
    names = " ".join(f"{'T' + str(j + 1) + ' [N]':>8}" for j in range(params.n_cables))
    print(f"{'added [N]':>9} {names} {'tip x,y,z [mm]':>24}   compliance, softest to stiffest [mm/N]")
    for k, level in enumerate(sweep.levels):
        if not sweep.feasible[k]:
            why = {LevelStatus.NEEDS_PUSH: "holding the bending needs a negative tension (a cable would push)",
                   LevelStatus.NO_EQUILIBRIUM: "no equilibrium for the tensions of this level",
                   LevelStatus.NOT_HELD: "the bending could not be held"}[sweep.status[k]]
            print(f"{level:9.3f}   infeasible: {why}")
            continue
        pc = sweep.principal[k]
        comp = "  ".join("rigid" if r else f"{1000 * v:9.4g}" for v, r in zip(pc.compliance, pc.rigid))
        tens = " ".join(f"{t:8.3f}" for t in sweep.tensions[k])
        tip = ",".join(f"{1000 * v:7.2f}" for v in sweep.tip[k])
        print(f"{level:9.3f} {tens} {tip:>24}   {comp}")
    print(f"figure: {figure}")
    return 0


def _estimate_force(args: argparse.Namespace) -> int:
    from ..analysis.force_estimation import estimate_tip_forces, measured_counts
    from ..io.measured import write_lines_with_cells
    check_output(args.output, what="--output", inputs=[args.data, args.config], force=args.force)
    _noise(args.tip_sigma, "--tip-sigma")
    _noise(args.theta_sigma, "--theta-sigma")
    params = load_robot_params(args.config)
    data = read_measured_csv(args.data, n_cables=params.n_cables, n_joints=params.n_joints)
    if data.tip_forces is not None:
        raise InputError(f"{data.source}: columns tip_force_x..z give the force that estimate-force estimates; "
                         f"remove them")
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
    est = estimate_tip_forces(params, T, gravity, data.tips, data.thetas, sigma_tip=args.tip_sigma,
                              sigma_theta=args.theta_sigma, solver=args.solver)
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
        raise NoEquilibriumError(f"{failed.size} row(s) of {data.source} have no force estimate (no equilibrium "
                                 f"or no fit; line(s) {lines}); their estimate cells are empty")
    return 0


class _Terminated(BaseException):
    """SIGTERM, raised where the process is, so that outputs in progress are removed."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise _Terminated()


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "solve": lambda a: _solve_one(a) if a.tensions is not None else _solve_file(a),
    "replay": lambda a: _replay(a), "diagnose": lambda a: _diagnose(a), "stiffness": lambda a: _stiffness(a),
    "estimate-force": lambda a: _estimate_force(a), "reproduce": lambda a: _reproduce(a),
}


def _reproduce(args: argparse.Namespace) -> int:
    from ..app.reproduce import reproduce_lines
    print("\n".join(reproduce_lines(args.solver)))
    return 0


def run(args: argparse.Namespace, commands: dict[str, Callable[[argparse.Namespace], int]] = COMMANDS) -> int:
    """Run a parsed command: the project's errors, Ctrl-C and SIGTERM become one ``error:`` line.

    Any other exception is a bug: one line too, unless ``--debug`` asks for the traceback.
    """
    import signal
    import threading
    from .allocator import keep_freed_memory
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)
    keep_freed_memory()                        # batched solves reuse their temporaries (allocator.py)
    try:
        return commands[args.command](args)
    except SnakeStaticsError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("error: interrupted; no output was left behind", file=sys.stderr)
        return 130
    except _Terminated:
        print("error: terminated; no output was left behind", file=sys.stderr)
        return 143
    except BrokenPipeError:                             # the reader went away (| head): stop quietly
        try:                                            # nothing left to flush into the closed pipe at exit
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):   # no file descriptor (an embedding, a test's capture)
            pass
        return 141
    except Exception as err:                            # noqa: BLE001 - a bug: one line unless --debug
        if args.debug:
            raise
        print(f"error: internal error ({type(err).__name__}: {' '.join(str(err).split())}); "
              f"run with --debug for the traceback, and please report it", file=sys.stderr)
        return 1


#: Options whose value is a comma-separated list of numbers that may start with a minus sign.
NUMBER_LIST_OPTIONS = ("--tensions", "--orientation", "--tip-force", "--tip-moment", "--pretension-range")
_NUMBER_LIST = re.compile(r"^-[0-9.]")


def number_lists_attached(argv: Sequence[str] | None) -> list[str]:
    """``--orientation -0.3,0,0,0.95`` as ``--orientation=-0.3,0,0,0.95``: argparse would take a value
    that starts with a minus sign for an option (it knows only single negative numbers)."""
    args = list(sys.argv[1:] if argv is None else argv)
    out: list[str] = []
    i = 0
    while i < len(args):
        if args[i] in NUMBER_LIST_OPTIONS and i + 1 < len(args) and _NUMBER_LIST.match(args[i + 1]):
            out.append(f"{args[i]}={args[i + 1]}")
            i += 2
            continue
        out.append(args[i])
        i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line of the core (no ROS commands); returns the exit status.

    ``snake-statics`` itself is :func:`snake_statics_ros.cli.main`, which adds
    ``play`` and ``demo``.
    """
    return run(build_parser().parse_args(number_lists_attached(argv)))


if __name__ == "__main__":
    sys.exit(main())
