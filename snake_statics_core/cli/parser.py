"""The command line of the core: ``solve | inverse | stiffness | estimate-force | reproduce | replay | diagnose``.

``play`` and ``demo`` need rclpy and live in :mod:`snake_statics_ros.cli`,
which is the ``snake-statics`` command; ``python -m snake_statics_core`` has
every command of the core. One module per command (``add_parser`` and
``run``); the work they do lives in the core.

``main(argv) -> int``; only the project's own errors are caught and printed
as ``error: ...`` on stderr with exit status 1 (2 for usage errors).
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
from typing import Any, Callable, NoReturn, Sequence

from ..errors import SnakeStaticsError
from . import diagnose, estimate_force, inverse, replay, reproduce, signals, solve, stiffness, urdf

__all__ = ["main", "build_parser", "run", "COMMANDS", "number_lists_attached", "NUMBER_LIST_OPTIONS"]

#: The core's commands, in the order of ``--help``: name -> module (``add_parser``, ``run``).
_MODULES = {"solve": solve, "reproduce": reproduce, "replay": replay, "diagnose": diagnose, "stiffness": stiffness,
            "estimate-force": estimate_force, "urdf": urdf, "inverse": inverse}
COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {name: m.run for name, m in _MODULES.items()}


class _Parser(argparse.ArgumentParser):
    """argparse's parser with its usage errors as every other failure is reported: one ``error:`` line naming the
    option (argparse printed its usage block first), exit status 2 (docs/CONVENTIONS.md); the subcommands' parsers
    are of this class too (argparse makes them of their parent's)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"error: {message} (see {self.prog} --help)\n")


def build_parser(extra: Callable[[Any], None] | None = None) -> argparse.ArgumentParser:
    """The argument parser of ``snake-statics``; ``extra(subparsers)`` may add commands (play, demo)."""
    parser = _Parser(
        prog="snake-statics",
        description="Shape and tip pose of a cable-driven rolling-joint snake robot from its cable "
                    "tensions and base orientation, with the links' gravity compensated.")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an unexpected error")
    sub = parser.add_subparsers(dest="command", required=True)
    for module in _MODULES.values():
        module.add_parser(sub)

    if extra is not None:
        extra(sub)
    return parser


#: The signals that end a command with its outputs in progress removed (SIGINT is Python's KeyboardInterrupt).
TERMINATING = signals.TERMINATING


def run(args: argparse.Namespace, commands: dict[str, Callable[[argparse.Namespace], int]] = COMMANDS) -> int:
    """Run a parsed command: the project's errors, Ctrl-C, SIGTERM, SIGHUP and SIGQUIT become one ``error:`` line.

    Any other exception is a bug: one line too, unless ``--debug`` asks for the traceback.
    """
    from .allocator import keep_freed_memory
    signals.install()                                   # SIGTERM, SIGHUP, SIGQUIT as Ctrl-C; each one recorded
    keep_freed_memory()                        # batched solves reuse their temporaries (allocator.py)
    from ..io.outputs import committed_outputs, output_group

    def left() -> str:
        """What an interruption left: nothing, or every output whole (it came after they were renamed)."""
        kept = committed_outputs()
        named = ", ".join(map(str, kept[:5])) + (f" and {len(kept) - 5} more" if len(kept) > 5 else "")
        return "no output was left behind" if not kept else \
            f"it came after the outputs were complete, which are kept: {named}"

    def ended(signum: int) -> int:
        """The one line and the status (128 + the signal) of a command that signal ``signum`` ended."""
        signals.handled()
        if signum == signal.SIGINT:
            print(f"error: interrupted; {left()}", file=sys.stderr)
        else:
            name = signal.Signals(signum).name
            print(f"error: terminated{'' if name == 'SIGTERM' else f' ({name})'}; {left()}", file=sys.stderr)
        return 128 + signum

    try:
        with output_group():                            # the command's outputs appear together or not at all
            status = commands[args.command](args)
            signals.raise_pending()                     # a signal whose exception Python discarded: not kept
            return status
    except SnakeStaticsError as err:
        if (signum := signals.signal_behind(err)) is not None:   # (a recording "corrupt" because a read was
            return ended(signum)                                 # interrupted)
        print(f"error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return ended(signal.SIGINT)
    except signals.Terminated as stop:
        return ended(stop.signum)
    except BrokenPipeError:                             # the reader went away (| head): stop quietly
        try:                                            # nothing left to flush into the closed pipe at exit
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):   # no file descriptor (an embedding, a test's capture)
            pass
        return 141
    except Exception as err:                            # noqa: BLE001 - a bug: one line unless --debug
        if (signum := signals.signal_behind(err)) is not None:   # a signal that became another error (a C
            return ended(signum)                                 # extension's import turns a Ctrl-C into one)
        if args.debug:
            raise
        print(f"error: internal error ({type(err).__name__}: {' '.join(str(err).split())}); "
              f"run with --debug for the traceback, and please report it", file=sys.stderr)
        return 1


#: Options whose value is a comma-separated list of numbers that may start with a minus sign.
NUMBER_LIST_OPTIONS = ("--tensions", "--orientation", "--tip-force", "--tip-moment", "--pretension-range", "--tip",
                       "--tension-range")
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
    try:
        args = build_parser().parse_args(number_lists_attached(argv))
    except KeyboardInterrupt:                          # before the command runs: nothing to remove
        print("error: interrupted", file=sys.stderr)
        return 130
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
