"""``snake-statics``: the core's commands plus ``play`` and ``demo``, which need rclpy.

The dispatch lives here, in the package that may import both the core and
rclpy; the core's own command line (``python -m snake_statics_core``) has
every command but these two.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, Sequence

from snake_statics_core.cli.parser import COMMANDS, build_parser, number_lists_attached, run
from snake_statics_core.errors import InputError

from snake_statics_core.io.numbers import integer, number

__all__ = ["main", "DEFAULT_DEMO_FIGURE"]

#: The demo's figure unless --figure names another (its directory is made; the file is rewritten on every run).
DEFAULT_DEMO_FIGURE = "out/demo_shapes.png"


def _add_ros_commands(sub: Any) -> None:
    pl = sub.add_parser("play", help="publish a recording into the ROS graph at its recorded pace")
    pl.add_argument("bag")
    pl.add_argument("--rate", type=number, default=1.0,
                    help="playback speed factor, at least 1e-6; inf = as fast as possible (default 1)")
    pl.add_argument("--clock", action="store_true", help="publish /clock with the recording time")
    pl.add_argument("--topics", nargs="*", default=None, help="only these topics (absolute names)")
    pl.add_argument("--wait", type=number, default=2.0,
                    help="[s] wait up to this long for a subscriber on every topic before playing (default 2)")
    dm = sub.add_parser("demo", help="run the node in-process on the bundled example recording")
    dm.add_argument("--config", default=None, help="robot parameter file (default: the bundled 12-link robot)")
    dm.add_argument("--recording", default=None, help="recording to play (default: the bundled sweep)")
    dm.add_argument("--figure", default=DEFAULT_DEMO_FIGURE,
                    help=f"figure of the shapes to write, rewritten on every run (default {DEFAULT_DEMO_FIGURE})")


def _play(args: argparse.Namespace) -> int:
    import math

    import rclpy

    from .player import MIN_RATE, Player, load_messages
    if not args.rate >= MIN_RATE:                 # (NaN too)
        raise InputError(f"--rate must be at least {MIN_RATE:g} (one second of recording in {1 / MIN_RATE:g} s; "
                         f"inf: as fast as possible), got {args.rate:g}")
    if not (args.wait >= 0.0 and math.isfinite(args.wait)):
        raise InputError(f"--wait must be finite and >= 0 s, got {args.wait}")
    messages = load_messages(args.bag, args.topics)
    rclpy.init()
    node = rclpy.create_node("snake_statics_player")
    try:
        player = Player(node, messages, rate=args.rate, clock=args.clock)
        if not player.wait_for_subscribers(args.wait):
            pubs = {**player.publishers, **({"/clock": player.clock} if player.clock is not None else {})}
            idle = sorted(t for t, p in pubs.items() if p.get_subscription_count() == 0)
            print(f"no subscriber after {args.wait:g} s on: {', '.join(idle)}", file=sys.stderr)
        count = player.run()
        if not player.flush():                  # the last messages, before the process ends
            print("some subscribers did not acknowledge every message", file=sys.stderr)
        print(f"published {count} messages")
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _demo(args: argparse.Namespace) -> int:
    from snake_statics_core.cli.plots import figure_format, shapes_figure
    from snake_statics_core.io.outputs import check_output
    from .demo import default_example, run_demo
    config, recording = default_example()
    config = args.config or config
    recording = args.recording or recording
    figure_format(args.figure, "--figure")
    if args.figure == DEFAULT_DEMO_FIGURE:             # the default's directory is made; any other must exist
        Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
    check_output(args.figure, what="--figure", inputs=[config, recording], force=True)     # rewritten each run
    result = run_demo(config, recording)
    print(f"node estimated {len(result.tips)} of {result.tension_messages} tension messages "
          f"from {recording} in {result.wall_time:.1f} s")
    print("      t [s]     tip x [mm]   tip y [mm]   tip z [mm]")
    if len(result.stamps):
        t0 = result.stamps[0]
        step = max(1, len(result.stamps) // 25)
        for i in range(0, len(result.stamps), step):
            x, y, z = 1000 * result.tips[i]
            print(f"  {(result.stamps[i] - t0) * 1e-9:9.2f}  {x:12.2f} {y:12.2f} {z:12.2f}")
    fig = shapes_figure(result.tips, result.backbones, args.figure, what="estimates from the node")
    print(f"figure of the shapes: {fig}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``snake-statics``; returns the exit status."""
    args = build_parser(_add_ros_commands).parse_args(number_lists_attached(argv))
    return run(args, {**COMMANDS, "play": _play, "demo": _demo})


if __name__ == "__main__":
    sys.exit(main())
