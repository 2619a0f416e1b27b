"""``snake-statics urdf``: the robot of a parameter file as a URDF, for robot_state_publisher and RViz."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..io.outputs import check_output, write_text
from ..io.urdf import check_robot_name, joint_limits, robot_urdf
from .settings import URDF_LIMITS, command_settings

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> None:
    """The ``urdf`` subcommand."""
    ur = sub.add_parser("urdf", help="the robot of a parameter file as a URDF (links, rolling joints as revolute "
                                     "joint_k with mimic joints, tip)")
    ur.add_argument("--config", required=True, help="robot parameter file")
    ur.add_argument("--output", default=None, help="URDF file to write (default: standard output)")
    ur.add_argument("--name", default="snake_statics", help="the robot's name in the URDF (default snake_statics)")
    ur.add_argument("--force", action="store_true", help="replace an existing --output")


def run(args: argparse.Namespace) -> int:
    check_robot_name(args.name, "--name")
    if args.output is not None:
        check_output(args.output, what="--output", inputs=[args.config], force=args.force)
    elif args.force:
        raise InputError("--force applies to --output (standard output is never replaced)")
    settings = command_settings(args, "urdf", URDF_LIMITS)
    params = settings.robot
    try:
        limits = joint_limits(params, settings.file.node_values)
    except InputError as err:
        raise InputError(f"{settings.file.source}: {err}") from err
    text = robot_urdf(params, args.name, comment=f"{Path(args.config).name} by snake-statics urdf", limits=limits)
    if args.output is None:
        sys.stdout.write(text)
    else:
        write_text(args.output, text)
    return 0
