"""``snake-statics replay``: every tension and measurement message of a recording through the estimator, offline."""

from __future__ import annotations

import argparse
import contextlib
from typing import Any


from ..errors import InputError, NoEquilibriumError
from ..io.config import load_robot_and_settings
from ..io.parameters import default
from ..model.limits import NOISE_TENSION, check_range
from ..io.measured import StampedEstimatesWriter
from ..io.outputs import check_apart, check_new_directory, check_output
from .progress import progress
from .args import add_noise_options, add_solver_option, check_noise_options, floats

from ..io.numbers import integer, number

__all__ = ["add_parser", "run", "topic_names"]


def add_parser(sub: Any) -> None:
    """The ``replay`` subcommand."""
    rp = sub.add_parser("replay", help="solve every tension message of a recording offline")
    rp.add_argument("in_bag", help="rosbag2 recording (directory, or a single .mcap/.db3 file)")
    rp.add_argument("--config", required=True, help="robot parameter file")
    rp.add_argument("--out", required=True, help="output recording to write (must not exist)")
    rp.add_argument("--csv", help="also write the estimates as CSV")
    rp.add_argument("--force", action="store_true", help="replace an existing --csv")
    rp.add_argument("--storage", default="mcap", choices=("mcap", "sqlite3"), help="output storage (default mcap)")
    add_solver_option(rp)
    rp.add_argument("--orientation", default=None, help="q_wb used before any base_orientation message")
    rp.add_argument("--max-orientation-age", type=number, default=1.0,
                    help="[s] older orientations are stale (0 = no limit; default 1)")
    rp.add_argument("--orientation-timeout", default="reject", choices=("reject", "hold"),
                    help="tensions whose orientation is stale: reject them (default) or hold the last orientation")
    rp.add_argument("--no-gravity", action="store_true")
    rp.add_argument("--base-frame", default="base_link")
    add_noise_options(rp, "[m] noise of measured_tip_pose coordinates: estimated_tip_wrench from those messages",
                      "[rad] noise of measured_joint_states angles: estimated_tip_wrench from those messages")
    rp.add_argument("--tension-stddev", type=number, default=default("tension_stddev"),
                    help=f"[N] per-cable tension noise propagated into tip_pose_with_covariance (default "
                         f"{default('tension_stddev'):g}, the node's)")
    rp.add_argument("--max-measurement-age", type=number, default=0.1,
                    help="[s] a measurement pairs with the latest solved tensions at most this much older "
                         "(0 = no limit; default 0.1)")
    rp.add_argument("--topics", nargs="*", default=[], metavar="KEY=NAME",
                    help="rename topics, e.g. cable_tensions=/arm/tensions tip_pose=/arm/tip")


def topic_names(pairs: list[str]):
    from ..io.bag import EXPECTED_TYPES, TopicNames, check_topic_name
    from ..app.replay import OUTPUT_TOPICS
    fields = set(TopicNames.__dataclass_fields__)
    values: dict[str, str] = {}
    for pair in pairs:
        key, sep, name = pair.partition("=")
        if not sep or key not in fields or not name:
            raise InputError(f"--topics: expected KEY=NAME with KEY one of {', '.join(sorted(fields))}, got {pair!r}")
        if key in values:
            raise InputError(f"--topics: {key} is renamed twice")
        values[key] = check_topic_name(name, f"--topics {key}")
    names = TopicNames(**values)
    used: dict[str, str] = {}
    for key in [*EXPECTED_TYPES, *OUTPUT_TOPICS]:
        topic = names.absolute(key)
        if topic in used:
            raise InputError(f"--topics: {key} and {used[topic]} would both be {topic}; every topic needs its own name")
        used[topic] = key
    return names


def run(args: argparse.Namespace) -> int:
    from ..app.estimator import EstimatorSettings, check_frame_name
    from ..app.replay import replay
    check_new_directory(args.out, what="--out", inputs=[args.in_bag, args.config])
    check_apart({"--out": args.out, "--csv": args.csv})
    if args.csv:
        check_output(args.csv, what="--csv", inputs=[args.in_bag, args.config], force=args.force)
    check_frame_name(args.base_frame, "--base-frame")
    check_noise_options(args)
    check_range("--tension-stddev", args.tension_stddev, NOISE_TENSION, "N")
    topics = topic_names(args.topics)
    q = (0.0, 0.0, 0.0, 1.0) if args.orientation is None else tuple(floats(args.orientation, "--orientation", 4))
    params, from_file = load_robot_and_settings(args.config)
    settings = EstimatorSettings(solver=args.solver, base_orientation=q, max_orientation_age=args.max_orientation_age,
                                 orientation_timeout=args.orientation_timeout,
                                 gravity_compensation=not args.no_gravity, measured_tip_sigma=args.tip_sigma or 0.0,
                                 measured_theta_sigma=args.theta_sigma or 0.0,
                                 max_measurement_age=args.max_measurement_age, tension_stddev=args.tension_stddev,
                                 **from_file)
    with progress("replay", "msg") as update, contextlib.ExitStack() as stack:
        csv = stack.enter_context(StampedEstimatesWriter(args.csv, params.n_joints)) if args.csv else None
        on_rows = None if csv is None else (lambda batch, orientations: csv.write(
            batch.stamps, batch.theta, batch.tip_position, batch.converged, batch.unstable))
        result = replay(args.in_bag, params, args.out, topics=topics, storage=args.storage, settings=settings,
                        base_frame=args.base_frame, progress=update, keep_rows=False, on_rows=on_rows)
    n_ok = result.counts.get("estimated", 0)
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
