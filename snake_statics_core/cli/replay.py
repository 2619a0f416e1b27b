"""``snake-statics replay``: every tension and measurement message of a recording through the estimator, offline."""

from __future__ import annotations

import argparse
from typing import Any


from ..errors import InputError
from ..io.parameters import default
from ..io.outputs import check_apart, check_new_directory, check_output
from .progress import progress
from .args import add_gravity_option, add_noise_options, add_solver_option
from .settings import MODEL, NOISE, RECORDING, SOLVER, command_settings

from ..io.numbers import integer, number

__all__ = ["add_parser", "run", "topic_names", "replay_settings", "check_single"]


def add_parser(sub: Any) -> None:
    """The ``replay`` subcommand."""
    rp = sub.add_parser("replay", help="solve every tension message of a recording offline")
    rp.add_argument("in_bag", nargs="+", metavar="REC",
                    help="rosbag2 recording (directory, or a single .mcap/.db3 file); with --out-dir one or more, "
                         "each a recording or a folder holding recordings")
    rp.add_argument("--config", required=True, help="robot parameter file")
    where = rp.add_mutually_exclusive_group(required=True)
    where.add_argument("--out", help="output recording to write (must not exist); one recording")
    where.add_argument("--out-dir", help="replay every recording into this directory, each output named after its "
                                         "recording (made if missing; recordings whose outputs are there are skipped)")
    rp.add_argument("--csv", help="also write the estimates as CSV (with --out)")
    rp.add_argument("--csv-dir", help="with --out-dir: also each recording's estimates as CSV, NAME.csv here")
    rp.add_argument("--jobs", type=integer, default=None,
                    help="with --out-dir: recordings replayed at once on this machine, one process each (default: "
                         "the number of cores)")
    rp.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="with --out-dir: run the recordings on this Dask cluster (tcp://HOST:PORT), whose workers "
                         "see the same paths")
    rp.add_argument("--summary", default=None, metavar="FILE.csv",
                    help="with --out-dir: one row per recording (counts, rejections by reason, seconds, error)")
    rp.add_argument("--force", action="store_true",
                    help="replace an existing --csv; with --out-dir, replay recordings whose outputs exist again "
                         "and replace them and the --summary")
    rp.add_argument("--storage", default="mcap", choices=("mcap", "sqlite3"), help="output storage (default mcap)")
    add_solver_option(rp)
    rp.add_argument("--orientation", default=None, help="q_wb used before any base_orientation message (default: "
                                                        "the parameter file's base_orientation, else 0,0,0,1)")
    rp.add_argument("--max-orientation-age", type=number, default=None,
                    help=f"[s] older orientations are stale (0 = no limit; default: the parameter file's "
                         f"max_orientation_age, else {default('max_orientation_age'):g})")
    rp.add_argument("--orientation-timeout", default=None, choices=("reject", "hold"),
                    help="tensions whose orientation is stale: reject them or hold the last orientation (default: "
                         "the parameter file's orientation_timeout, else reject)")
    rp.add_argument("--held-orientation-rate", type=number, default=None,
                    help="[rad/s] how fast the base may turn while an orientation is held: its covariance grows by "
                         "(rate x age)^2 (0 = the fastest turn seen between two orientations; default: the "
                         "parameter file's held_orientation_rate, else 0)")
    add_gravity_option(rp)
    rp.add_argument("--base-frame", default=None,
                    help="frame of every output, after the parameter file's frame_prefix (default: the file's "
                         "base_frame, else base_link)")
    add_noise_options(rp, "[m] noise of measured_tip_pose coordinates: estimated_tip_wrench from those messages "
                          "(default: the parameter file's measured_tip_sigma)",
                      "[rad] noise of measured_joint_states angles: estimated_tip_wrench from those messages "
                      "(default: the parameter file's measured_theta_sigma)")
    rp.add_argument("--tension-stddev", type=number, default=None,
                    help=f"[N] per-cable tension noise propagated into tip_pose_with_covariance (default: the "
                         f"parameter file's tension_stddev, else {default('tension_stddev'):g}, the node's)")
    rp.add_argument("--max-measurement-age", type=number, default=None,
                    help=f"[s] a measurement pairs with the latest solved tensions at most this much older "
                         f"(0 = no limit; default: the parameter file's max_measurement_age, else "
                         f"{default('max_measurement_age'):g})")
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


#: The parameter file's keys a replay uses: everything of the estimator's (the node's outputs' rates, QoS and
#: executor have no offline meaning).
USES = SOLVER + MODEL + NOISE + RECORDING + ("tension_stddev", "max_measurement_age", "held_orientation_rate")


def replay_settings(args: argparse.Namespace) -> tuple[Any, Any, Any, str]:
    """The robot, the estimator's settings, the topic names and the outputs' frame of a replay's options and
    parameter file (:func:`~.settings.command_settings`), every one checked (the single replay and a dataset's
    alike)."""
    topics = topic_names(args.topics)
    settings = command_settings(args, "replay", USES)
    return settings.robot, settings.estimator, topics, settings.frame


def run(args: argparse.Namespace) -> int:
    if args.out_dir is not None:
        from .dataset import run_dataset
        return run_dataset(args)
    from ..app.replay import check_estimated, replay_files
    check_single(args)
    in_bag = args.in_bag[0]
    check_new_directory(args.out, what="--out", inputs=[in_bag, args.config])
    check_apart({"--out": args.out, "--csv": args.csv})
    if args.csv:
        check_output(args.csv, what="--csv", inputs=[in_bag, args.config], force=args.force)
    params, settings, topics, frame = replay_settings(args)
    with progress("replay", "msg") as update:
        result = replay_files(in_bag, params, args.out, args.csv, topics=topics, storage=args.storage,
                              settings=settings, base_frame=frame, progress=update)
    n_ok = result.counts.get("estimated", 0)
    n_tensions = result.counts.get("tensions", 0)
    print(f"{n_ok} of {n_tensions} tension messages estimated; {result.n_written} messages -> {args.out}")
    if result.replaced:
        print(f"  replaced the recording's own {', '.join(result.replaced)} with this replay's")
    for reason, count in sorted(result.rejected.items()):
        print(f"  not used: {count} x {reason}")
    check_estimated(result, in_bag)
    return 0


def check_single(args: argparse.Namespace) -> None:
    """The options of one recording into ``--out``: the dataset's options (``--csv-dir``, ``--jobs``,
    ``--scheduler``, ``--summary``) need ``--out-dir``."""
    if len(args.in_bag) > 1:
        raise InputError(f"--out takes one recording, got {len(args.in_bag)}: give --out-dir DIR to replay several "
                         f"(each into DIR, named after it)")
    for flag, value in (("--csv-dir", args.csv_dir), ("--jobs", args.jobs), ("--scheduler", args.scheduler),
                        ("--summary", args.summary)):
        if value is not None:
            raise InputError(f"{flag} is for a dataset replay: give --out-dir DIR instead of --out")
