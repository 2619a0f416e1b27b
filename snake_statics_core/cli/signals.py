"""The signals that end a command (Ctrl-C, SIGTERM, SIGHUP, SIGQUIT), kept so that none is lost.

A signal's handler raises its exception where the process is: KeyboardInterrupt for SIGINT,
:class:`Terminated` for the others, so that the outputs in progress are removed on the way out. But Python
discards an exception raised while it runs a weakref callback, a ``__del__`` or another finalizer (it prints
"Exception ignored in ..." and goes on), and with it the signal: the command ran on to its end and kept its
outputs, with exit status 0 (a replay, once, in the test that sends SIGHUP). So each handler also records its
signal here, and :func:`raise_pending` raises one that was recorded and not handled: the long commands'
loops call it with every progress update (``progress.py``), and the command line calls it before a command's
outputs are kept (``parser.run``). Python also prints the discarded exception with its traceback ("Exception
ignored in ...", seen in CI before the command's own one line): :func:`install` keeps those of the signals it
recorded off the terminal, and every other one goes to the hook that was in place.
"""

from __future__ import annotations

import signal
import sys
from typing import Any

__all__ = ["Terminated", "install", "handled", "raise_pending", "signal_behind", "TERMINATING"]

#: The signals that end a command with its outputs in progress removed, besides SIGINT (KeyboardInterrupt).
TERMINATING = ("SIGTERM", "SIGHUP", "SIGQUIT")

#: signals received whose exception may not have reached the command line (cleared once raised or handled)
_PENDING: list[int] = []


class Terminated(BaseException):
    """A signal that ends the process (SIGTERM, SIGHUP, SIGQUIT), raised where the process is, so that outputs
    in progress are removed; ``signum`` is the signal's number."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _on_terminate(signum: int, frame: object) -> None:
    _PENDING.append(signum)
    raise Terminated(signum)


def install() -> None:
    """Handle SIGTERM, SIGHUP and SIGQUIT as :class:`Terminated`, and record SIGINT too (its handler stays the
    one in place: Python's KeyboardInterrupt, or the executables' own, which records it for the start-up);
    only in the main thread (signals are delivered there); and keep the recorded signals' discarded exceptions
    off the terminal. Forgets what an earlier command left recorded."""
    import threading
    _PENDING.clear()
    if threading.current_thread() is not threading.main_thread():
        return
    for name in TERMINATING:                       # a terminal hanging up, Ctrl-\\ , kill: as Ctrl-C
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _on_terminate)
    previous = signal.getsignal(signal.SIGINT)
    if callable(previous) and not getattr(previous, "_records_sigint", False):   # (ignored or default: left so)

        def on_sigint(signum: int, frame: Any) -> None:
            _PENDING.append(signum)
            previous(signum, frame)                 # raises KeyboardInterrupt

        on_sigint._records_sigint = True            # type: ignore[attr-defined]
        signal.signal(signal.SIGINT, on_sigint)
    if not getattr(sys.unraisablehook, "_quiets_signals", False):
        sys.unraisablehook = _quiet_signals(sys.unraisablehook)


def _quiet_signals(previous: Any) -> Any:
    """``sys.unraisablehook`` that says nothing of a recorded signal's exception Python discarded (it is raised
    again: :func:`raise_pending`) and hands every other to ``previous``."""

    def hook(unraisable: Any) -> None:
        if _PENDING and isinstance(unraisable.exc_value, (Terminated, KeyboardInterrupt)):
            return
        previous(unraisable)

    hook._quiets_signals = True                     # type: ignore[attr-defined]
    return hook


def handled() -> None:
    """The command line has handled the signal's exception: nothing is pending any more."""
    _PENDING.clear()


def raise_pending() -> None:
    """Raise the exception of a signal received whose exception was lost (KeyboardInterrupt for SIGINT,
    :class:`Terminated` for the others); nothing when none is pending."""
    if not _PENDING:
        return
    signum = _PENDING[0]
    _PENDING.clear()
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated(signum)


def signal_behind(err: BaseException) -> int | None:
    """The signal that ``err`` comes of, or None: SIGINT for a KeyboardInterrupt anywhere in its chain of causes
    and contexts (a C extension's import turns a Ctrl-C into an ImportError), the signal of a :class:`Terminated`
    there, or else one recorded and not yet handled (an error raised after its exception was lost)."""
    seen: set[int] = set()
    cur: BaseException | None = err
    while cur is not None and id(cur) not in seen:
        if isinstance(cur, KeyboardInterrupt):
            return int(signal.SIGINT)
        if isinstance(cur, Terminated):
            return cur.signum
        seen.add(id(cur))
        cur = cur.__cause__ or cur.__context__
    return _PENDING[0] if _PENDING else None
