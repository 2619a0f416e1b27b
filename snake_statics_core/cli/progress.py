"""Progress of long commands on a terminal: tqdm's bar with a rate and an ETA; nothing when stderr is not a terminal."""

from __future__ import annotations

import contextlib
import sys
from typing import Callable, Iterator

from .signals import raise_pending

__all__ = ["progress", "data_rows"]


@contextlib.contextmanager
def progress(what: str, unit: str, total: int | None = None) -> Iterator[Callable[[int, int | None], None]]:
    """A callback ``update(done, total)`` that moves a tqdm bar on stderr to ``done`` of ``total`` ``unit``;
    quiet (and tqdm not even imported) when stderr is not a terminal. Either way each update first raises
    the exception of a signal that was received and lost (``signals.py``): the long loops stop there."""
    if not sys.stderr.isatty():
        yield lambda done, total=None: raise_pending()
        return
    from tqdm import tqdm
    bar = tqdm(total=total, desc=what, unit=unit, unit_scale=True, dynamic_ncols=True, leave=True)

    def update(done: int, new_total: int | None = None) -> None:
        raise_pending()
        if new_total is not None and new_total != bar.total:
            bar.total = new_total
        bar.update(done - bar.n)

    try:
        yield update
    finally:
        bar.close()


def data_rows(path: str) -> int | None:
    """The data rows of a CSV (its lines less the header), for a progress bar's ETA; None if unreadable."""
    try:
        with open(path, "rb") as fh:
            return max(sum(chunk.count(b"\n") for chunk in iter(lambda: fh.read(1 << 20), b"")) - 1, 0)
    except OSError:
        return None
