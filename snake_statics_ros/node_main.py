"""Entry points: ``snake_statics_node``, ``snake_statics_managed_node`` and ``snake-statics``.

Kept light: the heavy imports (numpy, rclpy) happen inside, where a Ctrl-C
during start-up becomes one line and status 130 instead of a traceback.

The node's matrices are at most n_links x n_links (12 x 12 here): threads of
the BLAS library only add wake-ups and contend for the cores with the DDS
threads. The limit is set before numpy is imported (a user's own setting of
OPENBLAS_NUM_THREADS, OMP_NUM_THREADS or MKL_NUM_THREADS wins).
"""

from __future__ import annotations

import os
import signal
import sys

__all__ = ["main", "managed_main", "cli_main", "interrupted", "sigint_received", "quiet_discarded_interrupts"]


def _interrupted(what: str = "interrupted during start-up") -> int:
    print(f"error: {what}", file=sys.stderr)
    return 130


#: SIGINTs this process received (recorded from here on: the executables import this module first)
_SIGINTS: list[int] = []


def _on_sigint(signum: int, frame: object) -> None:
    _SIGINTS.append(signum)
    signal.default_int_handler(signum, frame)        # KeyboardInterrupt, as Python's own handler


try:
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:   # (an embedding's own handler stays)
        signal.signal(signal.SIGINT, _on_sigint)
except ValueError:                                   # not the main thread: nothing to record there
    pass


def quiet_discarded_interrupts(previous: object) -> object:
    """``sys.unraisablehook`` that says nothing of a KeyboardInterrupt Python discarded after this process
    received a SIGINT (the start-up acts on the recorded SIGINT: :func:`sigint_received`; Python would print
    "Exception ignored in ..." and a traceback before the one line) and hands every other to ``previous``.
    The command line's own (``snake_statics_core.cli.signals``) does the same for its signals; this one is
    in place before the core is imported (which loads numpy: after the BLAS thread limit below)."""

    def hook(unraisable: object) -> None:
        if _SIGINTS and isinstance(getattr(unraisable, "exc_value", None), KeyboardInterrupt):
            return
        previous(unraisable)                         # type: ignore[operator]

    return hook


sys.unraisablehook = quiet_discarded_interrupts(sys.unraisablehook)


def sigint_received() -> bool:
    """Whether this process has received a SIGINT since the executable started. A Ctrl-C whose
    KeyboardInterrupt Python discarded (its handler ran inside a finalizer, e.g. importlib's module-lock
    callback: "Exception ignored in ...") is seen here: the node, started, would otherwise spin on."""
    return bool(_SIGINTS)


def interrupted(err: BaseException) -> bool:
    """Whether ``err`` comes of a Ctrl-C: a KeyboardInterrupt, another exception raised while one was handled
    or from one (rclpy's pybind11 module, imported, turns it into an ImportError), or any error after this
    process received a SIGINT (numpy, imported, loses it: "PyCapsule_Import could not import module")."""
    if _SIGINTS:
        return True
    seen: set[int] = set()
    cur: BaseException | None = err
    while cur is not None and id(cur) not in seen:
        if isinstance(cur, KeyboardInterrupt):
            return True
        seen.add(id(cur))
        cur = cur.__cause__ or cur.__context__
    return False


def main(args: list[str] | None = None, *, managed: bool = False) -> int:
    """``ros2 run snake_statics_ros snake_statics_node``."""
    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(name, "1")
    try:
        from .node import main as node_main
    except BaseException as err:                     # noqa: BLE001 - a Ctrl-C, however it arrives
        if interrupted(err):
            return _interrupted()
        raise
    try:                                             # (its own handler takes a Ctrl-C while it spins)
        return node_main(args, managed=managed)
    except BaseException as err:                     # noqa: BLE001 - one that lands outside it (its clean-up)
        if interrupted(err):
            return _interrupted("interrupted")
        raise


def managed_main(args: list[str] | None = None) -> int:
    """``ros2 run snake_statics_ros snake_statics_managed_node``: the lifecycle node (configure, activate, ...)."""
    return main(args, managed=True)


def cli_main(argv: list[str] | None = None) -> int:
    """``snake-statics``: the command line (:func:`snake_statics_ros.cli.main`)."""
    try:                                             # (a command's own Ctrl-C is its run's: outputs removed)
        from .cli import main as cli
        return cli(argv)                             # (the parser is built and the arguments read here too)
    except BaseException as err:                     # noqa: BLE001 - a Ctrl-C, however it arrives
        if interrupted(err):
            return _interrupted()
        raise


if __name__ == "__main__":
    sys.exit(main())
