"""``snake-statics diagnose``: what the nominal model gets wrong on measured data, its cause and the gain."""

from __future__ import annotations

import argparse
import contextlib
import json
from pathlib import Path
from typing import Any

from ..errors import InputError, OutputError
from ..io.outputs import check_apart, check_new_directory, check_output, write_text
from .args import add_gravity_option, add_noise_options, add_solver_option, check_cluster_options
from .progress import progress
from .settings import MODEL, NOISE, RECORDING, SOLVER, URDF_LIMITS, command_settings, oriented

from ..io.numbers import integer, number

__all__ = ["add_parser", "run", "REPORT_FILES"]

#: The files a report directory holds (cli/report.py writes them).
REPORT_FILES = ("summary.txt", "diagnosis.json", "residuals.png", "shapes.png", "loop.png")


def add_parser(sub: Any) -> None:
    """The ``diagnose`` subcommand."""
    dg = sub.add_parser("diagnose", help="what the model gets wrong on measured data: cause, fit, gain")
    dg.add_argument("data", help="measured-data CSV, or a recording with measured_tip_pose/measured_joint_states")
    dg.add_argument("--config", required=True, help="robot parameter file: the nominal model")
    dg.add_argument("--json", required=True, help="the diagnosis as JSON")
    dg.add_argument("--report", help="directory for a summary, the JSON and figures")
    add_noise_options(dg, "[m] tip noise per coordinate (default: the parameter file's measured_tip_sigma, else "
                          "estimated)",
                      "[rad] angle noise (default: the parameter file's measured_theta_sigma, else estimated)")
    dg.add_argument("--folds", type=integer, default=None,
                    help="k of the k-fold cross-validation, at most the number of samples (default 5, or the "
                         "number of samples where there are fewer)")
    dg.add_argument("--effects", nargs="*", default=None,
                    help="candidate effects (default: all; 'geometry' = the six geometric parameters)")
    dg.add_argument("--write-config", default=None, metavar="OUT.yaml",
                    help="the nominal parameter file with the named causes applied, for every command and the node; "
                         "its URDF is written beside it (OUT.urdf)")
    dg.add_argument("--keep-outliers", action="store_true",
                    help="keep every sample (by default a sample whose residual under the final model is improbable "
                         "at 1 %% after a correction for the number of samples is excluded and named)")
    dg.add_argument("--seed", type=integer, default=0, help="seed of the fold assignment")
    add_solver_option(dg)
    add_gravity_option(dg)
    dg.add_argument("--force", action="store_true", help="replace an existing --json or --report contents")
    dg.add_argument("--jobs", type=integer, default=None,
                    help="fit the candidates of each step in parallel on this many local processes (the same JSON "
                         "as one job)")
    dg.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="fit the candidates of each step on this Dask cluster (tcp://HOST:PORT)")


def run(args: argparse.Namespace) -> int:
    from ..diagnosis.effects import EFFECTS, expand_effects
    from ..diagnosis.selection import diagnose, in_turn
    from ..app.calibration import calibrated_parameter_file, calibrated_params
    from ..io.config import parameter_text_values
    from ..io.urdf import joint_limits, robot_urdf
    from ..app.measured import is_recording, measured_set
    recording = is_recording(args.data)
    settings = command_settings(args, "diagnose", SOLVER + MODEL + NOISE + (RECORDING if recording else ()) +
                                (URDF_LIMITS if args.write_config else ()))
    params = settings.robot
    effects = expand_effects(args.effects) if args.effects is not None else EFFECTS[1:]
    if not effects:
        raise InputError("--effects: give at least one effect, or leave the option out for all")
    data = measured_set(args.data, params, settings.estimator, frame=settings.frame)
    if not recording:
        data = oriented(data, settings)
    if args.folds is not None and not 2 <= args.folds <= max(len(data), 2):   # (1 sample: the diagnosis says so)
        raise InputError(f"--folds must be from 2 to the number of samples ({len(data)}), got {args.folds}")
    report_files = {f"--report {name}": None if not args.report else Path(args.report) / name for name in REPORT_FILES}
    urdf_out = None if not args.write_config else Path(args.write_config).with_suffix(".urdf")
    check_apart({"--json": args.json, "--write-config": args.write_config, "--write-config's URDF": urdf_out,
                 **report_files})
    check_output(args.json, what="--json", inputs=[args.data, args.config], force=args.force)
    if args.write_config:
        check_output(args.write_config, what="--write-config", inputs=[args.data, args.config], force=args.force)
        check_output(urdf_out, what="--write-config's URDF", inputs=[args.data, args.config], force=args.force)
    if args.report:
        report = Path(args.report)
        if report.exists() and not report.is_dir():
            raise OutputError(f"--report {report} is a file; give a directory")
        if not report.is_dir():                      # made when written: a new directory, not in an input
            check_new_directory(report, what="--report", inputs=[args.data, args.config])
        for name in REPORT_FILES:
            if report.is_dir():
                check_output(report / name, what="--report", inputs=[args.data, args.config], force=args.force)
    with contextlib.ExitStack() as stack:
        run_fits = in_turn
        if args.jobs is not None or args.scheduler is not None:
            from ..parallel import Engine
            from .allocator import keep_freed_memory
            check_cluster_options(args.jobs, args.scheduler, "fits")
            run_fits = stack.enter_context(Engine(jobs=args.jobs, scheduler=args.scheduler, setup=keep_freed_memory,
                                                  quiet=not getattr(args, "debug", False))).map_calls
        update = stack.enter_context(progress("diagnose", "fit"))
        result = diagnose(params, data, sigma_tip=settings.sigma_tip, sigma_theta=settings.sigma_theta,
                          effects=effects, folds=5 if args.folds is None else args.folds, seed=args.seed,
                          options=settings.options, gravity=settings.gravity, keep_outliers=args.keep_outliers,
                          progress=update, run_fits=run_fits)
    doc = result.to_json()
    write_text(args.json, json.dumps(doc, indent=2, allow_nan=False))
    print(doc["summary"])
    if args.write_config:
        text = calibrated_parameter_file(args.config, args.data, result, what=f"--write-config {args.write_config}")
        write_text(args.write_config, text)
        calibrated = calibrated_params(text, args.write_config)
        write_text(urdf_out, robot_urdf(calibrated, comment=f"{Path(args.write_config).name} by snake-statics diagnose",
                                        limits=joint_limits(calibrated, parameter_text_values(text))))
        print(f"calibrated parameters ({', '.join(result.causes) or 'none'}) -> {args.write_config}, {urdf_out}")
    if args.report:
        from .report import write_report
        files = write_report(result, args.report)
        print(f"report: {', '.join(str(f) for f in files)}")
    return 0
