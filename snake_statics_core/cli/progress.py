"""Progress of long commands on a terminal: tqdm's bar with a rate and an ETA; nothing when stderr is not a terminal."""

from __future__ import annotations

import contextlib
import sys
from typing import Callable, Iterator

from .signals import raise_pending

__all__ = ["progress", "say", "data_rows"]

#: the bars open now (a line said goes above them)
_OPEN: list[object] = []


@contextlib.contextmanager
def progress(what: str, unit: str, total: int | None = None) -> Iterator[Callable[..., None]]:
    """A callback ``update(done, total=None, note=None)`` that moves a tqdm bar on stderr to ``done`` of
    ``total`` ``unit`` (``note``: a few words after the rate, e.g. recordings done); quiet (and tqdm not even
    imported) when stderr is not a terminal. Either way each update first raises the exception of a signal
    that was received and lost (``signals.py``): the long loops stop there."""
    if not sys.stderr.isatty():
        yield lambda done, total=None, note=None: raise_pending()
        return
    from tqdm import tqdm
    bar = tqdm(total=total, desc=what, unit=unit, unit_scale=True, dynamic_ncols=True, leave=True)

    def update(done: int, new_total: int | None = None, note: str | None = None) -> None:
        raise_pending()
        if new_total is not None and new_total != bar.total:
            bar.total = new_total
        if note is not None:
            bar.set_postfix_str(note, refresh=False)
        bar.update(done - bar.n)

    _OPEN.append(bar)
    try:
        yield update
    finally:
        _OPEN.remove(bar)
        bar.close()


def data_rows(path: str) -> int | None:
    """The data rows of a CSV (its lines less the header), for a progress bar's ETA; None if unreadable."""
    try:
        with open(path, "rb") as fh:
            return max(sum(chunk.count(b"\n") for chunk in iter(lambda: fh.read(1 << 20), b"")) - 1, 0)
    except OSError:
        return None


def say(line: str) -> None:
    """One line on stderr, above the bar while one is shown (a line printed under it would break it)."""
    if _OPEN:
        from tqdm import tqdm
        tqdm.write(line, file=sys.stderr)
    else:
        print(line, file=sys.stderr)
